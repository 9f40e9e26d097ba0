#!/usr/bin/env python
"""flexcreep body set-up benchmark: what a finite-element link costs before its time loop.

    python benchmarks/setup.py [--divisions 60,6,2] [--modes 6] [--out bench-out]
    mpirun -n 2 python benchmarks/setup.py --divisions 120,12,4

A benchmark, not a test: it prints a table of the set-up phases of one link and writes
``<out>/setup-<divisions>-<ranks>.json``. See benchmarks/README.md ("Body set-up").

The link is the paper's arm as a 3-D box (1 × 0.1 × 0.04 m, steel, P2 tetrahedra on the
given divisions; a rectangle for two divisions). The phases are those of a run with
geometric stiffening and a gravity correction: the mesh (read from the cache, generated
the first time), the body (function space, clamp, facet measures), the modes (operators
and the SLEPc shift-invert eigenproblem), one static correction (the unit gravity state
a_y) and the reduction with the K_σ of three unit states (omega_z2, alpha_z, a_y). A
first, untimed set-up of a 2-division mesh warms the form cache.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # run from a checkout without installing

from mpi4py import MPI  # noqa: E402

from benchmarks.core import COMM, banner, finish, table  # noqa: E402
from flexcreep.fem.body import BodyModel, FlexibleBody  # noqa: E402
from flexcreep.fem.mesh import LinkGeometry, MeshSpec, link_mesh  # noqa: E402
from flexcreep.materials.elastic import IsotropicElastic  # noqa: E402

STEEL = IsotropicElastic(E=2.0e11, nu=0.29, density=7850.0)
STATES = ("omega_z2", "alpha_z", "a_y")


def phase_timer(comm, seconds: dict, cpu: dict):
    """``phase(name, work)``: runs work() between barriers, records its wall seconds and the
    slowest rank's CPU seconds under ``name``, returns its result."""

    def phase(name, work):
        comm.barrier()
        t0, c0 = time.perf_counter(), time.process_time()
        result = work()
        cpu[name] = comm.allreduce(time.process_time() - c0, op=MPI.MAX)
        comm.barrier()
        seconds[name] = time.perf_counter() - t0
        return result

    return phase


def set_up(divisions: tuple[int, ...], n_modes: int) -> dict:
    """Wall and CPU seconds of each set-up phase (the slowest rank's CPU), dofs, frequencies [Hz]."""
    kind = "box" if len(divisions) == 3 else "rectangle"
    geometry = LinkGeometry(kind, 1.0, 0.1, 0.04)
    seconds, cpu = {}, {}
    phase = phase_timer(COMM, seconds, cpu)

    link = phase("mesh", lambda: link_mesh(geometry, MeshSpec(divisions=divisions), COMM))
    body = phase("body", lambda: FlexibleBody(link, BodyModel(geometry, STEEL, degree=2), "arm"))
    omegas = phase("modes", lambda: body.compute_modes(n_modes).copy())
    phase("correction", lambda: body.add_static_corrections([body.unit_load_form("a_y")]))
    phase("reduce + K_σ", lambda: body.reduce(n_modes, STATES))
    seconds["total"], cpu["total"] = sum(seconds.values()), sum(cpu.values())
    dofs = body.V.dofmap.index_map.size_global * body.V.dofmap.index_map_bs
    peak = COMM.allreduce(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, op=MPI.MAX)
    return {
        "divisions": list(divisions),
        "dofs": dofs,
        "modes": n_modes,
        "seconds": seconds,
        "cpu_seconds": cpu,
        "peak_rss_mb_per_rank": peak,
        "frequencies_hz": (omegas / (2 * 3.141592653589793)).tolist(),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--divisions", default="60,6,2", help="cells per direction (default 60,6,2)")
    p.add_argument("--modes", type=int, default=6, help="eigenmodes (default 6)")
    p.add_argument("--out", default="bench-out", help="output folder (default: bench-out)")
    args = p.parse_args(argv)
    divisions = tuple(int(d) for d in args.divisions.split(","))
    out = Path(args.out)
    info, t_start = banner("set-up", False) if COMM.rank == 0 else ({}, time.perf_counter())
    set_up(tuple(2 for _ in divisions), 2)  # warm the form cache
    result = set_up(divisions, args.modes)
    if COMM.rank != 0:
        return 0
    s, c = result["seconds"], result["cpu_seconds"]
    text = table(
        f"Set-up of a P2 link on {list(divisions)} ({result['dofs']} dofs, {args.modes} modes, "
        f"{COMM.size} rank{'s' * (COMM.size > 1)}) [s]",
        ["", *s],
        [["wall", *(f"{v:.2f}" for v in s.values())], ["CPU", *(f"{v:.2f}" for v in c.values())]],
        f"frequencies [Hz]: {', '.join(f'{f:.6g}' for f in result['frequencies_hz'])}\n"
        f"peak memory {result['peak_rss_mb_per_rank']:.0f} MB per rank; CPU: the slowest rank's",
    )
    out.mkdir(parents=True, exist_ok=True)
    name = f"setup-{'x'.join(map(str, divisions))}-{COMM.size}.json"
    return finish(out, name, [], {**result, "ranks": COMM.size, "table": text}, info, t_start)


if __name__ == "__main__":
    sys.exit(main())
