#!/usr/bin/env python
"""flexcreep nodal-body benchmark: per-step cost of a body on its full nodal coordinates.

    python benchmarks/nodal.py [--out bench-out] [--quick]
    mpirun -n 2 python benchmarks/nodal.py [--out bench-out] [--quick]

A benchmark, not a test: it prints a table and writes ``<out>/nodal.json``. See
benchmarks/README.md ("Nodal bodies"). The paper arm (default scene, on its SwingingLink
path) with the link nodal (bodies[].coordinates = "nodal") on meshes of growing size, each
against the same mesh with 6 modes: µs per step of the time loop (probes included) and the
set-up seconds, on as many ranks as it is started on. The nodal body's per-step terms are
sparse (its mesh's nonzeros), its iteration matrix is solved by each
``simulation.linear_solver``: SuperLU on every rank's copy (the default), MUMPS or GMRES with
BoomerAMG over the ranks (fem.dynamics_solver).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.core import COMM, NO_FILES, banner, bench_args, finish, table  # noqa: E402
from flexcreep.coupling.run import run  # noqa: E402
from flexcreep.scene.builder import build  # noqa: E402
from flexcreep.scene.schema import load  # noqa: E402

#: P2 meshes of 400, 1200, 2200 and 10 500 free dofs (4 n_x (2 n_y + 1))
MESHES = [(20, 2), (60, 2), (50, 5), (125, 10)]
STEPS = {(20, 2): 100, (60, 2): 40, (50, 5): 20, (125, 10): 10}
SOLVERS = ("superlu", "mumps", "iterative")


def per_step(divisions: tuple[int, int], coordinates: str, steps: int, folder: Path, solver: str = "superlu") -> dict:
    overrides = [
        *NO_FILES,
        f"bodies.0.mesh.divisions={list(divisions)}",
        f"bodies.0.coordinates='{coordinates}'",
        f"simulation.t_end={steps * 1e-4!r}",
        f"simulation.linear_solver='{solver}'",
    ]
    summary = run(build(load(None, overrides)), folder / f"{coordinates}{divisions}", COMM, progress=False)
    seconds = summary["wall_seconds"]
    return {
        "coordinates": summary["bodies"]["link"]["modes"],
        "us_per_step": summary["microseconds_per_step"],
        "setup_s": seconds["total"] - seconds.get("time stepping", 0.0),
    }


def main(argv=None) -> int:
    args, out = bench_args("flexcreep nodal-body benchmark", argv, "the two smallest meshes only")
    info, t_start = banner("nodal-body", args.quick)
    meshes = MESHES[:2] if args.quick else MESHES
    rows, results = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for divisions in meshes:
            steps = STEPS[divisions]
            nodal = {solver: per_step(divisions, "nodal", steps, Path(tmp), solver) for solver in SOLVERS}
            modal = per_step(divisions, "modal", steps, Path(tmp))
            results.append({"divisions": list(divisions), "nodal": nodal, "modal": modal})
            rows.append(
                [
                    f"{divisions[0]}x{divisions[1]}",
                    nodal["superlu"]["coordinates"],
                    *(f"{nodal[solver]['us_per_step'] / 1e3:.1f}" for solver in SOLVERS),
                    f"{modal['us_per_step'] / 1e3:.2f}",
                    f"{nodal['superlu']['setup_s']:.2f}",
                    f"{modal['setup_s']:.2f}",
                ]
            )
    if COMM.rank:
        return 0
    table(
        f"paper arm, P2 link: nodal against 6 modes ({COMM.size} rank{'s' if COMM.size > 1 else ''})",
        ["mesh", "dofs", *(f"nodal {s} ms/step" for s in SOLVERS), "modal ms/step", "nodal set-up s", "modal set-up s"],
        rows,
    )
    return finish(out, "nodal.json", [], {"meshes": results}, info, t_start)


if __name__ == "__main__":
    sys.exit(main())
