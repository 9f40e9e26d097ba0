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


def plot_campbell(result: dict, path, title: str) -> None:
    """Frequencies against spin speed for each body (from `flexcreep modes --spin-range`)."""
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for name, entry in result.items():
        points = entry.get("spin", [])
        spins = [p["omega_rad_s"] for p in points]
        count = min((len(p["frequencies_hz"]) for p in points), default=0)
        for k in range(count):
            ax.plot(spins, [p["frequencies_hz"][k] for p in points], "o-", ms=3, label=f"{name} mode {k + 1}")
        if spins:
            ax.plot(spins, [s / (2 * 3.141592653589793) for s in spins], "k--", lw=0.8, label="1 per rev")
    ax.set_xlabel("spin Ω [rad/s]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title(f"{title}: Campbell diagram", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
