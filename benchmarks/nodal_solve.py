#!/usr/bin/env python
"""flexcreep nodal solve benchmark: a Newton iteration of a plastic 3-D body, on 1 and 2 ranks.

    python benchmarks/nodal_solve.py [--out bench-out] [--quick] [--ranks 1,2] [--clock cpu|wall]

A benchmark, not a test: it measures, prints an aligned table and writes
``<out>/nodal_solve.json``. See benchmarks/README.md ("Nodal solve benchmark").

A 3-D P2 cantilever box (1 × 0.1 × 0.1 m, clamped root, a uniform downward shear traction
on its tip face), steel with von Mises plasticity and linear hardening H = E/100, on ~1e4
and ~1e5 dofs (``--quick``: ~2e3 and ~1e4). An elastic step to 0.8 P_y (P_y = σ_y t h²/6L,
beam theory) and then the measured plastic step to 1.3 P_y, one SNES solve
(``fem.nodal.NodalStatics``), with the direct (MUMPS LU) and the iterative (GMRES + BoomerAMG)
linear solver (the iterative one only at ~1e5 dofs, see SIZES). Per Newton correction:
the quadrature update (strains at the points and the return mapping), of which the return
mapping alone, the assembly of ∫Bᵀσ and ∫Bᵀ D_alg B, and the rest of the SNES solve (the
KSP solves and SNES's vector work); the point updates per second per core (each rank's
points over its return-mapping seconds, the slowest rank). Target (issue 11): ≥ 1e6 von
Mises point-updates per second per core. Each rank count runs as its own ``mpirun`` (the
benchmark starts them).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # run from a checkout without installing

TARGET_RATE = 1e6  # von Mises point-updates per second per core
L, H, T = 1.0, 0.1, 0.1
E, NU, SIGMA_Y = 200e9, 0.3, 250e6
BOTH = ("direct", "iterative")
# (box divisions: P2 tets, 6 per box; the linear solvers). MUMPS on ~1e5 dofs of 3-D P2 is left
# out of the full run: its factor fill makes one correction cost minutes on this machine.
SIZES = {
    "quick": (((12, 2, 2), BOTH), ((20, 4, 4), BOTH)),
    "full": (((20, 4, 4), BOTH), ((48, 9, 9), ("iterative",))),
}


#: the clocks of --clock: CPU seconds of this process (the default: on a shared machine wall
#: seconds count the other users' time) or wall seconds
CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}


class TimedMaterial:
    """The constitutive protocol of ``state`` with the seconds (by ``clock``) and points of its
    updates."""

    def __init__(self, state, clock):
        self.state, self.clock, self.seconds, self.points = state, clock, 0.0, 0

    def update(self, strain, *args):
        start = self.clock()
        result = self.state.update(strain, *args)
        self.seconds += self.clock() - start
        self.points += len(strain)
        return result

    def commit(self):
        self.state.commit()

    def revert(self):
        self.state.revert()


def case(divisions, linear_solver: str, clock_name: str = "cpu") -> dict:
    """One plastic step of the box on COMM_WORLD, timed by CLOCKS[clock_name]: the row of the
    table (on every rank)."""
    import numpy as np
    import ufl
    from dolfinx import fem
    from mpi4py import MPI
    from petsc4py import PETSc

    from flexcreep.fem.body import BodyModel, FlexibleBody
    from flexcreep.fem.mesh import LinkGeometry, MeshSpec, link_mesh
    from flexcreep.fem.nodal import NodalStatics
    from flexcreep.fem.quadrature import QuadratureBridge
    from flexcreep.materials.elastic import IsotropicElastic
    from flexcreep.materials.plastic_state import PlasticState
    from flexcreep.materials.plasticity import Hardening

    comm = MPI.COMM_WORLD
    start = time.perf_counter()
    geometry = LinkGeometry("box", L, H, T)
    material = IsotropicElastic(E=E, nu=NU, density=7850.0)
    body = FlexibleBody(link_mesh(geometry, MeshSpec(divisions=divisions), comm), BodyModel(geometry, material), "box")
    bridge = QuadratureBridge(body)
    statics = NodalStatics(body, bridge, linear_solver=linear_solver)
    statics.clock = clock = CLOCKS[clock_name]
    state = TimedMaterial(PlasticState(material, Hardening(SIGMA_Y, isotropic=E / 100), bridge.n_points, "3d"), clock)
    traction = fem.Constant(body.mesh, np.array([0.0, -1.0 / body.tip_area, 0.0], dtype=PETSc.ScalarType))
    load = body.vector(ufl.inner(traction, ufl.TestFunction(body.V)) * body.ds_tip)  # a unit tip force
    setup = time.perf_counter() - start
    P_y = SIGMA_Y * T * H**2 / (6 * L)
    statics.load_path(state, load, [0.8 * P_y], 0.1 * P_y)  # elastic (and the forms' first use)
    statics.timings = dict.fromkeys(statics.timings, 0.0)
    state.seconds, state.points = 0.0, 0
    start, wall = clock(), time.perf_counter()
    steps = statics.load_path(state, load, [1.3 * P_y], 1e-3 * P_y)
    seconds, wall = clock() - start, time.perf_counter() - wall
    corrections = sum(s.iterations for s in steps)
    slowest = comm.allreduce(state.seconds, op=MPI.MAX)
    rate = comm.allreduce(state.points / state.seconds, op=MPI.MIN)
    yielding = comm.allreduce(int((state.state.p > 0).sum()), op=MPI.SUM)
    per = {k: comm.allreduce(v, op=MPI.MAX) / corrections for k, v in statics.timings.items()}
    return {
        "ranks": comm.size,
        "divisions": list(divisions),
        "dofs": body.V.dofmap.index_map.size_global * body.dim,
        "points": comm.allreduce(bridge.n_points, op=MPI.SUM),
        "yielding_points": yielding,
        "linear_solver": linear_solver,
        "steps": len(steps),
        "corrections": corrections,
        "residuals": steps[-1].residuals,
        "linear_iterations": statics._snes.getLinearSolveIterations(),
        "setup_seconds": comm.allreduce(setup, op=MPI.MAX),
        "clock": clock_name,
        "step_seconds": comm.allreduce(seconds, op=MPI.MAX),
        "step_wall_seconds": comm.allreduce(wall, op=MPI.MAX),
        "update_per_iteration": per["update"],
        "return_map_per_iteration": slowest / corrections,
        "assembly_per_iteration": per["assembly"],
        "solve_per_iteration": per["solve"],
        "point_updates_per_second_per_core": rate,
    }


def worker(sizes, clock_name: str, out: Path) -> None:
    """The rows of ``sizes`` into ``out``, rewritten after each case (a long run that is cut
    short keeps the rows it measured)."""
    from mpi4py import MPI

    rows = []
    for divisions, solvers in sizes:
        for solver in solvers:
            rows.append(case(tuple(divisions), solver, clock_name))
            if MPI.COMM_WORLD.rank == 0:
                out.write_text(json.dumps(rows))


def launch(ranks: int, quick: bool, clock_name: str, scratch: Path) -> list[dict]:
    """Run the worker on ``ranks`` MPI ranks; its rows."""
    out = scratch / f"rows_{ranks}.json"
    command = [sys.executable, __file__, "--worker", str(out), "--clock", clock_name, *(["--quick"] if quick else [])]
    if ranks > 1:
        if shutil.which("mpirun") is None:
            raise SystemExit(f"--ranks {ranks} needs mpirun, which is not on PATH")
        root = ["--allow-run-as-root"] if os.geteuid() == 0 else []
        command = ["mpirun", "-n", str(ranks), "--oversubscribe", *root, *command]
    # env: the environment Python started with, not the one MPI's start-up here added to
    # (a singleton's variables make the child mpirun fail silently)
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, env=dict(os.environ))
    return json.loads(out.read_text())


def main(argv=None) -> int:
    from benchmarks.core import banner, finish, table, verdict

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="bench-out", help="output folder (default: bench-out)")
    p.add_argument("--quick", action="store_true", help="smaller bodies (~2e3 and ~1e4 dofs)")
    p.add_argument("--ranks", default="1,2", help="MPI rank counts, comma-separated (default: 1,2)")
    p.add_argument("--clock", choices=sorted(CLOCKS), default="cpu", help="cpu (process seconds, default) or wall")
    p.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    mode = "quick" if args.quick else "full"
    if args.worker:
        worker(SIZES[mode], args.clock, args.worker)
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    info, t_start = banner("nodal solve", args.quick)
    with tempfile.TemporaryDirectory() as scratch:
        rows = [
            row
            for ranks in map(int, args.ranks.split(","))
            for row in launch(ranks, args.quick, args.clock, Path(scratch))
        ]
    lines = [
        [
            r["dofs"],
            r["points"],
            f"{r['yielding_points'] / r['points']:.2f}",
            r["ranks"],
            r["linear_solver"],
            r["corrections"],
            r["linear_iterations"],
            f"{r['update_per_iteration'] * 1e3:.1f}",
            f"{r['return_map_per_iteration'] * 1e3:.1f}",
            f"{r['assembly_per_iteration'] * 1e3:.1f}",
            f"{r['solve_per_iteration'] * 1e3:.1f}",
            f"{r['point_updates_per_second_per_core']:.3g}",
            verdict(r["point_updates_per_second_per_core"] >= TARGET_RATE),
        ]
        for r in rows
    ]
    text = table(
        f"Plastic step of a 3-D P2 box (von Mises, H = E/100): per Newton correction ({args.clock} ms; slowest rank)",
        [
            "dofs",
            "points",
            "yielded",
            "ranks",
            "KSP",
            "Newton",
            "KSP its",
            "update",
            "return map",
            "assembly",
            "solve",
            "updates/s/core",
            "≥ 1e6/s",
        ],
        lines,
        "update: strains at the points + return mapping; solve: the rest of SNES's solve (KSP + vector work)",
    )
    payload = {
        "mode": mode,
        "clock": args.clock,
        "sizes": SIZES[mode],
        "target_rate": TARGET_RATE,
        "rows": rows,
        "tables": [text],
    }
    return finish(out, "nodal_solve.json", [], payload, info, t_start)


if __name__ == "__main__":
    sys.exit(main())
