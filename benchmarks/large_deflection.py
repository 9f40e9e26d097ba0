#!/usr/bin/env python
"""flexcreep large-deformation benchmark: the nodal large-deformation body against its modal twin.

    python benchmarks/large_deflection.py [--out bench-out] [--quick]

A benchmark, not a test: it prints a table and writes ``<out>/large_deflection.json`` and
``<out>/large_deflection_tip.png``. See benchmarks/README.md ("Large-deformation benchmark").
demos/large_deflection.toml (a thin link, L/h = 50, spun up to 60 rad/s in 0.1 s, deflecting
by 14 % of its length) run as the user runs it, ``python -m flexcreep.cli run SCENE --out DIR
--quiet`` with its XDMF, plots and pictures, as (1) the scene's nodal body with kinematics =
"large" (Green–Lagrange, St Venant–Kirchhoff), (2) the same body yielding (von Mises,
σ_y = 300 MPa, H = 2 GPa: the point-material path of a plastic large-deformation body) and (3)
its modal twin (4 modes with geometric stiffening K_σ, the scene file's second command). Per
case: the inner step (summary.json's µs per step: the time loop with its probes, without
output), the command's wall clock and that wall clock per step (start-up, set-up, files and
pictures included), and the tip deflection against the elastic large-deformation body's:
difference of the peak |tip_uy|, largest |Δtip_uy| over the run relative to that peak, and the
peak shortening |tip_ux|.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from benchmarks.core import banner, bench_args, cli_run, finish, table  # noqa: E402
from demos.large_deflection import plot_tip  # noqa: E402
from flexcreep.io.probes import read_csv  # noqa: E402

SCENE = ROOT / "demos" / "large_deflection.toml"
CASES = {
    "large": [],
    "large, plastic": [
        "bodies.0.material.plasticity.criterion='von_mises'",
        "bodies.0.material.plasticity.yield_stress=3e8",
        "bodies.0.material.plasticity.isotropic_modulus=2e9",
    ],
    "modal": [
        "bodies.0.coordinates=modal",
        "bodies.0.kinematics=small",
        "bodies.0.geometric_stiffening=true",
        "bodies.0.modes.count=4",
    ],
}


def case(name: str, overrides: list[str], t_end: float, folder: Path) -> dict:
    """One CLI run of the scene with ``overrides``, kept in ``folder``: its costs and tip history."""
    sets = [a for o in [*overrides, f"simulation.t_end={t_end!r}"] for a in ("--set", o)]
    cost = cli_run(str(SCENE), *sets, keep=folder)
    header, data = read_csv(folder / "probes.csv")
    steps = len(data) - 1
    return {
        **cost,
        "steps": steps,
        "cli_ms_per_step": 1e3 * cost["wall_seconds"] / steps,
        "t": data[:, 0].tolist(),
        "ux": data[:, header.index("link_tip_ux")].tolist(),
        "uy": data[:, header.index("link_tip_uy")].tolist(),
    }


def main(argv=None) -> int:
    args, out = bench_args("flexcreep large-deformation benchmark", argv, "to t = 0.06 s (just past the peak)")
    info, t_start = banner("large-deformation", args.quick)
    t_end = 0.06 if args.quick else 0.3
    results = {}
    for name, overrides in CASES.items():
        print(f"{name} ...", flush=True)
        results[name] = case(name, overrides, t_end, out / "large_deflection" / name.replace(", ", "_"))
    reference = results["large"]
    peak_ref = float(np.abs(reference["uy"]).max())
    rows = []
    for name, r in results.items():
        uy = np.asarray(r["uy"])
        r["peak_uy_m"] = float(np.abs(uy).max())
        r["peak_difference"] = r["peak_uy_m"] / peak_ref - 1
        r["history_difference"] = float(np.abs(uy - np.asarray(reference["uy"])).max()) / peak_ref
        r["peak_shortening_m"] = float(np.abs(r["ux"]).max())
        rows.append(
            [
                name,
                r["steps"],
                f"{r['microseconds_per_step'] / 1e3:.3g}",
                f"{r['wall_seconds']:.1f}",
                f"{r['cli_ms_per_step']:.3g}",
                f"{r['peak_uy_m']:.5f}",
                f"{r['peak_difference']:+.2%}",
                f"{r['history_difference']:.2%}",
                f"{r['peak_shortening_m']:.5f}",
            ]
        )
    modal, large = results["modal"], results["large"]
    text = table(
        f"demos/large_deflection.toml to t = {t_end:g} s, `flexcreep run` with files (serial)",
        [
            "case",
            "steps",
            "inner ms/step",
            "CLI wall s",
            "CLI ms/step",
            "peak |uy| m",
            "Δpeak",
            "max|Δuy|/peak",
            "peak |ux| m",
        ],
        rows,
        f"inner step: large/modal = {large['microseconds_per_step'] / modal['microseconds_per_step']:.0f}×; "
        f"CLI per step: {large['cli_ms_per_step'] / modal['cli_ms_per_step']:.0f}×",
    )
    plot_tip(
        {f"{name}: {r['microseconds_per_step'] / 1e3:.3g} ms/step": r for name, r in results.items()},
        "demos/large_deflection.toml: tip displacement (inner step cost in the legend)",
        out / "large_deflection_tip.png",
    )
    payload = {"t_end": t_end, "cases": {k: {"overrides": v, **results[k]} for k, v in CASES.items()}, "table": text}
    return finish(out, "large_deflection.json", [str(out / "large_deflection_tip.png")], payload, info, t_start)


if __name__ == "__main__":
    sys.exit(main())
