"""Checkpoint and resume (coupling.checkpoint): a run stopped at any step and resumed with
``--resume`` gives the uninterrupted run's probes and XDMF; refusals name what is wrong.

The reference of every comparison is the same scene run without interruption; the tolerance
is 1e-12 of each probe column's peak |value| (every value carried from step to step is
restored bit for bit, so the runs agree to round-off; measured: bitwise, serial and 2 ranks).
"""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import meshio
import numpy as np
import pytest
from cli_runs import serial_and_two_ranks
from mpi4py import MPI
from probe_compare import probe_deviation

from flexcreep.coupling import checkpoint
from flexcreep.coupling.run import run
from flexcreep.io.probes import read_csv
from flexcreep.scene import schema
from flexcreep.scene.builder import build

ROOT = Path(__file__).resolve().parents[2]
DEMOS = ROOT / "demos"
SMALL = ["bodies.0.mesh.divisions=[10, 2]", "output.plots=false", "output.every=5"]
ARM = [*SMALL, "simulation.t_end=0.02"]  # the paper's arm: 200 steps
TREE = [  # demos/loaded_arm.toml (damping, follower and dead loads): 100 steps
    "bodies.0.mesh.divisions=[8, 2]",
    "bodies.1.mesh.divisions=[6, 2]",
    "output.plots=false",
    "output.every=5",
    "simulation.t_end=0.05",
]
DYNAMIC_CREEP = [  # the arm after a 1000 s creep phase, creeping on in the dynamics
    *ARM,
    'bodies.0.creep.law="expression"',
    'bodies.0.creep.expression="1e-12*sigma"',
    "creep_phase.duration=1000",
    "bodies.0.creep.during_dynamics=true",
]
BRAKED = [  # demos/braked_arm.toml swung up and braked within 150 steps: yields from step ~20 on
    "output.plots=false",
    "output.every=5",
    "parameters.Tu=0.01",
    "parameters.Th=0.012",
    "parameters.Tb=0.01",
    "simulation.t_end=0.03",
]
DAMAGED = [  # demos/paper_arm_damage.toml held 5000 h (24 creep steps, 5 modal refreshes and the last), small
    "bodies.0.mesh.divisions=[10, 2]",
    "creep_phase.duration=1.8e7",
    "creep_phase.first_step=1000.0",
    "creep_phase.max_increment=5e-4",
    "bodies.0.creep.damage.refresh=0.003",
    "output.plots=false",
    "output.every=5",
]
DAMAGE_DYNAMICS = [  # demos/creep_sag.toml held 80 dynamic steps of 100 s, damaging as it creeps
    "bodies.0.mesh.divisions=[10, 2]",
    "bodies.0.creep.damage.B=5e-28",
    "bodies.0.creep.damage.chi=3.0",
    "bodies.0.creep.damage.phi=3.0",
    "bodies.0.creep.damage.refresh=0.5",
    "simulation.t_end=8000",
    "output.plots=false",
    "output.every=5",
]
HOT_PLASTIC = [  # demos/hot_plastic_arm.toml started in 0.04 s: yields and creeps at its points within 200 steps
    "output.plots=false",
    "output.every=5",
    "parameters.Ts=0.04",
    "simulation.t_end=0.05",
]
COMPOSITE = [  # demos/composite_creep_sag.toml: its plies' matrix creep held 4000 s, then 80 dynamic steps
    "bodies.0.mesh.divisions=[10, 2]",
    "creep_phase.duration=4000",
    "creep_phase.first_step=100",
    "simulation.t_end=8000",
    "output.plots=false",
    "output.every=5",
]
CASES = {
    "arm": (None, ARM),
    "arm_compiled": (None, [*ARM, 'simulation.kernel="compiled"']),  # the numba step's state is the State
    "tree": (DEMOS / "loaded_arm.toml", TREE),
    "dynamic_creep": (None, DYNAMIC_CREEP),
    "plastic": (DEMOS / "braked_arm.toml", BRAKED),
    "damage": (DEMOS / "paper_arm_damage.toml", [*DAMAGED, "simulation.t_end=0.2"]),  # swung 200 steps
    "damage_dynamics": (DEMOS / "creep_sag.toml", DAMAGE_DYNAMICS),
    "hot_plastic": (DEMOS / "hot_plastic_arm.toml", HOT_PLASTIC),  # its creep strain, creep work and creep time too
    "composite_creep": (DEMOS / "composite_creep_sag.toml", COMPOSITE),  # each ply's matrix-creep state
}
TOLERANCE = 1e-12


def run_scene(scene, out: Path, sets, resume=False) -> dict:
    return run(build(schema.load(scene, sets)), out, MPI.COMM_SELF, progress=False, resume=resume)


def assert_same_probes(folder: Path, reference: Path, name="probes.csv") -> None:
    """Same columns, rows and times; values within TOLERANCE of each column's peak."""
    header, data = read_csv(folder / name)
    header_ref, ref = read_csv(reference / name)
    assert header == header_ref and data.shape == ref.shape
    np.testing.assert_array_equal(data[:, 0], ref[:, 0])
    peak = np.maximum(np.abs(ref).max(axis=0), 1e-300)
    assert (np.abs(data - ref) / peak).max() <= TOLERANCE


def assert_same_damage(block: dict, reference: dict, tolerance: float = TOLERANCE) -> None:
    """The same summary damage block (coupling.damage.DamageReport): counts equal, times,
    frequencies, damage and places within ``tolerance`` relative; at least one refresh."""
    assert block.keys() == reference.keys() and reference["refreshes"] >= 1
    for key, expected in reference.items():
        assert block[key] == pytest.approx(expected, rel=tolerance, abs=0), key


def read_series(path: Path) -> list:
    """(t, point data, cell data) of every step, through meshio's time-series reader, points
    sorted by their coordinates and cells by their centroids (a run on 2 ranks numbers them
    otherwise)."""
    with meshio.xdmf.TimeSeriesReader(path) as reader:
        points, (block,) = reader.read_points_cells()
        steps = [reader.read_data(k) for k in range(reader.num_steps)]
    by_point = np.lexsort(points.T[::-1])
    by_cell = np.lexsort(points[block.data].mean(axis=1).T[::-1])
    return [
        (t, {k: v[by_point] for k, v in nodes.items()}, {k: v[0][by_cell] for k, v in cells.items()})
        for t, nodes, cells in steps
    ]


def assert_same_xdmf(path: Path, reference: Path) -> None:
    """Every step of the uninterrupted series, same times, every field within TOLERANCE of its peak."""
    steps, ref = read_series(path), read_series(reference)
    assert [t for t, *_ in steps] == [t for t, *_ in ref]
    for (_, points, cells), (_, points_ref, cells_ref) in zip(steps, ref):
        pairs = [(points[k], points_ref[k]) for k in points_ref] + [(cells[k], cells_ref[k]) for k in cells_ref]
        for values, expected in pairs:
            assert np.abs(values - expected).max() <= TOLERANCE * max(np.abs(expected).max(), 1e-300)


@pytest.mark.parametrize("case", CASES)
def test_a_resumed_run_equals_the_uninterrupted_one(tmp_path, case):
    """The scene runs uninterrupted with a checkpoint every 37 steps, leaving the last one
    mid-run (step 185 of 200, 74 of 100) and the outputs of the later steps behind it (as a
    killed run would); ``resume`` goes on from that checkpoint and rewrites the folder: its
    probes (every column: motion, energies, joint work, damping dissipation, load work,
    creep p_max, plastic and creep work; damage growing in the dynamics) and XDMF (plastic and
    creep strain too) equal the uninterrupted run's to 1e-12 of each column's peak, a creep
    phase is not run again (its end state and history come from the creep checkpoint; a damaged
    body is rebuilt from its last modal refresh and gives the same summary damage block), the
    plausibility checks (replayed over the
    restored rows) report the uninterrupted run's largest values, and summary.json says
    where the run resumed."""
    scene, sets = CASES[case]
    dt = schema.load(scene, sets)["simulation"]["dt"]
    # none by wall time (every 60 s by default), which a loaded machine would add
    sets = [*sets, f"output.checkpoint_every={37 * dt!r}", "output.checkpoint_wall=0"]
    whole, folder = tmp_path / "whole", tmp_path / "resumed"
    summary = run_scene(scene, whole, sets)
    shutil.copytree(whole, folder)
    resumed = run_scene(scene, folder, sets, resume=True)
    step = (summary["steps"] // 37) * 37
    assert summary["checkpoints"]["written"] == summary["steps"] // 37 and summary["resumed"] is None
    assert resumed["resumed"]["from_step"] == step and resumed["resumed"]["from_t"] == pytest.approx(step * dt)
    assert resumed["status"] == "ok" and resumed["steps"] == summary["steps"]
    assert_same_probes(folder, whole)
    checks, resumed_checks = summary["plausibility"], resumed["plausibility"]
    assert resumed_checks["fired"] == checks["fired"] and resumed_checks["limits"] == checks["limits"]
    assert resumed_checks["max_deflection_ratio"] == pytest.approx(checks["max_deflection_ratio"], rel=1e-12)
    assert resumed_checks["max_energy_growth"] == pytest.approx(checks["max_energy_growth"], rel=1e-9, abs=1e-15)
    for body in summary["bodies"]:
        assert_same_xdmf(folder / f"{body}.xdmf", whole / f"{body}.xdmf")
    if case in ("dynamic_creep", "damage", "composite_creep"):
        assert resumed["resumed"]["creep_phases_restored"] == ["link"]
        assert_same_probes(folder, whole, "creep.csv")
    if case == "damage":
        assert_same_damage(resumed["bodies"]["link"]["damage"], summary["bodies"]["link"]["damage"])
    if case == "dynamic_creep":
        assert resumed["bodies"]["link"]["creep_phase"] == summary["bodies"]["link"]["creep_phase"]
    if case in (
        "dynamic_creep",
        "damage_dynamics",
        "composite_creep",
    ):  # the creep (and damage) state at the points went on
        assert (
            resumed["bodies"]["link"]["dynamic_creep"]["p_max_end"]
            > resumed["bodies"]["link"]["dynamic_creep"]["p_max_start"]
        )
    if case == "plastic":  # the point state came from the checkpoint: the same plastic zone
        zone, resumed_zone = summary["bodies"]["link"]["plasticity"], resumed["bodies"]["link"]["plasticity"]
        assert zone["plastic_cells"] > 0 and resumed_zone["plastic_cells"] == zone["plastic_cells"]
        assert resumed_zone["p_max"] == pytest.approx(zone["p_max"], rel=1e-12)


# ---------------------------------------------------------------- killed runs, through the command line
MPI_ENV = {
    "OMPI_ALLOW_RUN_AS_ROOT": "1",
    "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
    "OMPI_MCA_rmaps_base_oversubscribe": "1",
}
# the Python step: a run of seconds that the tests can kill mid-way (the compiled step, which
# `auto` takes for 10000 steps, ends it in under one; test case arm_compiled resumes that step)
LONG = [
    *("--set", "bodies.0.mesh.divisions=[10, 2]", "--set", "output.plots=false"),
    *("--set", "output.every=10", "--set", "simulation.t_end=1.0", "--set", 'simulation.kernel="python"'),
]
# a checkpoint every 200 of the 10000 steps, none by wall time (so that the test knows where)
CHECKPOINTED = [*LONG, "--set", "output.checkpoint_every=0.02", "--set", "output.checkpoint_wall=0"]


def command(*args, ranks=1) -> list[str]:
    cli = [sys.executable, "-m", "flexcreep.cli", *args, "--quiet"]
    if ranks == 1:
        return cli
    return [
        "timeout",
        "600",
        "mpirun",
        "-n",
        str(ranks),
        "--oversubscribe",
        "--allow-run-as-root",
        "-x",
        "PYTHONPATH",
        *cli,
    ]


def env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT), **MPI_ENV}


def flexcreep(*args, ranks=1) -> subprocess.CompletedProcess:
    return subprocess.run(command(*args, ranks=ranks), env=env(), capture_output=True, text=True, timeout=600)


def messages(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("flexcreep:")]


def killed_run(out: Path, seed: int, ranks: int) -> None:
    """``flexcreep run`` (on ``ranks``) SIGKILLed once its first checkpoint is written and a
    random (seeded) number of rows, 200 to 3000 of the 10000, are flushed (a later target let a
    2-rank run end before its next flush reached it)."""
    rows = 200 + random.Random(seed).randrange(2800)
    process = subprocess.Popen(
        command("run", *CHECKPOINTED, "--out", str(out), ranks=ranks),
        env=env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,  # mpirun and its ranks in one process group, killed together
    )
    deadline = time.monotonic() + 500
    while time.monotonic() < deadline:
        assert process.poll() is None, process.communicate()[1][-2000:]
        try:
            flushed = json.loads((out / "summary.json").read_text())["progress"]["probes.csv"]["rows"]
        except (OSError, ValueError, KeyError):
            flushed = 0
        if flushed >= rows and (out / "checkpoint.npz").exists():
            break
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)
    process.communicate(timeout=60)


def uninterrupted_run(factory, ranks: int) -> Path:
    out = factory.mktemp(f"uninterrupted{ranks}") / "out"
    result = flexcreep("run", *CHECKPOINTED, "--out", str(out), ranks=ranks)
    assert result.returncode == 0, result.stderr[-2000:]
    return out


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> Path:
    return uninterrupted_run(tmp_path_factory, 1)


@pytest.fixture(scope="module")
def uninterrupted_two_ranks(tmp_path_factory) -> Path:
    return uninterrupted_run(tmp_path_factory, 2)


def check_killed_then_resumed(out: Path, reference: Path, ranks: int) -> None:
    """After the kill: summary.json says running, probes.csv parses and holds every step from
    t = 0 dt apart (at least the rows the summary reports flushed), meshio reads the XDMF
    series (one output every 10 steps from t = 0). Then ``--resume`` exits 0 with the
    uninterrupted run's probes and XDMF (1e-12 of each column's peak) and says it resumed."""
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "running"
    _, data = read_csv(out / "probes.csv")
    assert data.shape[0] >= summary["progress"]["probes.csv"]["rows"]
    np.testing.assert_allclose(data[:, 0], 1e-4 * np.arange(data.shape[0]), rtol=1e-9, atol=1e-12)
    times = [t for t, *_ in read_series(out / "link.xdmf")]
    np.testing.assert_allclose(times, 1e-3 * np.arange(len(times)), rtol=1e-9, atol=1e-12)
    result = flexcreep("run", *CHECKPOINTED, "--resume", str(out), ranks=ranks)
    assert result.returncode == 0, result.stderr[-2000:]
    resumed = json.loads((out / "summary.json").read_text())
    assert resumed["status"] == "ok" and resumed["resumed"]["from_step"] % 200 == 0
    assert resumed["resumed"]["from_step"] >= 200 and resumed["mpi_ranks"] == ranks
    assert_same_probes(out, reference)
    assert_same_xdmf(out / "link.xdmf", reference / "link.xdmf")


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_killed_run_resumes_to_the_uninterrupted_result(tmp_path, uninterrupted, seed):
    """SIGKILL at a random step (seeded) after the first checkpoint, serially; see
    check_killed_then_resumed (reference: the uninterrupted serial run)."""
    killed_run(tmp_path / "out", seed, ranks=1)
    check_killed_then_resumed(tmp_path / "out", uninterrupted, ranks=1)


needs_mpirun = pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not installed")


@needs_mpirun
@pytest.mark.parametrize("seed", [4, 5])
def test_a_killed_two_rank_run_resumes_to_the_uninterrupted_result(tmp_path, uninterrupted_two_ranks, seed):
    """The same on 2 ranks (killed and resumed on 2); the reference is the uninterrupted run
    on 2 ranks (which equals the serial one to round-off: tests/test_mpi.py)."""
    killed_run(tmp_path / "out", seed, ranks=2)
    check_killed_then_resumed(tmp_path / "out", uninterrupted_two_ranks, ranks=2)


#: 50 000 steps of the Python step (about 6 s): still going at its second 2-second flush of the
#: probes, which the SIGTERM test waits for (LONG's 10 000 steps can end before the first)
LONGER = [*LONG, "--set", "simulation.t_end=5.0", "--set", "output.every=100"]


def test_sigterm_checkpoints_where_it_stops(tmp_path):
    """SIGTERM ends the run with status interrupted (exit 143) and a checkpoint at its last
    step (no checkpoint by time is due: every 60 s wall, none simulated), from which
    ``--resume`` reproduces the uninterrupted run (1e-12 of each column's peak)."""
    uninterrupted = tmp_path / "uninterrupted"
    result = flexcreep("run", *LONGER, "--out", str(uninterrupted))
    assert result.returncode == 0, result.stderr[-2000:]
    out = tmp_path / "out"
    process = subprocess.Popen(
        command("run", *LONGER, "--out", str(out)), env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    while True:
        assert process.poll() is None, process.communicate()[1][-2000:]
        try:
            if json.loads((out / "summary.json").read_text())["progress"]["probes.csv"]["rows"] >= 200:
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.05)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 143, stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["checkpoints"]["last_t"] == summary["t_final"]
    result = flexcreep("run", *LONGER, "--resume", str(out))
    assert result.returncode == 0, result.stderr[-2000:]
    assert json.loads((out / "summary.json").read_text())["resumed"]["from_step"] == summary["steps"]
    assert_same_probes(out, uninterrupted)


# ---------------------------------------------------------------- refusals
@pytest.fixture(scope="module")
def checkpointed(tmp_path_factory) -> Path:
    """A short serial run with a checkpoint (every 10 of 50 steps)."""
    out = tmp_path_factory.mktemp("checkpointed") / "out"
    result = flexcreep(
        "run", *LONG, "--set", "simulation.t_end=0.005", "--set", "output.checkpoint_every=0.001", "--out", str(out)
    )
    assert result.returncode == 0, result.stderr[-2000:]
    return out


REFUSALS = [
    ("no-checkpoint", [], 1, "empty", ["no checkpoint there", "checkpoint.npz"]),
    (
        "changed-scene",
        ["--set", "simulation.dt=2e-4"],
        1,
        "",
        ["different scene", "simulation.dt = 0.0001 then, 0.0002 now"],
    ),
    ("rank-count", [], 2, "", ["on 1 MPI rank", "this run has 2", "mpirun -n 1"]),
    ("other-out", ["--out", "{tmp}/elsewhere"], 1, "", ["--out", "--resume", "writes to the folder it resumes"]),
]


@pytest.mark.parametrize(("case", "extra", "ranks", "folder", "fragments"), REFUSALS, ids=[r[0] for r in REFUSALS])
def test_a_resume_that_cannot_work_is_refused_with_one_message(
    tmp_path, checkpointed, case, extra, ranks, folder, fragments
):
    """A resume from a folder without checkpoints, with a changed scene field, on another rank
    count, or into another --out: exit 2, one `flexcreep: ...` message with the fragments (on
    2 ranks: from rank 0 only), no traceback; the folder is untouched (its files' bytes)."""
    if ranks > 1 and shutil.which("mpirun") is None:
        pytest.skip("mpirun not installed")
    target = tmp_path / "empty" if folder == "empty" else checkpointed
    target.mkdir(exist_ok=True)
    before = {p.name: p.read_bytes() for p in target.iterdir()}
    extra = [x.replace("{tmp}", str(tmp_path)) for x in extra]
    result = flexcreep("run", *LONG, "--set", "simulation.t_end=0.005", *extra, "--resume", str(target), ranks=ranks)
    lines = messages(result.stderr)
    assert result.returncode == 2 and len(lines) == 1, result.stderr[-2000:]
    assert all(f in lines[0] for f in fragments), lines[0]
    assert "Traceback" not in result.stderr
    assert {p.name: p.read_bytes() for p in target.iterdir()} == before


@needs_mpirun
def test_a_resumed_two_rank_run_with_creep_equals_the_uninterrupted_one(tmp_path):
    """The dynamic-creep case of test_a_resumed_run_equals_the_uninterrupted_one on 2 ranks
    through the command line: the creep phase's end state and the dynamic creep state at the
    points are saved per rank and each rank takes its own back; the resumed probes, creep.csv
    and XDMF equal the uninterrupted 2-rank run's to 1e-12 of each column's peak, and the
    creep phase is not run again."""
    sets = [x for item in [*DYNAMIC_CREEP, f"output.checkpoint_every={37e-4!r}"] for x in ("--set", item)]
    whole, folder = tmp_path / "whole", tmp_path / "resumed"
    result = flexcreep("run", *sets, "--out", str(whole), ranks=2)
    assert result.returncode == 0, result.stderr[-2000:]
    shutil.copytree(whole, folder)
    result = flexcreep("run", *sets, "--resume", str(folder), ranks=2)
    assert result.returncode == 0, result.stderr[-2000:]
    resumed = json.loads((folder / "summary.json").read_text())
    assert resumed["resumed"]["from_t"] == pytest.approx(0.0185) and resumed["resumed"]["from_step"] == 185
    assert resumed["resumed"]["creep_phases_restored"] == ["link"]
    assert resumed["mpi_ranks"] == 2
    assert_same_probes(folder, whole)
    assert_same_probes(folder, whole, "creep.csv")
    assert_same_xdmf(folder / "link.xdmf", whole / "link.xdmf")


CREEPING = [  # a creep phase of about 200 steps, checkpointed after every one (wall interval 1 µs)
    *("--set", "bodies.0.mesh.divisions=[10, 2]", "--set", "output.plots=false", "--set", "simulation.t_end=0.002"),
    *("--set", 'bodies.0.creep.law="expression"', "--set", 'bodies.0.creep.expression="1e-12*sigma"'),
    *("--set", "creep_phase.duration=1000", "--set", "creep_phase.max_increment=1e-4"),
    *("--set", "output.checkpoint_wall=1e-6"),
]


@pytest.mark.parametrize("seed", [6])
def test_a_run_killed_in_its_creep_phase_resumes_inside_it(tmp_path, seed):
    """SIGKILL during the creep phase, after its first checkpoint, at a random (seeded) 10–50 %
    of the uninterrupted run's creep-phase wall time (so the kill lands inside the phase on a
    fast or a loaded machine alike):
    ``--resume`` goes on from the creep step the checkpoint holds (not from the phase's
    start) and gives the uninterrupted run's creep.csv (every creep step: time, step size,
    tip, p_max, von Mises) and probes, to 1e-12 of each column's peak."""
    whole, out = tmp_path / "whole", tmp_path / "out"
    result = flexcreep("run", *CREEPING, "--out", str(whole))
    assert result.returncode == 0, result.stderr[-2000:]
    creep_seconds = json.loads((whole / "summary.json").read_text())["wall_seconds"]["creep phase"]
    process = subprocess.Popen(
        command("run", *CREEPING, "--out", str(out)), env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    while not (out / "checkpoint.creep.npz").exists():
        assert process.poll() is None, process.communicate()[1][-2000:]
        time.sleep(0.02)
    time.sleep(random.Random(seed).uniform(0.1, 0.5) * creep_seconds)
    process.kill()
    process.communicate(timeout=60)
    assert not (out / "checkpoint.npz").exists()  # killed inside the creep phase
    result = flexcreep("run", *CREEPING, "--resume", str(out))
    assert result.returncode == 0, result.stderr[-2000:]
    resumed = json.loads((out / "summary.json").read_text())["resumed"]
    assert resumed["from_step"] == 0 and resumed["creep_phases_resumed_at"]["link"] > 0
    assert_same_probes(out, whole, "creep.csv")
    assert_same_probes(out, whole)


@pytest.fixture
def creep_checkpoints(monkeypatch) -> list:
    """Every creep checkpoint the runs of the test write, kept as it was written: (hold time,
    done, refreshes so far, a copy of the file)."""
    kept: list = []
    write = checkpoint.Checkpoints._write

    def keeping(self, name, arrays):
        write(self, name, arrays)
        if name == checkpoint.CREEP:
            copy = self.path.parent / f"{self.path.name}.creep{len(kept)}.npz"
            shutil.copy(self.path / name, copy)
            refreshes = len(arrays.get("creep0.refresh_times", ()))
            kept.append((float(arrays["creep0.t"]), bool(arrays["creep0.done"]), refreshes, copy))

    monkeypatch.setattr(checkpoint.Checkpoints, "_write", keeping)
    return kept


def test_a_creep_phase_checkpoints_every_checkpoint_every_of_hold_time_and_resumes_inside(tmp_path, creep_checkpoints):
    """demos/paper_arm_damage.toml, small (DAMAGED), with output.checkpoint_every = 4e6 s and no
    checkpoint by wall time: the creep phase writes a checkpoint after exactly the steps whose
    hold time (creep.csv's t) is the first at or past each multiple of 4e6 s, and one at its
    end. Resumed from the first of them with a modal refresh behind it and more ahead (the
    folder as a kill there would leave it: the later rows and checkpoints stay, the resume
    replaces them), the run goes on inside the phase: creep.csv (with ω_max and the refreshed
    f1) and probes equal the uninterrupted run's to 1e-12 of each column's peak, and so does
    the summary's damage block (refresh count, times, frequencies, largest ω, forecast).
    Measured: bitwise."""
    sets = [*DAMAGED, "simulation.t_end=0.01", "output.checkpoint_every=4e6", "output.checkpoint_wall=0"]
    whole, folder, every = tmp_path / "whole", tmp_path / "resumed", 4e6
    summary = run_scene(DEMOS / "paper_arm_damage.toml", whole, sets)
    _, history = read_csv(whole / "creep.csv")
    crossings = [history[history[:, 0] >= k * every, 0].min() for k in range(1, int(1.8e7 // every) + 1)]
    assert [t for t, done, *_ in creep_checkpoints if not done] == crossings
    assert [t for t, done, *_ in creep_checkpoints if done] == [1.8e7]
    refreshes = summary["bodies"]["link"]["damage"]["refreshes"]
    t, _, _, saved = next(c for c in creep_checkpoints if 1 <= c[2] < refreshes - 1)
    shutil.copytree(whole, folder)
    shutil.copy(saved, folder / checkpoint.CREEP)
    resumed = run_scene(DEMOS / "paper_arm_damage.toml", folder, sets, resume=True)
    assert resumed["resumed"]["creep_phases_resumed_at"] == {"link": t}
    assert_same_probes(folder, whole, "creep.csv")
    assert_same_probes(folder, whole)
    assert_same_damage(resumed["bodies"]["link"]["damage"], summary["bodies"]["link"]["damage"])


def killed_when(args: list, out: Path, ranks: int, ready) -> None:
    """``flexcreep run ARGS --out OUT`` (on ``ranks``) SIGKILLed, with its MPI ranks, as soon
    as ``ready()`` holds."""
    process = subprocess.Popen(
        command("run", *args, "--out", str(out), ranks=ranks),
        env=env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,  # mpirun and its ranks in one process group, killed together
    )
    deadline = time.monotonic() + 500
    while time.monotonic() < deadline and not ready():
        assert process.poll() is None, process.communicate()[1][-2000:]
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)
    process.communicate(timeout=60)


def refreshed_inside(path: Path) -> bool:
    """The creep checkpoint at ``path`` is of a phase still running with a modal refresh behind it."""
    try:
        with np.load(path) as data:
            return not bool(data["creep0.done"]) and data["creep0.refresh_times"].size >= 1
    except (OSError, ValueError, KeyError):  # not written yet
        return False


# two uninterrupted 2-rank runs of the damaged scene differ from each other: measured up to 5e-13
# of a column's peak (probe_compare: the tip against its magnitude; the axial tip component alone,
# a 1e-6 m Poisson coupling, up to 1e-11 of its own). Without modal refreshes inside the phase
# (refresh = 0.5) they are bitwise equal: the round-off that does not repeat comes with the
# refreshes on 2 ranks (degrade and eigensolve, then the nodal Newton), not from the checkpoint.
TWO_RANK_SPREAD = 1e-10


@needs_mpirun
def test_a_damaged_run_killed_in_its_creep_phase_resumes_serially_and_on_two_ranks(tmp_path):
    """demos/paper_arm_damage.toml, small (DAMAGED), a creep checkpoint after every creep step
    (checkpoint_every = 1 s of hold time), through the command line serially and on 2 ranks:
    SIGKILL once the creep checkpoint holds a modal refresh, inside the phase (no dynamic
    checkpoint yet); ``--resume`` on as many ranks then gives the uninterrupted run's creep.csv,
    probes and summary damage block (the reference: serial_and_two_ranks, the same scene
    uninterrupted): serially to 1e-12 of each column's peak (measured: bitwise); on 2 ranks
    to TWO_RANK_SPREAD (probe_compare's deviation), as two uninterrupted 2-rank runs agree."""
    sets = [*DAMAGED, "simulation.t_end=0.01", "output.checkpoint_every=1.0", "output.checkpoint_wall=0"]
    args = [str(DEMOS / "paper_arm_damage.toml"), *(x for item in sets for x in ("--set", item))]
    serial_and_two_ranks(tmp_path, args)
    for ranks, reference in ((1, tmp_path / "serial"), (2, tmp_path / "mpi")):
        out = tmp_path / f"killed{ranks}"
        killed_when(args, out, ranks, partial(refreshed_inside, out / checkpoint.CREEP))
        assert refreshed_inside(out / checkpoint.CREEP) and not (out / checkpoint.DYNAMIC).exists()
        result = flexcreep("run", *args, "--resume", str(out), ranks=ranks)
        assert result.returncode == 0, result.stderr[-2000:]
        resumed, whole = (json.loads((f / "summary.json").read_text()) for f in (out, reference))
        assert resumed["mpi_ranks"] == ranks and resumed["resumed"]["creep_phases_resumed_at"]["link"] > 0
        damage, expected = resumed["bodies"]["link"]["damage"], whole["bodies"]["link"]["damage"]
        if ranks == 1:
            assert_same_probes(out, reference, "creep.csv")
            assert_same_probes(out, reference)
            assert_same_damage(damage, expected)
            continue
        for name in ("creep.csv", "probes.csv"):
            header, data = read_csv(out / name)
            header_ref, ref = read_csv(reference / name)
            assert header == header_ref
            assert max(probe_deviation(header, ref, data).values()) <= TWO_RANK_SPREAD, name
        assert_same_damage(damage, expected, TWO_RANK_SPREAD)
