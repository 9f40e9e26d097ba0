"""PNG plots of probe series (matplotlib, headless)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from flexcreep.io.probes import ProbeSeries  # noqa: E402

#: Panels of the probe plot: (title, unit, column prefix).
PANELS = (
    ("tip displacement (body frame)", "m", "tip_u"),
    ("joint torque", "N m", "joint_torque"),
    ("joint reaction (body frame)", "N", "joint_F"),
    ("energy", "J", "energy_"),
)


def plot_probes(series: ProbeSeries, path: Path, title: str) -> None:
    t = series.data[:, 0]
    panels = [p for p in PANELS if any(c.startswith(p[2]) for c in series.columns)]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.3 * len(panels)), sharex=True, squeeze=False)
    axes = axes[:, 0]
    for ax, (label, unit, prefix) in zip(axes, panels):
        for name in series.columns:
            if name.startswith(prefix):
                ax.plot(t, series.column(name), label=name)
        ax.set_ylabel(f"[{unit}]")
        ax.set_title(label, fontsize=9)
        ax.legend(fontsize=7, loc="best")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
