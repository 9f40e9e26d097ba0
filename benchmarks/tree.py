#!/usr/bin/env python
"""flexcreep tree benchmark: per-step cost of Kane's tree equations, and speed against error.

    python benchmarks/tree.py [--out bench-out] [--quick]

A benchmark, not a test: it measures, prints aligned tables, and writes
``<out>/tree.json`` and ``<out>/tree_work_precision.png``. See benchmarks/README.md
("Tree benchmark").

1. Per-step cost (µs/step of the time loop, probes included) of demos/two_link_arm.toml and
   demos/branching_tree.toml on the scenes' meshes and on meshes 4× finer in each direction,
   and against the number of modes per body: the mesh never enters the time loop. Each run
   also counts the residual evaluations per step, and the two-link arm runs once more with
   the exact tree Jacobian on every Newton iteration (Tree.exact_jacobian) instead of the
   inertia-only iteration matrix.
2. Work-precision of the two-link arm (a free elbow: its angle is an unknown of the
   dynamics): forearm angle and tip deflection error against a converged reference
   (small step, many modes), over the time step and the number of modes.
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from benchmarks.core import COMM, NO_FILES, banner, bench_args, finish, plt, table  # noqa: E402
from benchmarks.spin_up import on_grid  # noqa: E402
from flexcreep.coupling.run import run  # noqa: E402
from flexcreep.io.probes import read_csv  # noqa: E402
from flexcreep.multibody.tree import Tree  # noqa: E402
from flexcreep.scene.builder import build  # noqa: E402
from flexcreep.scene.schema import load  # noqa: E402

ARM = ROOT / "demos" / "two_link_arm.toml"
TREE = ROOT / "demos" / "branching_tree.toml"
SCENE_MESHES = {ARM: [(16, 2), (12, 2)], TREE: [(20, 2), (10, 1), (10, 1)]}
FULL = {
    "step_t_end": 0.5,
    "step_modes": (4, 8),
    "refine": 4,
    "t_end": 1.0,
    "ref": {"modes": 8, "dt": 3.125e-5},
    "dts": (1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5),
    "modes": (1, 2, 4, 6),
    "sweep_dt": 6.25e-5,
    "sweep_modes": 8,
}
QUICK = {
    "step_t_end": 0.1,
    "step_modes": (2, 4),
    "refine": 2,
    "t_end": 0.5,
    "ref": {"modes": 6, "dt": 2.5e-4},
    "dts": (2e-3, 1e-3),
    "modes": (1, 2),
    "sweep_dt": 5e-4,
    "sweep_modes": 4,
}


@contextmanager
def counted_residuals(exact: bool) -> Iterator[list[int]]:
    """Count the calls of Tree.residual (a one-element list, read after the run); ``exact``:
    every tree takes its exact Jacobian on every call (Tree.exact_jacobian)."""
    calls = [0]
    residual = Tree.residual

    def counting(tree: Tree, *args):
        calls[0] += 1
        tree.exact_jacobian = exact
        return residual(tree, *args)

    Tree.residual = counting
    try:
        yield calls
    finally:
        Tree.residual = residual


def run_tree(scene: Path, modes: int, dt: float, t_end: float, refine: int = 1, exact: bool = False) -> dict:
    """One run() of a tree scene with every body at ``modes`` modes (no XDMF, no plots);
    ``exact``: with the exact tree Jacobian on every Newton iteration."""
    overrides = [*NO_FILES, f"simulation.dt={dt!r}", f"simulation.t_end={t_end!r}"]
    for j, (nx, ny) in enumerate(SCENE_MESHES[scene]):
        overrides += [f"bodies.{j}.modes.count={modes}", f"bodies.{j}.mesh.divisions={[refine * nx, refine * ny]}"]
    with tempfile.TemporaryDirectory(prefix="flexcreep-tree-") as tmp, counted_residuals(exact) as calls:
        summary = run(build(load(scene, overrides)), Path(tmp), COMM, progress=False)
        header, data = read_csv(Path(tmp) / "probes.csv")
    return {
        "summary": summary,
        "residuals_per_step": calls[0] / max(summary["steps"], 1),
        "t": data[:, 0].copy(),
        "angle": data[:, header.index("forearm_angle")].copy() if "forearm_angle" in header else None,
        "tip": data[:, header.index("forearm_tip_uy")].copy() if "forearm_tip_uy" in header else None,
    }


def per_step_cost(cfg: dict) -> tuple[list[dict], str]:
    rows = []
    meshes = [(scene, refine) for scene in (ARM, TREE) for refine in (1, cfg["refine"])]
    cases = [(scene, refine, modes, False) for scene, refine in meshes for modes in cfg["step_modes"]]
    cases += [(ARM, 1, modes, True) for modes in cfg["step_modes"]]
    for scene, refine, modes, exact in cases:
        r = run_tree(scene, modes, 5e-4, cfg["step_t_end"], refine, exact)
        s = r["summary"]
        rows.append(
            {
                "scene": scene.stem,
                "refine": refine,
                "modes_per_body": modes,
                "jacobian": "exact" if exact else "inertia-only",
                "dofs": sum(b["dofs"] for b in s["bodies"].values()),
                "steps": s["steps"],
                "microseconds_per_step": s["microseconds_per_step"],
                "residuals_per_step": r["residuals_per_step"],
            }
        )
    text = table(
        "Per-step cost of the tree time loop (dt 5e-4 s, probes recorded every step, Python path)",
        ["scene", "mesh", "modes/body", "Newton's Jacobian", "dofs (all bodies)", "steps", "residuals/step", "µs/step"],
        [
            [
                r["scene"],
                f"{r['refine']}× scene",
                r["modes_per_body"],
                r["jacobian"],
                r["dofs"],
                r["steps"],
                f"{r['residuals_per_step']:.2f}",
                f"{r['microseconds_per_step']:.0f}",
            ]
            for r in rows
        ],
        f"the same modes on a mesh with {cfg['refine'] ** 2}× the elements cost the same per "
        "step: the mesh only enters the reduction. residuals/step: Tree.residual calls per "
        "step, the initial state's included; inertia-only: the Python default, the exact "
        "Jacobian taken only where Newton contracts slowly.",
    )
    return rows, text


def work_precision(cfg: dict) -> tuple[dict, str]:
    ref = run_tree(ARM, cfg["ref"]["modes"], cfg["ref"]["dt"], cfg["t_end"])
    peak = float(np.max(np.abs(ref["tip"])))

    def case(label, modes, dt):
        r = run_tree(ARM, modes, dt, cfg["t_end"])
        s = r["summary"]
        return {
            "sweep": label,
            "modes": modes,
            "dt": dt,
            "steps": s["steps"],
            "error_angle_rad": float(np.max(np.abs(r["angle"] - on_grid(r["t"], ref["t"], ref["angle"])))),
            "error_tip": float(np.max(np.abs(r["tip"] - on_grid(r["t"], ref["t"], ref["tip"]))) / peak),
            "loop_seconds": s["wall_seconds"]["time stepping"],
            "microseconds_per_step": s["microseconds_per_step"],
        }

    rows = [case("dt", cfg["sweep_modes"], dt) for dt in cfg["dts"]]
    rows += [case("modes", m, cfg["sweep_dt"]) for m in cfg["modes"]]
    text = table(
        f"Two-link arm, 0–{cfg['t_end']:g} s: error against the reference "
        f"({cfg['ref']['modes']} modes/body, dt {cfg['ref']['dt']:g} s)",
        ["sweep", "modes/body", "dt [s]", "steps", "err elbow angle [rad]", "err forearm tip", "loop [s]", "µs/step"],
        [
            [
                r["sweep"],
                r["modes"],
                f"{r['dt']:g}",
                r["steps"],
                f"{r['error_angle_rad']:.2e}",
                f"{r['error_tip']:.2e}",
                f"{r['loop_seconds']:.3f}",
                f"{r['microseconds_per_step']:.0f}",
            ]
            for r in rows
        ],
        f"err forearm tip = max_t |tip_uy − ref| / max_t |ref| (peak {peak:.3e} m); "
        "err elbow angle = max_t |θ − θ_ref| of the elbow's joint angle.",
    )
    return {"reference": {**cfg["ref"], "peak_tip_m": peak}, "rows": rows}, text


def plot(wp: dict, path: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, name in (
        (axes[0], "error_angle_rad", "elbow angle error [rad]"),
        (axes[1], "error_tip", "forearm tip error / peak"),
    ):
        for sweep, marker in (("dt", "o-"), ("modes", "s--")):
            rows = [r for r in wp["rows"] if r["sweep"] == sweep]
            ax.loglog(
                [r["loop_seconds"] for r in rows], [max(r[key], 1e-16) for r in rows], marker, label=f"{sweep} sweep"
            )
            for r in rows:
                ax.annotate(
                    f"{r['dt']:g}" if sweep == "dt" else f"{r['modes']}", (r["loop_seconds"], r[key]), fontsize=7
                )
        ax.set_xlabel("time loop wall [s]")
        ax.set_ylabel(name)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.suptitle("Two-link flexible arm: work-precision")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    args, out = bench_args(__doc__.splitlines()[0], argv, "fewer cases, short runs (a smoke run)")
    cfg = QUICK if args.quick else FULL
    info, t_start = banner("tree", args.quick)
    steps, step_text = per_step_cost(cfg)
    wp, wp_text = work_precision(cfg)
    plot(wp, out / "tree_work_precision.png")
    payload = {
        "mode": "quick" if args.quick else "full",
        "config": cfg,
        "per_step": steps,
        "work_precision": wp,
        "tables": [step_text, wp_text],
    }
    return finish(out, "tree.json", [str(out / "tree_work_precision.png")], payload, info, t_start)


if __name__ == "__main__":
    sys.exit(main())
