"""``flexcreep bench``: the work-precision report, ``docs/benchmarks.md``.

The sweeps are declared in :data:`SCENES` and :data:`SWEEPS` (one table: scene, the
overrides of each point, the reference). Every point is a real :func:`coupling.run.run` of
the scene as a user runs it (probes recorded, XDMF and plots off) in a temporary folder; its
cost is ``summary.json``'s time-loop wall seconds (``wall_seconds["time stepping"]``, probe
recording included) and its total; its error is :func:`coupling.accuracy.difference` of the
scene's probe, max_t |y − y_ref| / max_t |y_ref| on the point's steps, against the converged
reference of its sweep.

References are computed once and cached in ``<cache>/<key>/`` (``probes.csv``,
``summary.json``). The key hashes the scene file's text, the reference's overrides, the
versions of dolfinx and numpy, and the source of the physics: every ``flexcreep/**/*.py``
outside ``io/``, ``cli.py``, ``bench.py`` and ``scene/docs.py``. Any change there computes
the reference again; deleting the cache folder does too.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: every point: no files but probes.csv; the compiled step where one exists also for short runs
#: (simulation.kernel = auto takes it from 5000 steps, for the start-up, which the loop time leaves out)
QUIET = ("output.xdmf=false", "output.plots=false", "simulation.kernel=compiled")
#: a short run per scene before its first point: forms, meshes and kernels loaded outside the timings
WARM = ("simulation.dt=0.001", "simulation.t_end=0.01")
TOLERANCES = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
#: points whose loop takes less than this are run REPEATS times, the fastest kept (timing noise)
SHORT_LOOP_S = 1.0
REPEATS = 3

Points = tuple[tuple[str, tuple[str, ...]], ...]  # (label, the point's overrides) per point
Row = dict[str, Any]  # a run's numbers, or a report's
Say = Callable[..., None]


@dataclass(frozen=True)
class Scene:
    """A reference scene: its file (None: the built-in paper arm), the overrides that make the
    case (time span, gravity), the probe column and the converged reference's discretization."""

    title: str
    file: str | None
    probe: str
    case: tuple[str, ...]
    reference: tuple[str, ...]
    #: --quick: the case and reference (None: the scene is left out of the quick run)
    quick_case: tuple[str, ...] | None = None
    quick_reference: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Sweep:
    """One parameter varied on a base (the reference's discretization with ``base`` on top);
    ``reference`` adds to the scene's reference (a mesh sweep's finer mesh); ``quick`` picks
    the points of the quick run (empty: not in it)."""

    scene: str
    parameter: str
    points: Points
    base: tuple[str, ...] = ()
    reference: tuple[str, ...] = ()
    quick: tuple[int, ...] = ()
    note: str = ""
    #: error against the scene's model reference, so the sweep enters the fronts
    fronts: bool = True


def values(key: str, *items: float) -> Points:
    """Points setting one scene field to each of ``items``."""
    return tuple((f"{v:g}" if isinstance(v, float) else str(v), (f"{key}={v!r}",)) for v in items)


def modes(count: int, bodies: int = 1, corrections: bool = False) -> tuple[str, ...]:
    extra = '["inertial"]' if corrections else "[]"
    return tuple(
        o for j in range(bodies) for o in (f"bodies.{j}.modes.count={count}", f"bodies.{j}.modes.corrections={extra}")
    )


def mode_points(counts: tuple[int, ...], bodies: int = 1, corrections: bool = False) -> Points:
    label = " + corr." if corrections else ""
    return tuple((f"{n}{label}", modes(n, bodies, corrections)) for n in counts)


def meshes(*items: tuple[int, tuple[int, int]]) -> Points:
    return tuple(
        (f"P{p} [{d[0]},{d[1]}]", (f"bodies.0.mesh.order={p}", f"bodies.0.mesh.divisions=[{d[0]},{d[1]}]"))
        for p, d in items
    )


ARM_2S = ("simulation.t_end=2.0", "simulation.dt=1e-4")
ARM_QUICK = ("simulation.t_end=0.2",)
NO_GRAVITY = ("gravity=[0.0,0.0,0.0]",)
ARM_REF = ("simulation.dt=1.25e-05", *modes(12))
ARM_REF_QUICK = ("simulation.dt=2.5e-05", *modes(10))
SPIN_REF = ("simulation.dt=2.5e-04", *modes(12, corrections=True))
SPIN_REF_QUICK = ("simulation.dt=6.25e-04", *modes(8))

SCENES: dict[str, Scene] = {
    "paper_arm_no_gravity": Scene(
        "Paper arm without gravity, 0–2 s", None, "link_tip_uy", (*ARM_2S, *NO_GRAVITY), ARM_REF,
        (*ARM_QUICK, *NO_GRAVITY), ARM_REF_QUICK,
    ),
    "paper_arm": Scene("Paper arm with gravity, 0–2 s", None, "link_tip_uy", ARM_2S, ARM_REF),
    "paper_arm_creep": Scene(
        "Paper arm after 1.5e6 s of creep under gravity (demos/paper_sim1.toml), 0–0.2 s",
        "demos/paper_sim1.toml", "link_tip_uy", (), ARM_REF,
    ),
    "spin_up_4": Scene(
        "Spin-up to ωs = 4 rad/s (demos/spin_up.toml), 0–20 s", "demos/spin_up.toml", "beam_tip_uy",
        ("parameters.ws=4.0",), SPIN_REF, ("parameters.ws=4.0",), SPIN_REF_QUICK,
    ),
    "spin_up_10": Scene(
        "Spin-up to ωs = 10 rad/s (demos/spin_up.toml), 0–20 s", "demos/spin_up.toml", "beam_tip_uy",
        ("parameters.ws=10.0",), SPIN_REF,
    ),
    "two_link_arm": Scene(
        "Two-link arm (demos/two_link_arm.toml), 0–1 s", "demos/two_link_arm.toml", "forearm_angle",
        ("simulation.t_end=1.0",), ("simulation.dt=6.25e-05", *modes(8, bodies=2)),
    ),
}  # fmt: skip

SWEEPS: tuple[Sweep, ...] = (
    # paper arm without gravity: the acceptance front (1e-3 in <= 0.5 s of loop)
    Sweep("paper_arm_no_gravity", "dt", values("simulation.dt", 4e-4, 2e-4, 1.25e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5),
          quick=(0, 1, 3, 5)),
    Sweep("paper_arm_no_gravity", "dt, 6 modes", values("simulation.dt", 4e-4, 2e-4, 1.25e-4, 1e-4, 5e-5),
          base=modes(6)),
    Sweep("paper_arm_no_gravity", "modes", mode_points((1, 2, 4, 6, 8)), base=("simulation.dt=2.5e-05",),
          quick=(1, 2)),
    Sweep("paper_arm_no_gravity", "modes + inertial corrections", mode_points((1, 2, 4, 6), corrections=True),
          base=("simulation.dt=2.5e-05",)),
    Sweep("paper_arm_no_gravity", "ρ∞ (dt 2e-4)", values("simulation.rho_inf", 0.6, 0.8, 0.9, 1.0),
          base=("simulation.dt=2e-4",)),
    Sweep("paper_arm_no_gravity", "mesh", meshes((1, (20, 2)), (1, (40, 4)), (2, (10, 1)), (2, (20, 2)),
          (2, (40, 4))), base=("simulation.dt=1e-4", *modes(6)),
          reference=("simulation.dt=1e-4", *modes(6), "bodies.0.mesh.divisions=[80,8]"), fronts=False,
          note="against P2 [80,8] at the same modes and dt: the spatial error, which the loop does not see"),
    # paper arm with gravity and after creep
    Sweep("paper_arm", "dt", values("simulation.dt", 4e-4, 2e-4, 1e-4, 5e-5, 2.5e-5)),
    Sweep("paper_arm", "modes", mode_points((2, 4, 6)), base=("simulation.dt=2.5e-05",)),
    Sweep("paper_arm_creep", "dt", values("simulation.dt", 4e-4, 2e-4, 1e-4, 5e-5)),
    # spin-up: the acceptance front (1e-5 in <= 0.3 s of loop at 4 rad/s)
    Sweep("spin_up_4", "dt", values("simulation.dt", 1e-2, 5e-3, 4e-3, 2.5e-3, 2e-3, 1e-3, 5e-4, 2.5e-4),
          quick=(0, 1, 3)),
    Sweep("spin_up_4", "modes", mode_points((1, 2, 4, 6, 8)), base=("simulation.dt=1e-3",)),
    Sweep("spin_up_4", "modes + inertial corrections", mode_points((1, 2, 4, 6), corrections=True),
          base=("simulation.dt=1e-3",)),
    Sweep("spin_up_4", "dt, 4 modes + corrections", values("simulation.dt", 1e-2, 5e-3, 4e-3, 2.5e-3),
          base=modes(4, corrections=True)),
    Sweep("spin_up_4", "ρ∞ (dt 5e-3)", values("simulation.rho_inf", 0.6, 0.8, 0.9, 1.0),
          base=("simulation.dt=5e-3",)),
    Sweep("spin_up_10", "dt", values("simulation.dt", 1e-2, 5e-3, 4e-3, 2.5e-3, 2e-3, 1e-3)),
    Sweep("spin_up_10", "modes + inertial corrections", mode_points((2, 4, 6, 8), corrections=True),
          base=("simulation.dt=1e-3",)),
    Sweep("two_link_arm", "dt", values("simulation.dt", 1e-3, 5e-4, 2.5e-4)),
    Sweep("two_link_arm", "modes", mode_points((2, 4), bodies=2), base=("simulation.dt=2.5e-4",)),
)  # fmt: skip

#: the acceptance lines of issue 13: scene, tolerance, loop seconds
ACCEPTANCE = (("paper_arm_no_gravity", 1e-3, 0.5), ("spin_up_4", 1e-5, 0.3))


# -- running ----------------------------------------------------------------------------------
def physics_version() -> str:
    """A hash of the source that decides a run's numbers (see the module doc)."""
    digest = hashlib.sha256()
    package = ROOT / "flexcreep"
    skip = {"cli.py", "bench.py", "scene/docs.py"}
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package).as_posix()
        if rel in skip or rel.startswith("io/"):
            continue
        digest.update(rel.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


@contextlib.contextmanager
def time_loop_cpu() -> Iterator[list[float]]:
    """The CPU seconds of every run()'s time loop (coupling.run._time_loop: the steps and the
    probe recording) while the context is open, appended to the list it yields: what other
    jobs on a shared machine inflate least."""
    from flexcreep.coupling import run as pipeline

    seconds: list[float] = []
    loop = pipeline._time_loop

    def timed(*args: Any, **kwargs: Any) -> Any:
        start = time.process_time()
        try:
            return loop(*args, **kwargs)  # type: ignore[no-untyped-call]
        finally:
            seconds.append(time.process_time() - start)

    pipeline._time_loop = timed
    try:
        yield seconds
    finally:
        pipeline._time_loop = loop


def _scene_path(scene: Scene) -> Path | None:
    return None if scene.file is None else ROOT / scene.file


def _run(scene: Scene, overrides: tuple[str, ...], folder: Path) -> Row:
    """One run of the scene with ``overrides`` into ``folder``: its summary and probe series."""
    from mpi4py import MPI

    from flexcreep.coupling.run import run
    from flexcreep.io.probes import read_csv
    from flexcreep.scene.builder import build
    from flexcreep.scene.schema import load

    plan = build(load(_scene_path(scene), [*overrides, *QUIET]))
    with time_loop_cpu() as cpu:
        summary = run(plan, folder, MPI.COMM_WORLD, progress=False)
    header, data = read_csv(folder / "probes.csv")
    return {"summary": summary, "y": data[:, header.index(scene.probe)].copy(), "loop_cpu_s": sum(cpu)}


class References:
    """The converged references, computed once and kept in ``folder`` (see the module doc)."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.version = physics_version()

    def key(self, scene: Scene, overrides: tuple[str, ...]) -> str:
        from flexcreep.fem._compat import DOLFINX_VERSION
        from flexcreep.scene.schema import default_scene_path

        text = (_scene_path(scene) or default_scene_path()).read_text()
        blob = json.dumps([text, [*overrides, *QUIET], DOLFINX_VERSION, np.__version__, self.version])
        return hashlib.sha256(blob.encode()).hexdigest()[:20]

    def get(self, scene: Scene, overrides: tuple[str, ...], say: Say) -> Row:
        where = self.folder / self.key(scene, overrides)
        if not (where / "summary.json").exists():
            say(f"  reference {' '.join(overrides)}: computing (cached in {where})")
            with tempfile.TemporaryDirectory() as tmp:
                _run(scene, overrides, Path(tmp))
                where.mkdir(parents=True, exist_ok=True)
                for name in ("probes.csv", "summary.json"):
                    (where / name).write_bytes((Path(tmp) / name).read_bytes())
        from flexcreep.io.probes import read_csv

        header, data = read_csv(where / "probes.csv")
        summary = json.loads((where / "summary.json").read_text())
        return {"summary": summary, "y": data[:, header.index(scene.probe)].copy(), "key": where.name}


def measure(scene: Scene, overrides: tuple[str, ...], reference: Row, repeats: int) -> Row:
    """Run a point (the fastest loop of up to ``repeats`` runs when it is short) and its error."""
    from flexcreep.coupling.accuracy import difference

    best: Row | None = None
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            result = _run(scene, overrides, Path(tmp))
        wall = result["summary"]["wall_seconds"]
        if best is None or wall["time stepping"] < best["loop_s"]:
            best = {
                "loop_s": wall["time stepping"],
                "loop_cpu_s": result["loop_cpu_s"],
                "total_s": wall["total"],
                "us_per_step": result["summary"]["microseconds_per_step"],
                "steps": result["summary"]["steps"],
                "kernel": result["summary"]["kernel"],
                "error": difference(result["y"], reference["y"]),
            }
        if best["loop_s"] >= SHORT_LOOP_S:
            break
    assert best is not None, "no run (repeats < 1)"
    return best


def sweeps(quick: bool) -> list[tuple[Sweep, Points]]:
    """The sweeps of this run with their points (all, or the quick ones)."""
    if not quick:
        return [(s, s.points) for s in SWEEPS]
    return [(s, tuple(s.points[i] for i in s.quick)) for s in SWEEPS if s.quick]


def collect(quick: bool, cache: Path, say: Say = print) -> Row:
    """Run every sweep of the report; the rows, with the references they were measured against."""
    refs = References(cache)
    repeats = 1 if quick else REPEATS
    results: Row = {"scenes": {}, "sweeps": []}
    warm: set[str] = set()
    for sweep, points in sweeps(quick):
        scene = SCENES[sweep.scene]
        case = scene.quick_case if quick else scene.case
        model = scene.quick_reference if quick else scene.reference
        assert case is not None and model is not None, f"{sweep.scene} has no quick run"
        if sweep.scene not in warm:
            with tempfile.TemporaryDirectory() as tmp:
                _run(scene, (*case, *model, *WARM), Path(tmp))
            warm.add(sweep.scene)
            title = f"{scene.title} (quick run: {' '.join(case)})" if quick else scene.title
            results["scenes"][sweep.scene] = {"title": title, "probe": scene.probe, "case": list(case)}
        ref_overrides = (*case, *model, *sweep.reference)
        say(f"{sweep.scene}: {sweep.parameter}")
        reference = refs.get(scene, ref_overrides, say)
        rows = []
        for label, overrides in points:
            row = measure(scene, (*case, *model, *sweep.base, *overrides), reference, repeats)
            row["point"] = label
            rows.append(row)
            say(
                f"  {label:>16s}: error {row['error']:.3e}, loop {row['loop_s']:.3f} s "
                f"({row['us_per_step']:.1f} µs/step, {row['steps']} steps, {row['kernel']})"
            )
        results["sweeps"].append(
            {
                "scene": sweep.scene,
                "parameter": sweep.parameter,
                "base": [*sweep.base],
                "reference": list(model) + list(sweep.reference),
                "reference_key": reference["key"],
                "reference_loop_s": reference["summary"]["wall_seconds"]["time stepping"],
                "fronts": sweep.fronts,
                "note": sweep.note,
                "rows": rows,
            }
        )
    return results


# -- the machine --------------------------------------------------------------------------------
def _cpu() -> str:
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def machine() -> Row:
    from petsc4py import PETSc

    from flexcreep.fem._compat import DOLFINX_VERSION

    try:
        import numba

        numba_version = numba.__version__
    except ImportError:
        numba_version = "not installed"
    rev = subprocess.run(
        ["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True, text=True, check=False
    ).stdout.strip()
    return {
        "cpu": _cpu(),
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "flexcreep": rev or "unknown",
        "physics_version": physics_version(),
        "dolfinx": DOLFINX_VERSION,
        "petsc": ".".join(map(str, PETSc.Sys.getVersion())),
        "numpy": np.__version__,
        "numba": numba_version,
    }


# -- the report ---------------------------------------------------------------------------------
CLOCKS = {"loop_s": "wall", "loop_cpu_s": "CPU"}


def front(results: Row, scene: str, tol: float, clock: str = "loop_s") -> Row | None:
    """The point of least loop time (``clock``: wall or CPU) with error <= tol among the scene's
    front sweeps."""
    candidates = [
        {**row, "sweep": s["parameter"], "base": s["base"]}
        for s in results["sweeps"]
        if s["scene"] == scene and s["fronts"]
        for row in s["rows"]
        if row["error"] <= tol
    ]
    return min(candidates, key=lambda r: r[clock]) if candidates else None


def _point_text(row: Row) -> str:
    base = "".join(f", {o}" for o in row["base"] if not o.startswith("bodies.0.modes.corrections=[]"))
    return f"{row['sweep']} = {row['point']}{base}"


def _plot(results: Row, scene: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    for ax, (clock, name) in zip(axes, CLOCKS.items()):
        for s in results["sweeps"]:
            if s["scene"] != scene:
                continue
            rows = [r for r in s["rows"] if r["error"] > 0]  # the reference's own point: error 0
            if rows:
                style = "-o" if s["fronts"] else "--s"
                ax.loglog([r[clock] for r in rows], [r["error"] for r in rows], style, label=s["parameter"])
                for r in rows:
                    ax.annotate(r["point"], (r[clock], r["error"]), fontsize=6, alpha=0.7)
        for scene_name, tol, seconds in ACCEPTANCE:
            if scene_name == scene:
                ax.axhline(tol, color="k", lw=0.6, ls=":")
                ax.axvline(seconds, color="k", lw=0.6, ls=":")
        ax.set_xlabel(f"time loop, {name} [s] (probes included)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel(f"max |{results['scenes'][scene]['probe']} − ref| / max |ref|")
    axes[0].legend(fontsize=7)
    fig.suptitle(results["scenes"][scene]["title"], fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _table(headers: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def document(results: Row, quick: bool, pictures: str) -> str:
    """docs/benchmarks.md from the results (the pictures' folder relative to the document)."""
    m, load0, load1 = results["machine"], results["load_start"], results["load_end"]
    out = [
        "# Benchmarks: work against precision",
        "",
        f"Generated by `flexcreep bench{' --quick' if quick else ''}` on {results['date']} "
        f"in {results['seconds']:.0f} s. Do not edit: run the command again (`make bench`).",
        "",
        f"**Machine.** {m['cpu']}, {m['cores']} cores, {m['platform']}. Load average (1, 5, 15 min) "
        f"{', '.join(f'{x:.2f}' for x in load0)} at the start and {', '.join(f'{x:.2f}' for x in load1)} "
        "at the end. Times are wall clock: on a shared machine (a load average above the number of "
        "cores) they are inflated by about load / cores; regenerate the document on a quiet machine "
        "for numbers to compare with.",
        "",
        f"**Versions.** flexcreep {m['flexcreep']} (physics source {m['physics_version']}), dolfinx "
        f"{m['dolfinx']}, PETSc {m['petsc']}, numpy {m['numpy']}, numba {m['numba']}, Python {m['python']}.",
        "",
        "**Method.** Every point is a `run()` of the scene as `flexcreep run` runs it (XDMF and plots "
        'off, probes recorded every step) with `simulation.kernel = "compiled"`: the numba step '
        "where one exists (the single link), also for runs under the 5000 steps from which the default "
        "`auto` takes it (auto weighs numba's start-up, which the loop time leaves out). "
        '*loop* is `summary.json` `wall_seconds["time stepping"]` '
        f"(probe recording included), the fastest of up to {REPEATS} runs when it is under "
        f'{SHORT_LOOP_S:g} s; *total* is that run\'s `wall_seconds["total"]` (set-up included). '
        "*error* is max_t |y − y_ref| / max_t |y_ref| of the scene's probe on the point's steps "
        "(`coupling.accuracy.difference`; every step of a point is a step of the reference). "
        "References are computed once and cached (`flexcreep/bench.py` says when they are computed "
        "again); a sweep varies one parameter on the reference's discretization plus the base shown, "
        "so a row at the reference's own values has error 0. The mesh sweep has its own, finer "
        "reference: the mesh sets the model the loop integrates, not the loop's cost.",
        "",
        "## Fronts",
        "",
        "The point of least loop wall time reaching each tolerance, among each scene's sweeps against "
        "its converged reference (the scene's mesh; a dash: no point of the sweeps reaches it): wall "
        "seconds / CPU seconds of its loop, and the point. CPU time is what other jobs on a shared "
        "machine inflate least: about what the wall time is on an idle one.",
        "",
    ]
    rows = []
    for scene in results["scenes"]:
        cells = [scene]
        for tol in TOLERANCES:
            best = front(results, scene, tol)
            cells.append(
                "–" if best is None else f"{best['loop_s']:.3g} / {best['loop_cpu_s']:.3g} s ({_point_text(best)})"
            )
        rows.append(cells)
    out += _table(["scene", *(f"{t:.0e}" for t in TOLERANCES)], rows)
    quick_note = (
        " A quick run's cases are shorter than the targets': its verdicts check the report only." if quick else ""
    )
    out += ["", "**Acceptance (issue 13).**" + quick_note, ""]
    rows = []
    for scene, tol, seconds in ACCEPTANCE:
        if scene not in results["scenes"]:
            continue
        for clock, name in CLOCKS.items():
            best = front(results, scene, tol, clock)
            target = f"{tol:.0e} in ≤ {seconds} s of loop ({name})"
            if best is None:
                rows.append([scene, target, "no point reaches it", "MISS"])
            else:
                got = f"{best['error']:.2e} in {best[clock]:.3f} s ({_point_text(best)})"
                rows.append([scene, target, got, "PASS" if best[clock] <= seconds else "MISS"])
    out += _table(["scene", "target", "cheapest point", "verdict"], rows)
    for scene, info in results["scenes"].items():
        out += ["", f"## {info['title']}", "", f"`{scene}`: probe `{info['probe']}`, case `{' '.join(info['case'])}`."]
        out += ["", f"![{scene}]({pictures}/{scene}.png)"]
        for s in results["sweeps"]:
            if s["scene"] != scene:
                continue
            out += ["", f"### {s['parameter']}", ""]
            base = " ".join(s["base"]) or "none"
            out += [
                f"Reference `{' '.join(s['reference'])}` (loop {s['reference_loop_s']:.2f} s, cache "
                f"{s['reference_key']}); base `{base}`." + (f" {s['note'].capitalize()}." if s["note"] else ""),
                "",
            ]
            out += _table(
                ["point", "steps", "kernel", "µs/step", "loop [s]", "loop CPU [s]", "total [s]", "error"],
                [
                    [
                        r["point"],
                        str(r["steps"]),
                        r["kernel"],
                        f"{r['us_per_step']:.1f}",
                        f"{r['loop_s']:.3f}",
                        f"{r['loop_cpu_s']:.3f}",
                        f"{r['total_s']:.2f}",
                        f"{r['error']:.2e}",
                    ]
                    for r in s["rows"]
                ],
            )
    return "\n".join(out) + "\n"


def main(quick: bool, out: Path, cache: Path, say: Say = print) -> int:
    """Run the report into ``out`` (benchmarks.md, benchmarks/*.png and benchmarks.json)."""
    from flexcreep.io.console import quiet_form_compiler

    for option, folder in (("--out", out), ("--cache", cache)):  # before any run
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ValueError(f"{option} {str(folder)!r}: cannot create the folder ({err.strerror})") from None
    quiet_form_compiler()
    start = time.perf_counter()
    load_start = os.getloadavg()
    results = collect(quick, cache, say)
    results.update(
        machine=machine(),
        load_start=list(load_start),
        load_end=list(os.getloadavg()),
        date=datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        seconds=time.perf_counter() - start,
    )
    pictures = out / "benchmarks"
    pictures.mkdir(parents=True, exist_ok=True)
    for scene in results["scenes"]:
        _plot(results, scene, pictures / f"{scene}.png")
    (pictures / "benchmarks.json").write_text(json.dumps(results, indent=1))
    (out / "benchmarks.md").write_text(document(results, quick, "benchmarks"))
    say(f"wrote {out / 'benchmarks.md'}")
    return 0
