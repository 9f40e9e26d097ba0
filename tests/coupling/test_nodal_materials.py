"""Nodal bodies whose internal force comes from a point material other than plasticity
(coupling.material_bodies): nonlinear elastic laws (bodies[].material.elastic_law, paper
Eqs. 36–38, fully nonlinear) and the initial state of Eq. 39 (bodies[].initial_state) at the
points of elastic-law and plastic nodal bodies. Static checks solve f(η) = f_ext by Newton
on the body's own tangent ∫Bᵀ D_t B dV; the dynamic ones run the scene."""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import meshio
import numpy as np
import pytest
from cli_runs import serial_and_two_ranks
from mpi4py import MPI
from probe_compare import probe_deviation
from scipy.optimize import brentq

from flexcreep.coupling.run import Timer, prepare_bodies, run
from flexcreep.io.output import OutputFolder
from flexcreep.io.probes import read_csv
from flexcreep.multibody.integrators import solve_linear
from flexcreep.scene import schema
from flexcreep.scene.builder import build
from flexcreep.scene.schema import SceneError

E, NU, RHO = 2.0e11, 0.29, 7850.0
K_BULK, G_SHEAR = E / (3 * (1 - 2 * NU)), E / (2 * (1 + NU))
L, H, B = 1.0, 0.1, 0.01  # the paper arm's link: length, height, thickness [m]
RAMBERG_OSGOOD = {"law": "ramberg_osgood", "reference_stress": 2.0e8, "coefficient": 1.0, "exponent": 5.0}
POWER = {"law": "power", "strain_ref": 1.0e-3, "exponent": 0.4}


def link(law: dict | None = None, divisions=(20, 2), t_end: float = 0.01) -> dict:
    """The paper's arm as a nodal plane-stress body (10 kg tip mass, its joint swung as the
    default scene's), coarse and short, outputs off; ``law``: its material.elastic_law."""
    raw = tomllib.loads(schema.default_scene_path().read_text())
    raw["output"] = {"xdmf": False, "plots": False}
    raw["simulation"].update(t_end=t_end, dt=1e-3)
    body = raw["bodies"][0]
    body["coordinates"] = "nodal"
    body["mesh"]["divisions"] = list(divisions)
    body["modes"] = {"count": 2}
    body["material"] = {"E": E, "nu": NU, "density": RHO}
    if law is not None:
        body["material"]["elastic_law"] = law
    return raw


def body_run(raw: dict, tmp_path: Path):
    """The scene's first body through the per-body pipeline (coupling.run.prepare_bodies)."""
    plan = build(schema.validate(raw))
    with OutputFolder(tmp_path, MPI.COMM_SELF, plan.name, [b.name for b in plan.bodies]) as out:
        return prepare_bodies(plan, MPI.COMM_SELF, Timer(), out, False)[0]


def solve(force, external: np.ndarray, n: int, rtol: float = 1e-11) -> tuple[np.ndarray, list[float]]:
    """η with f(η) = f_ext by Newton on the body's tangent, and the relative residuals
    |f(η_k) − f_ext| / |f_ext| of its iterations."""
    eta, residuals = np.zeros(n), []
    scale = max(np.linalg.norm(external), np.linalg.norm(force(np.zeros(n), 0.0)[0])) or 1.0  # 0: η = 0 is exact
    for _ in range(40):
        f, K = force(eta, 0.0)
        residuals.append(float(np.linalg.norm(f - external) / scale))
        if residuals[-1] <= rtol:
            force.material.revert()
            return eta, residuals
        eta = eta - solve_linear(K, f - external)
    raise AssertionError(f"Newton did not converge: {residuals}")


def tip_traction(body, stress: float) -> np.ndarray:
    """The generalized force of a uniform axial traction ``stress`` [Pa] on the tip face: F
    times the tip-face mean of u_x (probes['tip'][0], the mean of ∫ N dA / A)."""
    return stress * H * B * body.reduced.probes["tip"][0]


def uniaxial_strain(sigma: float, law: dict) -> float:
    """ε_xx of a uniaxial stress σ under the law (independent of the sympy code): the volume
    part σ/(9K) plus the equivalent strain ε̄ of σ̄ = σ (under uniaxial stress e_xx = ε̄):
    Ramberg–Osgood in closed form, the power law inverted by Brent's method."""
    if law["law"] == "ramberg_osgood":
        s0, a, n = law["reference_stress"], law["coefficient"], law["exponent"]
        ebar = sigma / (3 * G_SHEAR) * (1 + a * (sigma / s0) ** (n - 1))
    else:
        er, n = law["strain_ref"], law["exponent"]
        ebar = brentq(lambda e: 3 * G_SHEAR * e * (1 + (e / er) ** 2) ** ((n - 1) / 2) - sigma, 0.0, 1.0, xtol=1e-16)
    return sigma / (9 * K_BULK) + ebar


@pytest.mark.parametrize(("law", "sigma"), [(RAMBERG_OSGOOD, 3.0e8), (POWER, 3.0e8)], ids=["ramberg_osgood", "power"])
def test_a_nodal_bar_under_a_tip_traction_strains_as_the_inverse_of_the_law(tmp_path, law, sigma):
    """The link (20 × 2 P2 cells, plane stress) pulled by a uniform tip traction σ = 300 MPa,
    well into the nonlinear range of each law (Ramberg–Osgood σ0 = 200 MPa, a = 1, n = 5: its
    nonlinear strain is 5× the linear one; power law ε_ref = 1e-3, n = 0.4). Reference: the
    uniaxial closed form ε_xx = σ/(9K) + ε̄(σ) (uniaxial_strain). Past 3h from the clamped
    root (whose blocked contraction is a Saint-Venant end effect) the stress is σ_xx = σ to
    1e-4 and σ_yy, σ_xy ≤ 1e-4 σ, and ε_xx the closed form's to 1e-4. Newton on the
    consistent tangent ∫Bᵀ D_t B dV converges quadratically: the last residual above the
    1e-9 floor is ≤ the square of the one before it (relative residuals, ratio ≤ 1), in at
    most 10 iterations. Control: Newton with the small-strain K (the linear tangent) needs
    more than 20 iterations, so the check can fail. The stored energy ∫W dV (the energy
    balance's) has the internal force as its derivative: a central difference along 1e-3 η
    equals f·δη to 1e-6."""
    body = body_run(link(law), tmp_path)
    force, bridge = body.material_body.force, body.eigen.bridge
    n = body.reduced.K.shape[0]
    external = tip_traction(body, sigma)
    eta, residuals = solve(force, external, n)
    stress, _ = force._update(eta, 0.0)
    strain = bridge.strain(eta)
    force.material.revert()
    far = bridge.X[:, 0] > 3 * H
    expected = uniaxial_strain(sigma, law)
    print(
        f"{law['law']}: ε_xx {strain[far, 0].min():.6e}..{strain[far, 0].max():.6e}, closed form {expected:.6e} "
        f"(linear {sigma / E:.3e}); residuals {[f'{r:.1e}' for r in residuals]}"
    )
    assert np.abs(stress[far, 0] - sigma).max() <= 1e-4 * sigma
    assert np.abs(stress[far, 1:]).max() <= 1e-4 * sigma
    assert np.abs(strain[far, 0] - expected).max() <= 1e-4 * expected
    above = [r for r in residuals if r > 1e-9]
    assert above[-1] <= above[-2] ** 2 and len(residuals) <= 10
    step = 1e-3 * eta  # the stored energy's derivative is the internal force (central difference)
    difference = (force.energy(eta + step, 0.0) - force.energy(eta - step, 0.0)) / 2
    f, _ = force(eta, 0.0)
    force.material.revert()
    assert difference == pytest.approx(f @ step, rel=1e-6)

    iterations, eta = 0, np.zeros(n)  # the control: the linear tangent K
    while np.linalg.norm(force(eta, 0.0)[0] - external) > 1e-9 * np.linalg.norm(external) and iterations < 21:
        eta, iterations = eta - solve_linear(body.reduced.K, force(eta, 0.0)[0] - external), iterations + 1
    force.material.revert()
    assert iterations > 20


def test_the_linear_law_is_the_isotropic_nodal_body_exactly(tmp_path):
    """elastic_law.law = 'linear' (Hooke's law at the points, through the point material)
    against the nodal body without a law (K η): at random coordinates the internal force is
    K η and its tangent K to 1e-12 of their scale (the same quadrature integrates both); the
    swinging arm run for 0.03 s gives every probe column to 1e-9 of its peak."""
    linear, plain = link({"law": "linear"}, t_end=0.03), link(t_end=0.03)
    body = body_run(linear, tmp_path / "body")
    rng = np.random.default_rng(3)
    K = body.reduced.K
    for _ in range(3):
        eta = 1e-4 * rng.standard_normal(K.shape[0])
        f, tangent = body.material_body.force(eta, 0.0)
        assert np.abs(f - K @ eta).max() <= 1e-12 * np.abs(K @ eta).max()
        assert np.abs(tangent - K).max() <= 1e-12 * np.abs(K).max()
    columns = []
    for raw, name in ((linear, "linear"), (plain, "plain")):
        run(build(schema.validate(raw)), tmp_path / name, MPI.COMM_SELF, progress=False)
        columns.append(read_csv(tmp_path / name / "probes.csv"))
    (header, a), (header_plain, b) = columns
    assert header == header_plain
    deviation = probe_deviation(header, a, b)
    print(deviation)
    assert max(deviation.values()) <= 1e-9


def test_the_linear_law_with_an_initial_state_is_the_linear_nodal_body(tmp_path):
    """Eq. 39 two ways on the swinging arm (0.03 s) with ε0 = (1e-4, 0, 0, 0, 0, 0) and a
    uniform σ0_xx = −20 MPa that loads it (both extend the link): at the points of the `linear` law, σ = D(ε − ε0) + σ0
    with K_σ0 η, against the plain nodal body's K η + K_σ0 η − ∫Bᵀ(D ε0 − σ0) dV (its
    eigenstrain load, exact for linear elasticity). Every kinematic and load probe column
    agrees to 1e-7 of its peak (measured 6e-9: each step's Newton stops at 1e-10 of its
    residual's terms, which hold the large forces of σ0); the energy columns are left out (the
    plain body's strain energy is ½ηᵀKη, the point body's ½∫σ·D⁻¹σ dV)."""
    state = {"strain": [1e-4, 0.0, 0.0, 0.0, 0.0, 0.0], "stress": [-2e7, 0.0, 0.0, 0.0, 0.0, 0.0]}
    columns = []
    for name, raw in (("linear", link({"law": "linear"}, t_end=0.03)), ("plain", link(t_end=0.03))):
        raw["bodies"][0]["initial_state"] = dict(state)
        run(build(schema.validate(raw)), tmp_path / name, MPI.COMM_SELF, progress=False)
        columns.append(read_csv(tmp_path / name / "probes.csv"))
    (header, a), (header_plain, b) = columns
    assert header == header_plain
    deviation = probe_deviation(header, a, b)
    print(deviation)
    kinematic = {k: v for k, v in deviation.items() if not k.startswith("energy") and not k.endswith("_work")}
    assert max(kinematic.values()) <= 1e-7
    assert np.abs(a[:, header.index("link_tip_ux")]).max() > 0.5e-4 * L  # ε0 acts: the free expansion's half


def test_a_nonlinear_elastic_arm_closes_its_energy_balance(tmp_path):
    """The swinging arm (0.05 s) with a mild Ramberg–Osgood law (σ0 = 50 MPa, a = 1, n = 5;
    the root's peak stress ~13 MPa softens it by ~0.5 %): elastic, so the joint work equals
    Δ energy_total (whose strain energy is the law's ∫W dV: materials.nonlinear_elastic)
    at every recorded step, to 1e-4 of the largest joint work (the generalized-α balance of
    the modal and plastic bodies); the law acts: the tip deflection differs from the linear
    body's by more than 1e-4 of its peak (measured 1.1e-3; the `linear` law: 1e-11). A
    stronger law (σ0 = 20 MPa) makes the tree's Newton fall back on its finite-difference
    Jacobian from the first step's predictor (README)."""
    law = {**RAMBERG_OSGOOD, "reference_stress": 5.0e7}
    results = {}
    for name, raw in (("law", link(law, t_end=0.05)), ("linear", link(t_end=0.05))):
        run(build(schema.validate(raw)), tmp_path / name, MPI.COMM_SELF, progress=False)
        header, data = read_csv(tmp_path / name / "probes.csv")
        results[name] = {c: data[:, i] for i, c in enumerate(header)}
    col = results["law"]
    work, total = col["link_joint_work"], col["energy_total"]
    mismatch = np.abs(work - (total - total[0])).max()
    scale = np.abs(work).max()
    tip, tip_linear = col["link_tip_uy"], results["linear"]["link_tip_uy"]
    change = np.abs(tip - tip_linear).max() / np.abs(tip_linear).max()
    print(f"energy mismatch {mismatch / scale:.2e} of the joint work; tip change {change:.2e} of its peak")
    assert mismatch <= 1e-4 * scale
    assert change > 1e-4


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not installed")
def test_a_nonlinear_elastic_arm_on_two_ranks_is_the_serial_one(tmp_path):
    """The Ramberg–Osgood arm of the energy test (0.05 s), serial and on 2 ranks: each rank
    updates its own points. Reference: the serial run; every probe column to 1e-8 of its
    peak (as the plastic bodies')."""
    law = {**RAMBERG_OSGOOD, "reference_stress": 5.0e7}
    sets = [
        "output.xdmf=false",
        "output.plots=false",
        "simulation.t_end=0.05",
        "simulation.dt=0.001",
        "bodies.0.coordinates='nodal'",
        "bodies.0.mesh.divisions=[20, 2]",
        "bodies.0.modes.count=2",
        *(f"bodies.0.material.elastic_law.{k}={v!r}" for k, v in law.items()),
    ]
    args = [a for s in sets for a in ("--set", s)] + ["--quiet"]
    serial_and_two_ranks(tmp_path, [str(schema.default_scene_path()), *args])
    header, serial = read_csv(tmp_path / "serial" / "probes.csv")
    _, parallel = read_csv(tmp_path / "mpi" / "probes.csv")
    deviation = probe_deviation(header, serial, parallel)
    print(deviation)
    assert max(deviation.values()) < 1e-8


# ---------------------------------------------------------------------- initial state (Eq. 39)

PLASTIC = {"criterion": "von_mises", "yield_stress": 2.5e8}


def with_material(raw: dict, kind: str) -> dict:
    """The link as a plastic (von Mises, σ_y = 250 MPa) or a Ramberg–Osgood body."""
    material = raw["bodies"][0]["material"]
    if kind == "plastic":
        material["plasticity"] = dict(PLASTIC)
    else:
        material["elastic_law"] = dict(RAMBERG_OSGOOD)
    return raw


def residual_stress(amplitude: float) -> list[str]:
    """A self-equilibrated residual stress on the link's traction-free faces (y = ±h/2 and the
    tip x = L), from the Airy function φ = A (c² − y²)² (L − x)², c = h/2: σ_xx = φ_yy,
    σ_yy = φ_xx, σ_xy = −φ_xy (div σ = 0; σ·n = 0 on the free faces, whatever A); A
    scaled so that |σ_xx| peaks at ``amplitude`` at the root's surface."""
    c = H / 2
    A = amplitude / (8 * c**2 * L**2)  # φ_yy at (0, ±c): 4A (3y² − c²) L² = 8 A c² L²
    xx = f"{A} * 4 * (3*y**2 - {c**2}) * ({L} - x)**2"
    yy = f"{A} * 2 * ({c**2} - y**2)**2"
    xy = f"-{A} * 8 * y * ({c**2} - y**2) * ({L} - x)"
    return [xx, yy, "0", "0", "0", xy]


@pytest.mark.parametrize("kind", ["plastic", "ramberg_osgood"])
def test_a_self_equilibrated_residual_stress_leaves_the_unloaded_body_undeformed(tmp_path, kind):
    """σ0 of residual_stress (peak 150 MPa, below yield) on the unloaded link (40 × 4 P2
    cells): it is in equilibrium, so f(0) = ∫Bᵀσ0 dV vanishes up to the quadrature of a
    degree-4 field (measured: below 1e-3 of ∫|B|ᵀ|σ0| dV, the scale of a load that does not
    cancel) and the body stays undeformed: the tip moves by less than 1e-3 of σ0·L/E (the
    deflection a non-equilibrated σ0 of that size gives). The material keeps σ0 at its points
    (σ = σ0 + D_t(ε) with ε ~ 0, to 1e-3 of its peak), with no yield. Control: the same σ0
    σ0 of that peak not in equilibrium, σ_xx = peak·2y/h (the moment of its tip-face traction
    unbalanced), bends the link: its tip moves by more than 0.1 σ0·L/E."""
    amplitude = 1.5e8
    scale = amplitude * L / E
    tips = {}
    bending = [f"{amplitude} * 2 * y / {H}", "0", "0", "0", "0", "0"]
    for name, fields in (("equilibrated", residual_stress(amplitude)), ("control", bending)):
        raw = with_material(link(divisions=(40, 4)), kind)
        raw["bodies"][0]["initial_state"] = {"stress_expressions": fields}
        body = body_run(raw, tmp_path / name)
        force, n = body.material_body.force, body.reduced.K.shape[0]
        eta, _ = solve(force, np.zeros(n), n)
        tips[name] = np.abs(body.reduced.probes["tip"][:2] @ eta).max()
        if name == "equilibrated":
            stress, _ = force._update(eta, 0.0)
            force.material.revert()
            sigma0 = body.eigen.initial_stress
            assert np.abs(stress - sigma0).max() <= 1e-3 * amplitude
            if kind == "plastic":
                assert np.all(body.material_body.state.p == 0.0)
    print(f"{kind}: tip {tips['equilibrated'] / scale:.2e} of σ0 L/E, control {tips['control'] / scale:.2e}")
    assert tips["equilibrated"] <= 1e-3 * scale
    assert tips["control"] > 0.1 * scale


@pytest.mark.parametrize("kind", ["plastic", "ramberg_osgood"])
def test_a_uniform_initial_strain_is_the_free_expansion(tmp_path, kind):
    """ε0 = (e, 0, 0, 0, 0, 0), e = 1e-3 (0.8 of the yield strain σ_y/E, and where the
    Ramberg–Osgood law's secant modulus is half of E), on the clamped link: u = (e x, 0) is
    compatible with the clamp and leaves ε − ε0 = 0, so the exact solution is stress-free
    with the tip face at u_x = e L (P2 holds it exactly). Reference: that closed form; the
    tip's u_x to 1e-9 of e L, u_y below 1e-9 of e L, every stress below 1e-6 E e; no point
    yields."""
    e = 1e-3
    raw = with_material(link(), kind)
    raw["bodies"][0]["initial_state"] = {"strain": [e, 0.0, 0.0, 0.0, 0.0, 0.0]}
    body = body_run(raw, tmp_path)
    force = body.material_body.force
    n = body.reduced.K.shape[0]
    eta, _ = solve(force, np.zeros(n), n, rtol=1e-13)
    tip = body.reduced.probes["tip"][:2] @ eta
    stress, _ = force._update(eta, 0.0)
    force.material.revert()
    print(f"{kind}: tip {tip} (e L = {e * L}), |σ| {np.abs(stress).max():.2e} Pa")
    assert tip[0] == pytest.approx(e * L, rel=1e-9)
    assert abs(tip[1]) <= 1e-9 * e * L
    assert np.abs(stress).max() <= 1e-6 * E * e
    if kind == "plastic":
        assert np.all(body.material_body.state.p == 0.0)


def test_a_held_pretension_lowers_the_tip_traction_of_first_yield(tmp_path):
    """A uniform axial pretension σ0_xx = 100 MPa held by supports outside the model
    (initial_state.stress_load = false: its reaction ∫Bᵀσ0 dV balances it) on the plastic
    link with ν = 0 (so that the clamped root blocks no contraction and a tip traction s
    stresses it uniaxially and uniformly, σ_xx = s): unloaded it stays at η = 0; pulled, it
    first yields where σ0 + s reaches σ_y, at s = σ_y − σ0 = 150 MPa, and at s = σ_y without
    σ0 (closed form of the superposed uniaxial states). Tolerance 1e-3 of σ_y: the share of
    the load that K_σ0 takes, σ0/E = 5e-4, and the bisection's 2e-7."""
    sigma0 = 1.0e8

    def first_yield(pretension: float) -> float:
        raw = with_material(link(), "plastic")
        raw["bodies"][0]["material"]["nu"] = 0.0
        if pretension:
            raw["bodies"][0]["initial_state"] = {"stress": [pretension, 0, 0, 0, 0, 0], "stress_load": False}
        body = body_run(raw, tmp_path / f"p{pretension:g}")
        force, n = body.material_body.force, body.reduced.K.shape[0]
        if pretension:
            eta, _ = solve(force, np.zeros(n), n)
            assert np.abs(body.reduced.probes["tip"][:2] @ eta).max() <= 1e-12
        lo, hi = 0.0, 2.5e8
        for _ in range(30):  # bisection on "the elastic solution stays below yield"
            mid = 0.5 * (lo + hi)
            eta, _ = solve(force, tip_traction(body, mid), n, rtol=1e-10)
            force._update(eta, 0.0)
            yielded = bool(np.any(body.material_body.state.trial.p > 0))
            force.material.revert()
            lo, hi = (lo, mid) if yielded else (mid, hi)
        return 0.5 * (lo + hi)

    plain, held = first_yield(0.0), first_yield(sigma0)
    print(f"first yield: without σ0 {plain / 1e6:.2f} MPa, with σ0 {held / 1e6:.2f} MPa")
    assert plain == pytest.approx(PLASTIC["yield_stress"], abs=1e-3 * PLASTIC["yield_stress"])
    assert held == pytest.approx(PLASTIC["yield_stress"] - sigma0, abs=1e-3 * PLASTIC["yield_stress"])


def test_a_residual_stress_read_from_a_mesh_file_is_the_expression_one(tmp_path):
    """The residual stress of residual_stress sampled on an 81 × 17 point grid written as a .vtu
    (point data "initial_stress", 6 components) and read back by initial_state.stress_file:
    on the plastic link the points hold the expressions' σ0 to the grid's linear
    interpolation error (≤ 1 % of the peak: h/16 spacing of a quartic in y), and the body
    unloaded moves by less than 1e-2 of σ0·L/E (interpolation breaks the equilibrium a
    little)."""
    amplitude = 1.5e8
    x, y = np.meshgrid(np.linspace(0, L, 81), np.linspace(-H / 2, H / 2, 17))
    points = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    from flexcreep.materials.initial_state import TensorField

    exact = TensorField("σ0", expressions=residual_stress(amplitude))
    ids = np.arange(x.size).reshape(x.shape)
    quads = np.column_stack([ids[:-1, :-1].ravel(), ids[:-1, 1:].ravel(), ids[1:, 1:].ravel(), ids[1:, :-1].ravel()])
    path = tmp_path / "residual.vtu"
    meshio.write(path, meshio.Mesh(points, [("quad", quads)], point_data={"initial_stress": exact(points[:, :2])}))
    raw = with_material(link(divisions=(40, 4)), "plastic")
    raw["bodies"][0]["initial_state"] = {"stress_file": str(path)}
    body = body_run(raw, tmp_path / "run")
    read = body.eigen.initial_stress
    expected = exact(body.eigen.bridge.X)[:, [0, 1, 5]]
    force, n = body.material_body.force, body.reduced.K.shape[0]
    eta, _ = solve(force, np.zeros(n), n)
    tip = np.abs(body.reduced.probes["tip"][:2] @ eta).max()
    print(
        f"file σ0 error {np.abs(read - expected).max() / amplitude:.2e} of the peak; "
        f"tip {tip / (amplitude * L / E):.2e} of σ0 L/E"
    )
    assert np.abs(read - expected).max() <= 0.01 * amplitude
    assert tip <= 1e-2 * amplitude * L / E


@pytest.mark.parametrize(
    ("material", "override", "named"),
    [
        (
            {"law": "power", "strain_ref": 1e-3},
            {},
            "elastic_law.law = 'power' needs bodies[0].material.elastic_law.exponent",
        ),
        ({"law": "ramberg_osgood", "reference_stress": 2e8, "coefficient": 1.0, "exponent": 0.5}, {}, "exponent = 0.5"),
        ({"law": "none", "exponent": 2.0}, {}, "elastic_law.exponent = 2.0 with"),
        ({"law": "power", "strain_ref": 1e-3, "exponent": 0.5, "coefficient": 1.0}, {}, "coefficient = 1.0 is not"),
        (
            POWER,
            {"coordinates": "modal", "initial_state": {"strain": [1e-4, 0, 0, 0, 0, 0]}},
            "initial_state = 'given' with",
        ),
        (POWER, {"kinematics": "large"}, "bodies[0].kinematics = 'large' with"),
        ({"law": "expression", "secant": "1 - ebar/0.01"}, {}, "elastic_law.secant = 1 - 100.0*ebar is not allowed"),
        ({"law": "expression", "secant": "1 + T*ebar"}, {}, "elastic_law.secant = '1 + T*ebar' is not allowed"),
        ({"law": "expression"}, {}, "law = 'expression' needs bodies[0].material.elastic_law.secant"),
    ],
)
def test_bad_elastic_law_fails_validation_naming_the_field(material, override, named):
    """A missing or foreign law parameter, a non-monotone Ramberg–Osgood exponent, and bodies
    that cannot take a law (a modal one with an initial state, large deformation) fail at
    validation naming the field."""
    raw = link(material)
    raw["bodies"][0].update(override)
    with pytest.raises(SceneError) as err:
        schema.validate(raw)
    assert named in str(err.value)


@pytest.mark.parametrize(("law", "shear_factor"), [(POWER, 1.0), ({**RAMBERG_OSGOOD, "exponent": 1.0}, 0.8)])
def test_a_modal_body_takes_the_law_linearised_about_its_undeformed_state(tmp_path, law, shear_factor):
    """A modal body with an elastic law is Hooke's body with the law's tangent at ε = 0 (Eq. 38
    there): K unchanged and G h(0), where h(0) = 1 for the power law and 1/(1 + a) = 0.8 for a
    Ramberg–Osgood law with n = 1, a = 0.25 (a linear law of shear modulus G/(1 + a)). Reference:
    the modal body given those moduli as E and ν in closed form, E_t = 9KG_t/(3K + G_t),
    ν_t = (3K − 2G_t)/(2(3K + G_t)); its modal stiffness equal to 1e-12."""
    if "coefficient" in law:
        law = {**law, "coefficient": 0.25}
    raw = link(law)
    raw["bodies"][0]["coordinates"] = "modal"
    G_t = G_SHEAR * shear_factor
    hooke = link()
    hooke["bodies"][0]["coordinates"] = "modal"
    hooke["bodies"][0]["material"].update(
        E=9 * K_BULK * G_t / (3 * K_BULK + G_t), nu=(3 * K_BULK - 2 * G_t) / (2 * (3 * K_BULK + G_t))
    )
    linearised = body_run(raw, tmp_path / "law").reduced.K
    reference = body_run(hooke, tmp_path / "hooke").reduced.K
    assert np.abs(linearised - reference).max() <= 1e-12 * np.abs(reference).max()
