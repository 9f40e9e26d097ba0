"""Elastic–plastic modal bodies (coordinates = "modal" with material.plasticity): the nodal
body's point internal force projected on the modal basis, with plastic-strain correction
vectors (fem.plastic_corrections), against the nodal body on the short braked arm."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from mpi4py import MPI
from probe_compare import plastic_run_on_two_ranks_is_serial, probe_deviation

from flexcreep.coupling.run import run
from flexcreep.io.probes import read_csv
from flexcreep.scene import schema
from flexcreep.scene.builder import body_terms, build

ROOT = Path(__file__).parents[2]
DEMO = ROOT / "demos" / "braked_arm.toml"
#: the braked arm, short: swung up to 8 rad/s in 0.02 s, braked to rest in 0.02 s from 0.025 s
SHORT = ["output.xdmf=false", "output.plots=false", "parameters.Tu=0.02", "parameters.Th=0.025"]
SHORT += ["parameters.Tb=0.02", "simulation.t_end=0.05", "simulation.dt=1e-4"]
MODAL = ["bodies.0.coordinates='modal'"]


def braked(folder: Path, overrides=()) -> tuple[list[str], np.ndarray, dict]:
    summary = run(build(schema.load(DEMO, SHORT + list(overrides))), folder, MPI.COMM_SELF, progress=False)
    header, data = read_csv(folder / "probes.csv")
    return header, data, summary


def measures(header: list[str], data: np.ndarray, summary: dict) -> dict[str, float]:
    """The comparison's three numbers: permanent set and peak of the tip's transverse
    deflection [m], plastic work [J]."""
    zone = summary["bodies"]["link"]["plasticity"]
    return {
        "permanent_set": zone["permanent_set_tip_m"][1],
        "peak_tip": float(np.abs(data[:, header.index("link_tip_uy")]).max()),
        "plastic_work": zone["plastic_work_j"],
    }


#: the braked arm with Tresca: the demo's hardening modulus as isotropic hardening (the Tresca
#: return has no kinematic hardening)
TRESCA = ["bodies.0.material.plasticity.criterion='tresca'", "bodies.0.material.plasticity.kinematic_modulus=0.0"]
TRESCA += ["bodies.0.material.plasticity.isotropic_modulus=2e9"]


def arm_runs(root: Path, overrides=()) -> dict[str, tuple[list[str], np.ndarray, dict]]:
    """The short braked arm (with ``overrides``) as the nodal body ("nodal") and as modal bodies
    of 2 eigenmodes with 0 and 16 plastic-strain correction vectors ("modal0", "modal16")."""
    runs = {"nodal": []}
    runs.update({f"modal{k}": [*MODAL, f"bodies.0.modes.plastic_corrections={k}"] for k in (0, 16)})
    return {name: braked(root / name, [*overrides, *extra]) for name, extra in runs.items()}


def modal_errors(runs) -> dict[str, dict[str, float]]:
    """Per modal run of ``arm_runs``: the relative error of each measure against the nodal body."""
    nodal = measures(*runs["nodal"])
    errors = {}
    for name in ("modal0", "modal16"):
        modal = measures(*runs[name])
        errors[name] = {k: abs(modal[k] - nodal[k]) / abs(nodal[k]) for k in nodal}
    print(nodal, errors)
    assert runs["modal16"][2]["bodies"]["link"]["plasticity"]["plastic_corrections"] == 16
    return errors


@pytest.fixture(scope="module")
def arms(tmp_path_factory) -> dict[str, tuple[list[str], np.ndarray, dict]]:
    """The short braked arm (von Mises, the demo's), nodal and modal (arm_runs)."""
    return arm_runs(tmp_path_factory.mktemp("modal_plastic"))


def test_modal_plastic_arm_approaches_the_nodal_one(arms):
    """The modal plastic body against the nodal one (72 dofs) on the same scene. Reference:
    the nodal body (the mesh's exact plasticity). Tolerance, with 2 modes and 16 plastic
    corrections (18 coordinates): permanent set 1 %, plastic work 1 %, peak tip deflection
    1.5 % (measured 0.4 %, 0.6 %, 1.0 %; the README's table); and each error smaller than
    with the modes alone (measured 11 %, 13 %, 1.4 %): the corrections carry the hinge."""
    errors = modal_errors(arms)
    tolerance = {"permanent_set": 0.01, "plastic_work": 0.01, "peak_tip": 0.015}
    for key, tol in tolerance.items():
        assert errors["modal16"][key] <= tol, key
        assert errors["modal16"][key] < errors["modal0"][key], key
    assert errors["modal0"]["permanent_set"] > 0.05  # the modes alone miss the hinge (the test can fail)


@pytest.mark.slow
def test_tresca_modal_plastic_arm_approaches_the_nodal_one(tmp_path):
    """The same comparison with Tresca, isotropic hardening of the demo's modulus (2 GPa).
    Reference: the nodal body. Tolerance, with 16 corrections: plastic work 1 % (as von Mises;
    measured 0.19 %), permanent set 7 % and peak tip deflection 6 % (measured 5.8 % and 4.4 %,
    both over; the README's table), each error smaller than with the modes alone (measured
    7.7 %, 9.8 %, 11 %). Why Tresca's set and peak are looser than von Mises' (0.4 %, 1.0 %):
    von Mises with the same isotropic hardening gives 1.7 %, 1.4 %, 0.14 % (benchmarks/README.md,
    "Modal against nodal plastic body"), and the rest is the criterion's: in plane stress a
    bending fibre's stress (σ_xx, 0, 0) sits on a corner of Tresca's surface, where the flow
    direction is any in a cone, so the corrections (the flow of one trial load) span the nodal
    body's flow less well; 32 corrections (20 kept: the zone's span) leave 5.5 % and 4.1 %."""
    errors = modal_errors(arm_runs(tmp_path, TRESCA))
    tolerance = {"permanent_set": 0.07, "plastic_work": 0.01, "peak_tip": 0.06}
    for key, tol in tolerance.items():
        assert errors["modal16"][key] <= tol, key
        assert errors["modal16"][key] < errors["modal0"][key], key


def test_modal_plastic_arm_closes_its_energy_balance(arms):
    """Reference: joint work (probe link_joint_work) = Δ energy_total + link_plastic_work at
    every recorded step, the nodal body's balance, on the modal body with 16 corrections.
    Tolerance: 1e-4 of the largest joint work (issue 11; the trapezoidal rule's O(h²) error)."""
    header, data, summary = arms["modal16"]
    col = {c: data[:, header.index(c)] for c in header}
    work, plastic = col["link_joint_work"], col["link_plastic_work"]
    mismatch = np.abs(work - (col["energy_total"] - col["energy_total"][0]) - plastic).max()
    scale = np.abs(work).max()
    print(f"modal braked arm: work {scale:.2f} J, plastic {plastic[-1]:.3f} J, balance {mismatch:.2e} J")
    assert plastic[-1] > 0.01 * scale
    assert np.all(np.diff(plastic) >= -1e-12 * scale)
    assert mismatch <= 1e-4 * scale
    assert summary["system"] == "Tree" and summary["plausibility"]["fired"] == []


def test_a_modal_plastic_body_that_never_yields_is_the_elastic_modal_body(tmp_path):
    """σ_y = 1e15 Pa and no plastic corrections: the point material stays elastic on the 2
    modes, so Φᵀ∫Bᵀσ(BΦη) dV = ΦᵀKΦ η. Reference: the same modal body without plasticity
    (which runs on the fast path, SwingingLink: an independent code path). Tolerance: every
    probe column to 1e-9 of its peak (both Newtons to rtol 1e-12; the point sums and the
    assembled ΦᵀKΦ differ by round-off), the plastic work to 1e-12 of the joint work."""
    tight = [*MODAL, "simulation.newton_rtol=1e-12", "bodies.0.modes.plastic_corrections=0"]
    header, plastic, summary = braked(tmp_path / "never", [*tight, "bodies.0.material.plasticity.yield_stress=1e15"])
    elastic_header, elastic, elastic_summary = braked(tmp_path / "elastic", [*tight, "bodies.0.material.plasticity={}"])
    assert (summary["system"], elastic_summary["system"]) == ("Tree", "SwingingLink")
    keep = [c for c in header if c in elastic_header]
    assert set(header) - set(keep) == {"link_plastic_work"}
    deviation = probe_deviation(
        keep, plastic[:, [header.index(c) for c in keep]], elastic[:, [elastic_header.index(c) for c in keep]]
    )
    print(deviation)
    assert max(deviation.values()) < 1e-9
    work = np.abs(plastic[:, header.index("link_joint_work")]).max()
    assert np.abs(plastic[:, header.index("link_plastic_work")]).max() <= 1e-12 * work
    assert summary["bodies"]["link"]["plasticity"]["plastic_cells"] == 0


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not installed")
def test_modal_plastic_arm_on_two_ranks_is_the_serial_one(tmp_path):
    """The short braked arm as a modal plastic body with 8 plastic corrections, serial and on
    2 ranks (each rank updates and sums its own points; the corrections' Gram matrix is
    reduced over the ranks). Reference: the serial run. Tolerance: every probe column to 1e-8
    of its peak (as the nodal body's test), the same plastic zone."""
    sets = [*SHORT, *MODAL, "bodies.0.modes.plastic_corrections=8", "output.checkpoint_wall=0"]
    zones = plastic_run_on_two_ranks_is_serial(tmp_path, DEMO, sets, also=("plastic_corrections",))
    assert zones[0]["plastic_corrections"] == 8


def test_explain_says_which_coordinates_a_plastic_body_yields_on():
    """``explain``'s body terms name the coordinates of a plastic body and why (reference: the
    scene's coordinates and modes.plastic_corrections) and, for a modal one, its accuracy
    against the nodal body for its criterion (the README's and the tests' numbers)."""
    terms = {
        name: body_terms(build(schema.load(DEMO, overrides)))["link"]["plasticity (internal force at the points)"]
        for name, overrides in (
            ("nodal", []),
            ("modal", [*MODAL, "bodies.0.modes.plastic_corrections=12"]),
            ("bare", [*MODAL, "bodies.0.modes.plastic_corrections=0"]),
        )
    }
    assert terms["nodal"].startswith("von_mises, nodal coordinates")
    assert terms["modal"].startswith("von_mises, modal coordinates (coordinates = 'modal', for speed)")
    assert "on 2 eigenmodes and up to 12 plastic-strain correction vectors" in terms["modal"]
    assert "the modes alone miss a plastic hinge" in terms["bare"]
    assert "with 16: within 1 % of the nodal body" in terms["modal"]
    tresca = body_terms(build(schema.load(DEMO, [*TRESCA, *MODAL])))["link"][
        "plasticity (internal force at the points)"
    ]
    assert tresca.startswith("tresca, modal coordinates (coordinates = 'modal', for speed)")
    assert "16 plastic-strain correction vectors" in tresca and "corner of Tresca's surface" in tresca


@pytest.mark.parametrize(
    ("override", "named"),
    [
        (
            "bodies.0.modes.count=0",
            "bodies[0].material.plasticity.criterion = 'von_mises' with bodies[0].modes.count = 0",
        ),
        ("bodies.0.modes.plastic_corrections=-1", "bodies[0].modes.plastic_corrections"),
        (
            "bodies.0.creep.law='norton';bodies.0.creep.A=1e-44;bodies.0.creep.n=5.0;"
            "bodies.0.creep.during_dynamics=true",
            "bodies[0].material.plasticity.kinematic_modulus = 2000000000.0 with bodies[0].creep.law = 'norton'",
        ),
    ],
)
def test_what_a_modal_plastic_body_cannot_take_is_refused_naming_the_field(override, named):
    """Validation refuses, before any mesh, a rigid plastic body, a negative correction count and
    a creeping modal plastic body whose creep is not the point state's (the nodal body's limits),
    naming the field and value."""
    with pytest.raises(schema.SceneError, match=re.escape(named)):
        schema.load(DEMO, [*MODAL, *override.split(";")])
