"""Nodal bodies (bodies[].coordinates = "nodal"): every free displacement dof of the mesh as
the body's coordinates in the floating frame, through the modal bodies' Kane terms."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from bodies import dense_path
from cli_runs import serial_and_two_ranks
from mpi4py import MPI
from probe_compare import probe_deviation

from flexcreep.coupling.run import run
from flexcreep.io.probes import read_csv
from flexcreep.scene import schema
from flexcreep.scene.builder import body_terms, build

ROOT = Path(__file__).parents[2]
#: the paper arm (the default scene) on a small mesh: 10 × 1 P2 cells, 120 free dofs
SMALL_ARM = ["output.xdmf=false", "output.plots=false", "bodies.0.mesh.divisions=[10, 1]"]

FREE_TREE = """
name = "free_nodal"
gravity = [0.0, -9.81, 0.0]

[[bodies]]
name = "link"
coordinates = "nodal"
tip_mass = 1.0
geometry = { kind = "rectangle", length = 0.8, height = 0.04, thickness = 0.01 }
mesh = { divisions = [10, 1] }
material = { E = 7.0e10, nu = 0.33, density = 2700.0 }
modes = { count = 2 }
joint = { angle0 = 0.0 }

[[bodies]]
name = "child"
parent = "link"
geometry = { kind = "rectangle", length = 0.4, height = 0.03, thickness = 0.01 }
mesh = { divisions = [8, 1] }
material = { E = 7.0e10, nu = 0.33, density = 2700.0 }
modes = { count = 3 }
joint = { angle0 = -0.5 }

[simulation]
t_end = 0.5
dt = 1.0e-3
rho_inf = 1.0

[output]
xdmf = false
plots = false
"""


def arm_tip(tmp_path: Path, name: str, overrides: list[str]) -> tuple[np.ndarray, dict]:
    """The tip deflection (t, 2) of the paper arm's 0.2 s swing with ``overrides``, and its summary."""
    summary = run(build(schema.load(None, SMALL_ARM + overrides)), tmp_path / name, MPI.COMM_SELF, progress=False)
    header, data = read_csv(tmp_path / name / "probes.csv")
    return data[:, [header.index("link_tip_ux"), header.index("link_tip_uy")]], summary


def test_nodal_arm_swings_as_the_modal_arm_with_enough_modes(tmp_path):
    """The paper arm's swing (θ̇ = 2·5 cos 5t, gravity, 10 kg tip mass, 0.2 s) with the link on
    its 120 nodal coordinates against the same mesh reduced to 12 eigenmodes plus the
    inertial and gravity correction vectors (16 coordinates). Reference: the modal body,
    which converges to the nodal one as its basis grows. Tolerance: the tip-deflection vector
    within 1e-3 of its peak over the swing (issue 11; measured 6.8e-8). That the comparison
    resolves a basis too small: one mode alone misses by 1e-2 (measured), above the tolerance."""
    nodal, summary = arm_tip(tmp_path, "nodal", ["bodies.0.coordinates='nodal'"])
    assert summary["bodies"]["link"]["modes"] == 120 and summary["system"] == "SwingingLink"
    modal, _ = arm_tip(
        tmp_path, "modal", ["bodies.0.modes.count=12", "bodies.0.modes.corrections=['inertial', 'gravity']"]
    )
    one_mode, _ = arm_tip(tmp_path, "one", ["bodies.0.modes.count=1"])
    peak = np.linalg.norm(nodal, axis=1).max()
    error = np.linalg.norm(nodal - modal, axis=1).max() / peak
    coarse = np.linalg.norm(nodal - one_mode, axis=1).max() / peak
    print(f"nodal vs modal arm: peak tip deflection {peak:.4e} m, 16 coordinates {error:.2e}, one mode {coarse:.2e}")
    assert error <= 1e-3
    assert coarse > 1e-3


DEMOS = ROOT / "demos"
BODY_PHYSICS = {
    # thermal eigenstrain with E(T), α(T) tables, from its static equilibrium (no thermal shock)
    "hot_arm": ["simulation.initial='static_gravity'", "simulation.t_end=0.05"],
    # Rayleigh damping and a growing tip load, on the tree (damped and loaded bodies run on it)
    "paper_arm": [
        "simulation.t_end=0.1",
        "bodies.0.damping.rayleigh=[20.0, 1e-6]",
        "bodies.0.loads=[{at='tip', force=[0.0, '-50*t', 0.0]}]",
    ],
    # geometric stiffening (the unit-state K_σ, here of the whole mesh) in the spin-up
    "spin_up": ["simulation.t_end=1.0", "simulation.dt=5e-3"],
}


@pytest.mark.parametrize("name", sorted(BODY_PHYSICS))
def test_body_physics_of_a_nodal_body_is_that_of_the_modal_one(name, tmp_path):
    """What belongs to the body works on nodal coordinates as on modes: the thermal load of
    hot_arm (static start), Rayleigh damping with an applied tip load on the paper arm, and
    the geometric stiffening of the spin-up (small meshes: 10 × 1 cells, 120 dofs).
    Reference: the modal body with 12 modes and the inertial (and gravity, loads)
    correction vectors. Tolerance: the tip-deflection vector to 1e-5 of its peak, the damping
    energy and the load's work to 1e-5 of theirs (measured ≤ 1.1e-7)."""
    corrections = ["inertial", *{"paper_arm": ["gravity", "loads"], "hot_arm": ["gravity"]}.get(name, [])]
    base = [*SMALL_ARM, *BODY_PHYSICS[name]]
    series = {}
    for kind, extra in (
        ("nodal", ["bodies.0.coordinates='nodal'"]),
        ("modal", ["bodies.0.modes.count=12", f"bodies.0.modes.corrections={corrections}"]),
    ):
        run(build(schema.load(DEMOS / f"{name}.toml", base + extra)), tmp_path / kind, MPI.COMM_SELF, progress=False)
        series[kind] = read_csv(tmp_path / kind / "probes.csv")
    header, nodal = series["nodal"]
    deviation = probe_deviation(header, nodal, series["modal"][1])
    print(name, {k: f"{v:.1e}" for k, v in deviation.items()})
    checked = [c for c in header if c.endswith(("_tip_ux", "_tip_uy", "_energy_damping", "_load_work"))]
    assert len(checked) >= 2
    for column in checked:
        assert deviation[column] <= 1e-5, column


SPARSE_CASES = {
    "paper_arm": (None, ["simulation.t_end=0.05"]),  # the link's fast path (SwingingLink)
    "damped_loaded": ("paper_arm", BODY_PHYSICS["paper_arm"]),  # the tree, Rayleigh damping, a load
    "spin_up": ("spin_up", ["simulation.t_end=0.05", "simulation.dt=1e-3"]),  # geometric stiffening K_σ
}


@pytest.mark.parametrize("name", sorted(SPARSE_CASES))
def test_sparse_nodal_path_is_the_dense_one(name, tmp_path, monkeypatch):
    """The nodal body's sparse time step (its m, K, K_σ, the contractions of E, the tree's and
    the link's Jacobians and their sparse LU) gives the probes of the dense n × n path: the
    same body as a modal ReducedBody with the identity basis and E as its 4-index array
    (tests/bodies.dense_twin, its Newton matrices solved by the same SuperLU), on the paper
    arm's link (SwingingLink), on the tree with Rayleigh damping and a tip load, and in the
    spin-up with geometric stiffening (10 × 1 P2 cells, 120 dofs). Reference: the dense
    path. Tolerance: every probe column to 1e-10 of its peak (round-off; measured 0 to 1e-13)."""
    scene, extra = SPARSE_CASES[name]
    path = None if scene is None else DEMOS / f"{scene}.toml"
    overrides = [*SMALL_ARM, *extra, "bodies.0.coordinates='nodal'"]
    sparse = run(build(schema.load(path, overrides)), tmp_path / "sparse", MPI.COMM_SELF, progress=False)
    dense_path(monkeypatch)
    dense = run(build(schema.load(path, overrides)), tmp_path / "dense", MPI.COMM_SELF, progress=False)
    assert sparse["status"] == dense["status"] == "ok" and sparse["system"] == dense["system"]
    header, a = read_csv(tmp_path / "sparse" / "probes.csv")
    deviation = probe_deviation(header, a, read_csv(tmp_path / "dense" / "probes.csv")[1])
    print(name, sparse["system"], f"largest deviation {max(deviation.values()):.1e}")
    assert max(deviation.values()) <= 1e-10


def test_free_nodal_link_in_a_tree_conserves_energy(tmp_path):
    """A nodal link (120 dofs) on a free hinge carrying a modal child on a free hinge at its
    tip (the child moves with the nodal tip's deflection and slope), released under gravity,
    undamped, ρ∞ = 1, h = 1e-3 s, 0.5 s. Reference: conservation of the total energy
    (nothing does work). Tolerance: 5e-6 of the peak kinetic energy (measured 1.9e-6, and
    4.8e-7 at h = 5e-4: the O(h²) energy error of the trapezoidal rule); the link does bend."""
    scene = tmp_path / "free.toml"
    scene.write_text(FREE_TREE)
    summary = run(build(schema.load(scene)), tmp_path / "out", MPI.COMM_SELF, progress=False)
    assert summary["system"] == "Tree" and summary["bodies"]["link"]["modes"] == 120
    header, data = read_csv(tmp_path / "out" / "probes.csv")
    energy, kinetic = data[:, header.index("energy_total")], data[:, header.index("energy_kinetic")]
    drift = np.abs(energy - energy[0]).max() / kinetic.max()
    print(f"free nodal link + child: peak kinetic energy {kinetic.max():.3f} J, drift {drift:.2e} of it")
    assert drift <= 5e-6
    assert np.abs(data[:, header.index("link_tip_uy")]).max() > 1e-5


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not installed")
@pytest.mark.parametrize("solver", ["superlu", "mumps", "iterative"])
def test_nodal_arm_on_two_ranks_is_the_serial_one(tmp_path, solver):
    """The nodal paper arm (small mesh, 0.01 s, XDMF on) on 2 ranks: each rank holds the
    sparse operators gathered by global node index (fem.nodal_body), the coordinates are
    numbered differently, the Newton corrections are solved by ``solver``
    (simulation.linear_solver: SuperLU on every rank's copy, or a PETSc KSP over both ranks,
    MUMPS LU or GMRES with BoomerAMG), everything recorded is the same. Reference: the serial
    run with the same solver. Tolerance: every probe column to 1e-8 of its peak (as
    tests/test_mpi.py; measured 7e-12), the same files."""
    args = ["--set", "bodies.0.coordinates='nodal'", "--set", "simulation.t_end=0.01"]
    args += ["--set", "bodies.0.mesh.divisions=[10, 1]", "--set", "output.plots=false", "--quiet"]
    args += ["--set", f"simulation.linear_solver='{solver}'", "--set", "output.checkpoint_wall=0"]
    serial_and_two_ranks(tmp_path, args)
    header, serial = read_csv(tmp_path / "serial" / "probes.csv")
    _, parallel = read_csv(tmp_path / "mpi" / "probes.csv")
    deviation = probe_deviation(header, serial, parallel)
    print(deviation)
    assert max(deviation.values()) < 1e-8
    assert {p.name for p in (tmp_path / "serial").iterdir()} == {p.name for p in (tmp_path / "mpi").iterdir()}


def test_explain_names_the_coordinates_of_each_body(tmp_path):
    """``explain``'s body terms say which coordinates each body uses (reference: the scene)."""
    scene = tmp_path / "free.toml"
    scene.write_text(FREE_TREE)
    terms = body_terms(build(schema.load(scene)))
    assert terms["link"]["elastic stiffness K"].startswith("nodal coordinates")
    assert terms["child"]["elastic stiffness K"] == "3 modal coordinates"


@pytest.mark.parametrize(
    ("override", "named"),
    [
        ("bodies.0.modes.count=0", "bodies[0].coordinates = 'nodal' with bodies[0].modes.count = 0"),
        ("bodies.0.modes.corrections=['gravity']", "bodies[0].modes.corrections = ['gravity']"),
        ("bodies.0.coordinates='full'", "bodies[0].coordinates"),
    ],
)
def test_what_a_nodal_body_cannot_take_is_refused_naming_the_field(override, named):
    """Validation refuses, before any mesh, what a nodal body cannot take (module
    scene.schema._validate_nodal), naming the field and value."""
    with pytest.raises(schema.SceneError) as err:
        schema.load(None, ["bodies.0.coordinates='nodal'", override])
    assert named in str(err.value)
