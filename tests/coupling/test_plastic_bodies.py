"""Elastic–plastic nodal bodies from the scene (bodies[].material.plasticity) in the one
pipeline (coupling.plastic_bodies): the braked arm (demos/braked_arm.toml)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from bodies import dense_path
from mpi4py import MPI
from probe_compare import plastic_run_on_two_ranks_is_serial, probe_deviation

from flexcreep.coupling.run import run
from flexcreep.io.probes import read_csv
from flexcreep.scene import schema
from flexcreep.scene.builder import build

ROOT = Path(__file__).parents[2]
DEMO = ROOT / "demos" / "braked_arm.toml"
#: the braked arm, short: swung up to 8 rad/s in 0.02 s, braked to rest in 0.02 s from 0.025 s
SHORT = ["output.xdmf=false", "output.plots=false", "parameters.Tu=0.02", "parameters.Th=0.025"]
SHORT += ["parameters.Tb=0.02", "simulation.t_end=0.05", "simulation.dt=1e-4"]


def braked(tmp_path: Path, name: str, overrides=()) -> tuple[list[str], np.ndarray, dict]:
    summary = run(build(schema.load(DEMO, SHORT + list(overrides))), tmp_path / name, MPI.COMM_SELF, progress=False)
    header, data = read_csv(tmp_path / name / "probes.csv")
    return header, data, summary


@pytest.mark.parametrize("stress_state", ["plane_stress", "plane_strain"])
def test_braked_arm_closes_its_energy_balance(tmp_path, stress_state):
    """The short braked arm (6 × 1 P2 cells, von Mises, σ_y = 250 MPa, Prager H = 2 GPa,
    h = 1e-4 s, ρ∞ = 1) yields at its root, in plane stress and in plane strain (where the
    stored energy and the plastic work include σ_zz and ε_p,zz). Reference: the energy balance
    joint work (probe link_joint_work) = Δ energy_total + link_plastic_work at every recorded
    step. Tolerance: 1e-4 of the largest joint work (issue 11), the trapezoidal rule's O(h²)
    energy error. The summary's plastic zone starts at the root."""
    header, data, summary = braked(tmp_path, "braked", [f"bodies.0.material.stress_state='{stress_state}'"])
    col = {c: data[:, header.index(c)] for c in header}
    work, plastic = col["link_joint_work"], col["link_plastic_work"]
    mismatch = np.abs(work - (col["energy_total"] - col["energy_total"][0]) - plastic).max()
    scale = np.abs(work).max()
    print(f"braked arm: work {scale:.2f} J, plastic {plastic[-1]:.3f} J, balance {mismatch:.2e} J")
    assert plastic[-1] > 0.01 * scale  # it does yield
    assert np.all(np.diff(plastic) >= -1e-12 * scale)  # dissipation never returns energy
    assert mismatch <= 1e-4 * scale
    zone = summary["bodies"]["link"]["plasticity"]
    assert zone["p_max"] > 0 and 0 < zone["plastic_volume_fraction"] < 1
    assert zone["plastic_x_range_m"][0] < 0.2  # the hinge is at the root
    assert zone["plastic_work_j"] == pytest.approx(plastic[-1], rel=1e-12)
    assert summary["plausibility"]["fired"] == []


def test_braked_arm_on_sparse_operators_is_the_dense_one(tmp_path, monkeypatch):
    """The short braked arm's plastic nodal body (the tree's path: its tangent ∫Bᵀ D_alg B dV
    at every Newton iteration) on its sparse operators and on its dense twin (the identity
    basis as a modal ReducedBody, E the 4-index array, the tangent and the tree's Jacobians
    dense: tests/bodies.dense_twin). Reference: the dense path. Tolerance: every probe column
    to 1e-10 of its peak (round-off of Newtons to rtol 1e-10), the same plastic work."""
    header, sparse, summary = braked(tmp_path, "sparse")
    dense_path(monkeypatch)
    _, dense, dense_summary = braked(tmp_path, "dense")
    assert summary["system"] == dense_summary["system"] == "Tree"
    deviation = probe_deviation(header, sparse, dense)
    print(f"braked arm, sparse against dense: largest deviation {max(deviation.values()):.1e}")
    assert sparse[-1, header.index("link_plastic_work")] > 0  # it yields
    assert max(deviation.values()) <= 1e-10


def test_a_plastic_body_that_never_yields_is_the_elastic_nodal_body(tmp_path):
    """σ_y = 1e15 Pa: the point material stays elastic, so ∫Bᵀσ dV = K η exactly.
    Reference: the same nodal body without plasticity. Tolerance: every probe column to
    1e-10 of its peak, the joint's axial force link_joint_Fx to 5e-10 (both Newtons to rtol
    1e-12; measured 2.1e-10 on Fx, whose stiff axial path EA/L magnifies the round-off of
    the two assemblies of K, ≤ 2.1e-11 on every other column), the plastic work to 1e-12 of
    the joint work; no plastic zone."""
    tight = ["simulation.newton_rtol=1e-12"]
    header, plastic, summary = braked(tmp_path, "never", [*tight, "bodies.0.material.plasticity.yield_stress=1e15"])
    elastic_header, elastic, _ = braked(tmp_path, "elastic", [*tight, "bodies.0.material.plasticity={}"])
    keep = [c for c in header if c in elastic_header]
    assert set(header) - set(keep) == {"link_plastic_work"}
    deviation = probe_deviation(
        keep,
        plastic[:, [header.index(c) for c in keep]],
        elastic[:, [elastic_header.index(c) for c in keep]],
    )
    print(deviation)
    assert deviation.pop("link_joint_Fx") < 5e-10
    assert max(deviation.values()) < 1e-10
    work = np.abs(plastic[:, header.index("link_joint_work")]).max()
    assert np.abs(plastic[:, header.index("link_plastic_work")]).max() <= 1e-12 * work  # round-off of Δε − D⁻¹Δσ
    assert summary["bodies"]["link"]["plasticity"]["plastic_cells"] == 0


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not installed")
def test_braked_arm_on_two_ranks_is_the_serial_one(tmp_path):
    """The short braked arm with XDMF on, serial and on 2 ranks (each rank updates its own
    quadrature points; a failed update fails every rank). Reference: the serial run.
    Tolerance: every probe column to 1e-8 of its peak (as the nodal body's test; measured
    1.2e-10), the same files, the same plastic zone."""
    sets = [o for o in SHORT if not o.startswith("output.xdmf")] + ["output.checkpoint_wall=0"]  # same files
    plastic_run_on_two_ranks_is_serial(tmp_path, DEMO, sets)
    assert {p.name for p in (tmp_path / "serial").iterdir()} == {p.name for p in (tmp_path / "mpi").iterdir()}


SY_T = "bodies.0.material.plasticity.yield_stress=;bodies.0.material.plasticity.yield_stress_table="
NORTON = "bodies.0.creep.law='norton';bodies.0.creep.A=1e-44;bodies.0.creep.n=5.0;bodies.0.creep.during_dynamics=true"
HOT = "bodies.0.temperature.kind='uniform';bodies.0.temperature.value=400.0;bodies.0.material.alpha=1.2e-5"


@pytest.mark.parametrize(
    ("override", "named"),
    [
        ("bodies.0.material.plasticity.yield_stress=0.0", "bodies[0].material.plasticity.yield_stress = 0.0"),
        ("bodies.0.material.plasticity.yield_stress=-2e8", "bodies[0].material.plasticity.yield_stress = -2"),
        ("bodies.0.material.plasticity.kinematic_modulus=-3e11", "bodies[0].material.plasticity.kinematic_modulus"),
        ("bodies.0.material.plasticity.isotropic_modulus=-1e9", "bodies[0].material.plasticity.isotropic_modulus"),
        ("bodies.0.material.plasticity.curve=[[0.0, 3e8], [0.01, 2e8]]", "bodies[0].material.plasticity.curve"),
        (
            "bodies.0.material.plasticity.curve=[[0.0, 3e8], [0.02, 3.5e8], [0.01, 4e8]]",
            "bodies[0].material.plasticity.curve",
        ),
        ("bodies.0.material.plasticity.criterion='mohr'", "bodies[0].material.plasticity.criterion"),
        (
            "bodies.0.material.plasticity.criterion='tresca'",
            "bodies[0].material.plasticity.kinematic_modulus = 2000000000.0 with bodies[0].material.plasticity"
            ".criterion = 'tresca'",
        ),
        ("bodies.0.material.plasticity.criterion='none'", "with bodies[0].material.plasticity.criterion = 'none'"),
        (
            SY_T + "[[300.0, 2.5e8], [600.0, 1e8]]",
            "bodies[0].material.plasticity.yield_stress_table needs a temperature field",
        ),
        (
            f"{HOT};{SY_T}[[300.0, 2.5e8], [600.0, 0.0]]",
            "bodies[0].material.plasticity.yield_stress_table = [[300.0, 250000000.0], [600.0, 0.0]] is not allowed",
        ),
        (
            f"{HOT};{SY_T}[[600.0, 2.5e8], [300.0, 1e8]]",
            "bodies[0].material.plasticity.yield_stress_table = [[600.0, 250000000.0], [300.0, 100000000.0]] is not",
        ),
        (
            f"{HOT};bodies.0.material.plasticity.yield_stress_table=[[300.0, 2.5e8], [600.0, 1e8]]",
            "give yield_stress = 250000000.0 or yield_stress_table, not both",
        ),
        (
            f"{HOT};{SY_T}[[300.0, 2.5e8], [350.0, 1e8]]",
            "bodies[0].material.plasticity.yield_stress_table covers 300..350 K but the temperature reaches 400 K",
        ),
        (NORTON, "bodies[0].material.plasticity.kinematic_modulus = 2000000000.0 with bodies[0].creep.law = 'norton'"),
        (
            f"{NORTON};bodies.0.material.plasticity.kinematic_modulus=0.0;bodies.0.material.plasticity.criterion='tresca'",
            "bodies[0].material.plasticity.criterion = 'tresca' with bodies[0].creep.law",
        ),
        (
            f"{NORTON};bodies.0.material.plasticity.kinematic_modulus=0.0;bodies.0.creep.during_dynamics=false;"
            "creep_phase.duration=100.0",
            "bodies[0].creep.during_dynamics = false with",
        ),
        (
            f"{NORTON};bodies.0.material.plasticity.kinematic_modulus=0.0;bodies.0.creep.k=0.9",
            "bodies[0].creep.k = 0.9",
        ),
    ],
)
def test_bad_plastic_material_fails_validation_naming_the_field(override, named):
    """Bad material data (σ_y ≤ 0, a negative hardening modulus — below −E included —, a
    decreasing or non-monotone curve, an unknown criterion, a σ_y(T) table with σ_y ≤ 0, with
    temperatures not increasing, without a temperature field, beside yield_stress, or short of
    the temperatures reached) and what a plastic body cannot take (Tresca with kinematic
    hardening; creep with kinematic hardening, Tresca, a creep phase or k ≠ 1) fail at
    validation, before any mesh, naming the field and the value
    (reference: scene.schema.plasticity, scene.schema._validate_nodal_creep)."""
    with pytest.raises(schema.SceneError) as err:
        schema.load(DEMO, override.split(";"))
    assert named in str(err.value)
