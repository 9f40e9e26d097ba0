"""``flexcreep run | modes | render | validate | explain | warm | bench`` — the command line.

Without a scene file the built-in paper arm is used. ``--set KEY=VALUE`` (repeatable)
overrides a scene field, e.g. ``--set simulation.dt=1e-4 --set bodies.0.modes.count=8``.

Every error ends in one line ``flexcreep: ...`` on standard error and a non-zero exit
(2: the scene or the output folder is wrong, 1: the run failed or was implausible, 130/143: SIGINT/SIGTERM
stopped it; ``--debug`` adds the traceback). On several ranks, an error that only one rank
met ends every rank: that rank reports it and aborts the communicator.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import traceback
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from flexcreep.io.console import outputs_line, quiet_form_compiler
from flexcreep.scene import schema

#: validate and explain check a scene in each process on its own, MPI not initialised (its
#: start-up takes half a second, more on a busy machine): under mpirun every process reports
ALONE = SimpleNamespace(rank=0, size=1)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="flexcreep", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    def scene_args(sp):
        sp.add_argument("scene", nargs="?", help="scene TOML (default: the paper's arm)")
        sp.add_argument(
            "--set", action="append", default=[], metavar="KEY=VALUE", help="override a scene field (repeatable)"
        )
        sp.add_argument(
            "--debug",
            action="store_true",
            help="show the traceback of an error, and log everything (the form compiler's builds "
            "too) to flexcreep.log in the output folder (run) or the working directory",
        )

    run = sub.add_parser("run", help="run a scene and write outputs")
    scene_args(run)
    run.add_argument("--out", default=None, help="output folder (default: out/<scene name>)")
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.add_argument(
        "--resume",
        metavar="DIR",
        help="go on from the last checkpoint in DIR, the output folder of an interrupted run of the same "
        "scene (and --set options) on as many ranks; the run then writes there",
    )
    modes = sub.add_parser("modes", help="natural frequencies of each body's clamped modes")
    scene_args(modes)
    modes.add_argument("--json", action="store_true", help="print JSON")
    modes.add_argument(
        "--spin",
        type=float,
        action="append",
        default=[],
        metavar="OMEGA",
        help="also the frequencies linearised about a steady spin OMEGA [rad/s] about the joint axis (repeatable)",
    )
    modes.add_argument(
        "--spin-range",
        metavar="START:STOP:N",
        type=_spin_range,
        help="N spins from START to STOP [rad/s]: a Campbell diagram",
    )
    modes.add_argument("--png", metavar="PATH", help="write the Campbell diagram to PATH")
    render = sub.add_parser(
        "render", help="a picture (or with --gif an animation) of a run's bodies moving, from its output folder"
    )
    render.add_argument("folder", help="the output folder of a run (its XDMF files)")
    render.add_argument("--field", help="colour by this field (default: von_mises, or |u| where a body lacks it)")
    render.add_argument("--gif", action="store_true", help="one frame per output time into render.gif")
    scene_args(sub.add_parser("validate", help="check a scene without running it"))
    scene_args(sub.add_parser("explain", help="show the terms and defaults a scene resolves to"))
    warm = sub.add_parser(
        "warm",
        help="compile the forms that runs of the built-in scene and these scenes need, into dolfinx's cache "
        "(scripts/setup.sh warms the demos)",
    )
    warm.add_argument("scenes", nargs="*", help="scene TOMLs besides the built-in paper arm")
    warm.add_argument("--debug", action="store_true", help="show the traceback of an error")
    bench = sub.add_parser(
        "bench",
        help="the work-precision report: run the declared sweeps against cached converged references and "
        "write benchmarks.md with its plots (flexcreep/bench.py)",
    )
    bench.add_argument("--quick", action="store_true", help="a smoke run: few points, short runs (~1 min)")
    bench.add_argument(
        "--out",
        default=None,
        help="folder of benchmarks.md and benchmarks/ (default: docs; with --quick bench-out/quick)",
    )
    bench.add_argument(
        "--cache",
        default="bench-out/references",
        help="folder of the cached references (default: bench-out/references)",
    )
    bench.add_argument("--debug", action="store_true", help="show the traceback of an error")
    return p


def _spin_range(text: str) -> list[float]:
    try:
        start, stop, count = text.split(":")
        values = np.linspace(float(start), float(stop), int(count))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--spin-range {text!r}: expected START:STOP:N, e.g. 0:12:25") from None
    if len(values) < 2:
        raise argparse.ArgumentTypeError(f"--spin-range {text!r}: N must be at least 2")
    return values.tolist()


def main(argv: list[str] | None = None) -> int:
    """The command line; every error is reported here (see the module doc)."""
    args = _parser().parse_args(argv)
    if args.command == "render":  # no dolfinx or MPI in this process (flexcreep.io.pictures)
        from flexcreep.io.pictures import pyvista_missing, render

        missing = pyvista_missing()
        if missing:
            print(f"flexcreep render: {missing}", file=sys.stderr)
            return 1
        try:
            print(f"wrote {render(Path(args.folder), args.field, args.gif)}")
        except ValueError as err:
            print(f"flexcreep render: {err}", file=sys.stderr)
            return 2
        return 0
    checks = args.command in ("validate", "explain")
    if checks and "mpi4py.MPI" not in sys.modules:
        import mpi4py

        mpi4py.rc.initialize = False  # see ALONE
    # A process that mpirun did not start is an MPI singleton, for which Open MPI starts a daemon
    # (orted: 0.4 s of wall at every start) unless told that it will spawn no processes, which
    # flexcreep never does; under mpirun (and with MPICH) the setting is ignored.
    os.environ.setdefault("OMPI_MCA_ess_singleton_isolated", "1")
    from mpi4py import MPI

    from flexcreep.io import interrupt

    comm = MPI.COMM_WORLD if MPI.Is_initialized() else ALONE
    say = print if comm.rank == 0 else (lambda *a, **k: None)
    interrupt.install(meshes=not checks)
    try:
        if args.command == "warm":
            from flexcreep.coupling.warm import warm

            quiet_form_compiler()
            return warm([None, *args.scenes], comm, say)
        if args.command == "bench":
            from flexcreep import bench

            out = Path(args.out or ("bench-out/quick" if args.quick else "docs"))
            return bench.main(args.quick, out, Path(args.cache), say)
        return _command(args, comm, say)
    except interrupt.Interrupted as err:
        say(f"flexcreep: {err}", file=sys.stderr)
        return err.exit_code
    except Exception as err:  # anything else: one message, and no rank left waiting
        if args.debug:
            traceback.print_exc()
        if getattr(err, "every_rank", False) or comm.size == 1:  # every rank raised it (fem.collective)
            say(f"flexcreep: error: {type(err).__name__}: {err}", file=sys.stderr)
            return 1
        print(
            f"flexcreep: error on rank {comm.rank} of {comm.size}: {type(err).__name__}: {err}",
            file=sys.stderr,
            flush=True,
        )
        comm.Abort(1)
        return 1  # not reached: Abort ends every rank


def _static(args, scene: dict, out: Path | None, comm, say) -> int:
    """The commands on a static scene (``static.pressure``: coupling.static_path)."""
    if args.command == "validate":
        say(f"{args.scene or 'default scene'}: valid ({scene['name']}, a static pressure path)")
        return 0
    if args.command == "explain":
        what = "static pressure path on the quarter annulus (symmetry supports on both axes, pressure on the bore)"
        say(json.dumps({"scene": scene, "analysis": what}, indent=2, default=str))
        return 0
    if args.command != "run":
        say(f"flexcreep {args.command}: not available for a static scene (static.pressure)", file=sys.stderr)
        return 2
    if args.resume:
        say("flexcreep: --resume: a static scene is not checkpointed; run it again", file=sys.stderr)
        return 2
    from flexcreep.coupling.static_path import run_static
    from flexcreep.io.output import OutputError

    assert out is not None  # the run's folder (above)
    try:
        summary = run_static(scene, out, comm)
    except OutputError as err:
        say(f"flexcreep: {err}", file=sys.stderr)
        return 2
    result = summary["bodies"][scene["bodies"][0]["name"]]
    p_e = result["first_yield_pressure_pa"]
    first = f"{p_e:.6g} Pa" if p_e is not None else "within the first step (raise static.steps to see where)"
    say(f"{scene['name']}: {result['solver']}; first yield at p = {first}")
    say(outputs_line(out))
    return 0


def _command(args, comm, say) -> int:
    try:
        scene = schema.load(args.scene, args.set)
    except schema.SceneError as err:
        say(f"flexcreep: invalid scene: {err}", file=sys.stderr)
        return 2
    out = pictures = None
    if args.command == "run":
        if args.resume and args.out and Path(args.out).resolve() != Path(args.resume).resolve():
            say(
                f"flexcreep: --out {args.out!r} and --resume {args.resume!r}: a resumed run writes to "
                "the folder it resumes (give one of them)",
                file=sys.stderr,
            )
            return 2
        out = Path(args.resume or args.out or Path("out") / scene["name"])
        if comm.rank == 0 and scene["output"]["plots"] and scene["output"]["xdmf"] and not schema.is_static(scene):
            # the pictures' renderer, started before the FE stack's import so that its own imports
            # overlap that and the run (never asked, it ends with this process: its input closes)
            from flexcreep.io.pictures import PeakPictures

            pictures = PeakPictures()
    quiet_form_compiler(_log_file(out or Path.cwd(), comm.rank) if args.debug else None)
    if schema.is_static(scene):
        return _static(args, scene, out, comm, say)
    from flexcreep.coupling import accuracy, deflection
    from flexcreep.scene.builder import build

    plan = build(scene)
    if args.command == "validate":
        say(f"{args.scene or 'default scene'}: valid ({scene['name']})")
        return 0
    if args.command == "explain":
        say(
            json.dumps(
                {
                    "scene": scene,
                    "active_terms": plan.active_terms,
                    "body_terms": plan.body_terms,
                    "deflection": deflection.estimated(plan),
                    **({} if plan.accuracy is None else {"accuracy": accuracy.explain(plan)}),
                },
                indent=2,
                default=str,
            )
        )
        return 0
    from flexcreep.coupling import run as runner
    from flexcreep.io import interrupt
    from flexcreep.io.output import OutputError

    if args.command == "modes":
        spins = [*args.spin, *(args.spin_range or [])]
        result = runner.frequencies(plan, comm, spins)
        for entry in result.values():
            entry["count"] = len(entry["frequencies_hz"])
        if args.png and comm.rank == 0:
            from flexcreep.io.plots import plot_campbell

            plot_campbell(result, args.png, scene["name"])
        if args.json:
            say(json.dumps(result))
            return 0
        for name, entry in result.items():
            if entry.get("system"):
                say(f"{name}: the whole tree, linearised about a steady spin of its first joint")
            elif entry["count"] == 0:
                say(f"{name}: rigid (modes.count = 0), no frequencies")
                continue
            else:
                say(f"{name}: {entry['count']} modes (clamped interface, at rest)")
            for i, value in enumerate(entry["frequencies_hz"], 1):
                say(f"  {i:3d}  {value:12.4f} Hz")
            for point in entry.get("spin", []):
                rates = "".join(f"  divergence rate {r:.4g} 1/s" for r in point["divergence_rates"])
                say(
                    f"  spin {point['omega_rad_s']:g} rad/s: "
                    + ", ".join(f"{f:.4f}" for f in point["frequencies_hz"])
                    + f" Hz{rates}"
                )
        return 0
    try:
        summary = runner.run(
            plan, out, comm, progress=not args.quiet, resume=args.resume is not None, pictures=pictures
        )
    except OutputError as err:
        say(f"flexcreep: {err}", file=sys.stderr)
        return 2
    except runner.RunFailed as err:
        say(f"flexcreep: run {err.status}: {err}", file=sys.stderr)
        stop = interrupt.requested(comm) if err.status == "interrupted" else None
        return 1 if stop is None else stop.exit_code
    wall = summary["wall_seconds"]
    say(
        f"{scene['name']}: {summary['steps']} steps to t = {summary['t_final']:.4g} s in "
        f"{wall['total']:.2f} s ({summary['microseconds_per_step']:.0f} µs/step)"
    )
    say(outputs_line(out))
    if "skipped" in summary.get("pictures", {}):
        say(f"flexcreep: no pictures: {summary['pictures']['skipped']}", file=sys.stderr)
    return 0


def _log_file(folder: Path, rank: int) -> Path:
    """flexcreep.log in ``folder`` (created) for rank 0, flexcreep.rank<r>.log for the others."""
    folder.mkdir(parents=True, exist_ok=True)
    return folder / ("flexcreep.log" if rank == 0 else f"flexcreep.rank{rank}.log")


if __name__ == "__main__":
    sys.exit(main())
