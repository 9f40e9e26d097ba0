#!/usr/bin/env python
"""A thin link spun up hard: the nodal large-deformation body against its modal twin.

    .venv/bin/python demos/large_deflection.py [--t-end 0.3] [--out out/large_deflection]

Runs demos/large_deflection.toml twice through the Python API (``schema.load``, ``build``,
``run``): as the scene stands (``coordinates = "nodal"``, ``kinematics = "large"``: Green–
Lagrange strain, St Venant–Kirchhoff, fem.large_deformation) into ``OUT/large/``, and as its
modal twin (4 modes with geometric stiffening K_σ, the scene file's second command) into
``OUT/modal/``. Each run draws its own pictures (``link_peak.png``: the link at its largest
deflection, io.pictures; ``probes.png``, io.plots); this script puts the two peak pictures
side by side in ``OUT/peaks.png`` (left the large-deformation body, right the modal one) and
draws both bodies' tip displacements over time in ``OUT/tip_deflection.png``, then prints the
peaks, their difference and the cost per step of each.

The physics (the scene file's comment): the spin-up's Euler load bends the link back by about
14 % of its length at t ≈ 0.047 s; the modal twin gives the same transverse peak within 1 %,
but only the large-deformation body shortens (its tip moves in by ≈ 1.2 % of L, the bent
link's (3/5)δ²/L), and only it stiffens through its own kinematics.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # run from a checkout without installing

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpi4py import MPI  # noqa: E402
from PIL import Image, ImageDraw  # noqa: E402

from flexcreep.coupling.run import run  # noqa: E402
from flexcreep.io.console import quiet_form_compiler  # noqa: E402
from flexcreep.io.probes import read_csv  # noqa: E402
from flexcreep.scene import schema  # noqa: E402
from flexcreep.scene.builder import build  # noqa: E402

SCENE = ROOT / "demos" / "large_deflection.toml"
#: the modal twin of the scene file's comment
MODAL = [
    "bodies.0.coordinates=modal",
    "bodies.0.kinematics=small",
    "bodies.0.geometric_stiffening=true",
    "bodies.0.modes.count=4",
]
LABELS = {"large": "nodal, large deformation (Green–Lagrange)", "modal": "modal, 4 modes with K_σ"}


def spin(kind: str, t_end: float, out: Path, comm) -> dict:
    """Run the scene (``kind``: "large" or "modal"); its summary and tip displacements over time."""
    overrides = [f"simulation.t_end={t_end!r}", *(MODAL if kind == "modal" else [])]
    summary = run(build(schema.load(SCENE, overrides)), out, comm, progress=False)
    header, data = read_csv(out / "probes.csv")
    return {
        "summary": summary,
        "t": data[:, 0],
        "ux": data[:, header.index("link_tip_ux")],
        "uy": data[:, header.index("link_tip_uy")],
    }


def side_by_side(pictures: list[Path], captions: list[str], path: Path) -> None:
    """The pictures in one PNG, left to right on white, each under its caption."""
    images = [Image.open(p).convert("RGB") for p in pictures]
    band = 28
    canvas = Image.new("RGB", (sum(i.width for i in images), band + max(i.height for i in images)), "white")
    draw, x = ImageDraw.Draw(canvas), 0
    for image, caption in zip(images, captions):
        canvas.paste(image, (x, band))
        draw.text((x + 10, 6), caption, fill="black")
        x += image.width
    canvas.save(path)


def plot_tip(curves: dict[str, dict], title: str, path: Path) -> None:
    """The tip displacements over time (``curves``: legend label -> ``t``, ``ux``, ``uy`` [s, m]):
    transverse ``tip_uy`` above, the shortening ``tip_ux`` below (benchmarks/large_deflection.py draws it too)."""
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8.5, 6.5), sharex=True)
    for label, r in curves.items():
        ax.plot(r["t"], r["uy"], linewidth=1.5, label=label)
        ax2.plot(r["t"], r["ux"], linewidth=1.5, label=label)
    ax.set_ylabel("tip_uy [m] (body frame)")
    ax.set_title(title)
    ax2.set_ylabel("tip_ux [m] (shortening)")
    ax2.set_xlabel("t [s]")
    for a in (ax, ax2):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--t-end", type=float, default=0.3, help="end time [s] (default 0.3, the scene's)")
    p.add_argument("--out", default="out/large_deflection", help="output folder (default out/large_deflection)")
    args = p.parse_args(argv)
    quiet_form_compiler()
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    say = print if comm.rank == 0 else (lambda *a, **k: None)

    say(f"spin-up to 60 rad/s over 0-{args.t_end:g} s (demos/large_deflection.toml), both bodies ...", flush=True)
    runs = {kind: spin(kind, args.t_end, out / kind, comm) for kind in ("large", "modal")}
    peaks = {kind: float(np.abs(r["uy"]).max()) for kind, r in runs.items()}
    for kind, r in runs.items():
        k = int(np.argmax(np.abs(r["uy"])))
        say(
            f"{LABELS[kind]}: peak |tip_uy| = {peaks[kind]:.5f} m at t = {r['t'][k]:.3f} s, tip_ux there "
            f"{r['ux'][k]:+.5f} m; {r['summary']['microseconds_per_step'] / 1e3:.2f} ms per step"
        )
    say(f"difference of the peaks: {peaks['modal'] / peaks['large'] - 1:+.2%} of the large-deformation body's")

    if comm.rank == 0:
        pictures = [out / kind / "link_peak.png" for kind in runs]
        if all(p.exists() for p in pictures):
            captions = ["nodal body, kinematics = large (Green-Lagrange)", "modal twin, 4 modes with K_sigma"]
            side_by_side(pictures, captions, out / "peaks.png")
            say(f"wrote {out / 'peaks.png'} (left: large deformation, right: modal)")
        else:
            say(f"no peak pictures to put side by side: {runs['large']['summary'].get('pictures')}")
        curves = {LABELS[kind]: r for kind, r in runs.items()}
        plot_tip(curves, "Thin link spun up to 60 rad/s in 0.1 s: tip displacement", out / "tip_deflection.png")
        say(f"wrote {out / 'tip_deflection.png'}; run outputs in {out / 'large'} and {out / 'modal'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
