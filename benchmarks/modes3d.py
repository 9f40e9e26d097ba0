#!/usr/bin/env python
"""flexcreep 3-D modes benchmark: a box link's operators and eigenmodes on 1 and 2 ranks.

    python benchmarks/modes3d.py [--divisions 120,12,6] [--modes 10] [--ranks 1,2] [--lu]
                                 [--timeout 1800] [--out bench-out]

A benchmark, not a test: it runs itself under ``mpirun -n R`` for each rank count R (with a
timeout), prints the finite-element phases per rank count, the speed-up of the last rank count
over the first and the frequencies' agreement, and writes ``<out>/modes3d-<divisions>.json``.
See benchmarks/README.md ("3-D modes on 2 ranks").

The link is the paper's arm as a 3-D box (1 × 0.1 × 0.04 m, steel, P2 tetrahedra; [120, 12, 6]
gives 234 975 dofs). The phases are those of FlexibleBody: the mesh (read from the cache; the
first run generates it, untimed), the body (space, clamp, measures), the assembly of K and M,
the factorisation of K (the body's MUMPS LDLᵀ) and the eigenproblem (SLEPc Krylov–Schur
shift-invert about 0 through that factorisation, and the modes' post-processing). A first,
untimed set-up of a 2-division box warms the form cache. ``--lu`` adds a 1-rank run with the
previous solver (MUMPS LU, forced through the body's PETSc options prefix) whose frequencies
the others are compared with.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # run from a checkout without installing

PHASES = ("mesh", "body", "assemble", "factor", "eigen")
LU_OPTIONS = "-flexcreep_arm_static_pc_type lu -flexcreep_arm_static_pc_factor_mat_solver_type mumps"


def blas_library() -> str:
    """The BLAS shared library this process loaded (MUMPS's dense kernels run in it)."""
    with open("/proc/self/maps") as maps:
        names = {line.split()[-1] for line in maps if "blas" in line.split()[-1]}
    return ", ".join(sorted(names)) or "unknown"


def worker(divisions: tuple[int, ...], n_modes: int, out: Path) -> None:
    """Time the phases on COMM_WORLD; rank 0 writes the record to ``out``."""
    import numpy as np
    from mpi4py import MPI

    from benchmarks.setup import STEEL as steel
    from benchmarks.setup import phase_timer
    from flexcreep.fem.body import BodyModel, FlexibleBody
    from flexcreep.fem.mesh import LinkGeometry, MeshSpec, generated_counts, link_mesh

    comm = MPI.COMM_WORLD
    geometry = LinkGeometry("box", 1.0, 0.1, 0.04)

    def set_up(divisions, n_modes):
        seconds, cpu = {}, {}
        phase = phase_timer(comm, seconds, cpu)

        link = phase("mesh", lambda: link_mesh(geometry, MeshSpec(divisions=divisions), comm))
        body = phase("body", lambda: FlexibleBody(link, BodyModel(geometry, steel, degree=2), "arm"))
        phase("assemble", lambda: (body.operator("K"), body.operator("M")))
        phase("factor", body.stiffness_solver)
        omegas = phase("eigen", lambda: body.compute_modes(n_modes).copy())
        return body, omegas, seconds, cpu

    set_up(tuple(2 for _ in divisions), 2)  # warm the form cache
    if comm.rank == 0:  # generate the mesh once, untimed (the timed phase reads the cached one)
        generated_counts(geometry, MeshSpec(divisions=divisions), 2)
    comm.barrier()
    body, omegas, seconds, cpu = set_up(divisions, n_modes)
    factor = body.stiffness_solver().getPC().getFactorMatrix()
    peak = comm.allreduce(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, op=MPI.MAX)
    record = {
        "ranks": comm.size,
        "dofs": body.V.dofmap.index_map.size_global * body.V.dofmap.index_map_bs,
        "seconds": {**seconds, "fe_total": sum(seconds.values())},
        "cpu_seconds": {**cpu, "fe_total": sum(cpu.values())},
        "factor": {
            "pc": body.stiffness_solver().getPC().getType(),
            "flops": factor.getMumpsRinfog(3),
            "entries": factor.getMumpsInfog(29),
            "ordering": {0: "AMD", 2: "AMF", 3: "SCOTCH", 4: "PORD", 5: "METIS", 6: "QAMD"}.get(
                factor.getMumpsInfog(7), str(factor.getMumpsInfog(7))
            ),
        },
        "peak_rss_mb_per_rank": peak,
        "blas": blas_library(),
        "frequencies_hz": (np.asarray(omegas) / (2 * np.pi)).tolist(),
        "loadavg_end": list(os.getloadavg()),
    }
    if comm.rank == 0:
        out.write_text(json.dumps(record))


def launch(ranks: int, args, extra_options: str = "") -> dict:
    """One worker run under mpirun; its record (or the reason it has none)."""
    with tempfile.TemporaryDirectory() as tmp:
        result = Path(tmp) / "record.json"
        cmd = ["mpirun", "-n", str(ranks), "--oversubscribe", "--allow-run-as-root", "-x", "PYTHONPATH"]
        cmd += ["-x", "PETSC_OPTIONS", *(["-x", "LD_LIBRARY_PATH"] if "LD_LIBRARY_PATH" in os.environ else [])]
        cmd += [sys.executable, __file__, "--worker", str(result), "--divisions", args.divisions]
        cmd += ["--modes", str(args.modes)]
        env = {**os.environ, "PYTHONPATH": str(ROOT), "PETSC_OPTIONS": extra_options}
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=args.timeout)
        except subprocess.TimeoutExpired:
            return {"ranks": ranks, "error": f"timed out after {args.timeout} s"}
        if proc.returncode != 0 or not result.exists():
            return {"ranks": ranks, "error": f"exit {proc.returncode}: {proc.stderr.strip()[-400:]}"}
        return {**json.loads(result.read_text()), "wall_with_startup": time.perf_counter() - t0}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--divisions", default="120,12,6", help="box cells per direction (default 120,12,6)")
    p.add_argument("--modes", type=int, default=10, help="eigenmodes (default 10)")
    p.add_argument("--ranks", default="1,2", help="rank counts to run (default 1,2)")
    p.add_argument("--lu", action="store_true", help="also run the previous solver (MUMPS LU) on 1 rank")
    p.add_argument("--timeout", type=float, default=1800.0, help="seconds per run (default 1800)")
    p.add_argument("--out", default="bench-out", help="output folder (default: bench-out)")
    p.add_argument("--worker", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    divisions = tuple(int(d) for d in args.divisions.split(","))
    if len(divisions) != 3 or min(divisions) < 1:
        p.error(f"--divisions {args.divisions!r}: need three positive integers (a box)")
    if args.worker:
        worker(divisions, args.modes, Path(args.worker))
        return 0

    from benchmarks.core import banner, finish, table

    info, t_start = banner("3-D modes", False)
    runs = [launch(int(r), args) for r in args.ranks.split(",")]
    reference = launch(1, args, LU_OPTIONS) if args.lu else None
    good = [r for r in runs if "error" not in r]
    for r in (*runs, reference):
        if r is not None and "error" in r:
            print(f"{r['ranks']} rank(s): {r['error']}", flush=True)
    if not good:
        return 1
    base = good[0]
    rows = []
    for r in good:
        s = r["seconds"]
        rows.append(
            [
                r["ranks"],
                *(f"{s[k]:.2f}" for k in (*PHASES, "fe_total")),
                f"{r['cpu_seconds']['fe_total']:.2f}",
                f"{base['seconds']['fe_total'] / s['fe_total']:.2f}",
                f"{r['factor']['flops']:.3g}",
                f"{r['peak_rss_mb_per_rank']:.0f}",
            ]
        )

    def agreement(r):
        import numpy as np

        a, b = np.asarray(base["frequencies_hz"]), np.asarray(r["frequencies_hz"])
        return float(np.max(np.abs(a - b) / a))

    notes = [f"frequencies [Hz]: {', '.join(f'{f:.8g}' for f in base['frequencies_hz'])}"]
    notes += [
        f"{r['ranks']} ranks against {base['ranks']}: max relative difference {agreement(r):.1e}" for r in good[1:]
    ]
    if reference is not None and "error" not in reference:
        notes.append(
            f"previous solver (LU, 1 rank): FE total {reference['seconds']['fe_total']:.2f} s "
            f"(factor {reference['seconds']['factor']:.2f} s, eigen {reference['seconds']['eigen']:.2f} s, "
            f"{reference['factor']['flops']:.3g} flops); max relative difference {agreement(reference):.1e}"
        )
    notes.append(
        f"factorisation: MUMPS {base['factor']['pc']}, {base['factor']['ordering']} ordering; BLAS {base['blas']}; "
        f"load average at the end {max(r['loadavg_end'][0] for r in good):.2f}"
    )
    text = table(
        f"P2 box link on {list(divisions)} ({base['dofs']} dofs), {args.modes} modes: wall seconds (slowest rank)",
        ["ranks", *PHASES, "FE total", "FE CPU", "speed-up", "factor flops", "MB/rank"],
        rows,
        "\n".join(notes),
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = f"modes3d-{'x'.join(map(str, divisions))}.json"
    payload = {
        "divisions": list(divisions),
        "modes": args.modes,
        "runs": runs,
        "lu_reference": reference,
        "table": text,
    }
    return finish(out, name, [], payload, info, t_start)


if __name__ == "__main__":
    sys.exit(main())
