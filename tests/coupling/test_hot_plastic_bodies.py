"""Temperature in elastic–plastic nodal bodies (coupling.plastic_bodies): the point material
takes the mechanical strain ε(η) − ε_th(t) of the body's temperature provider (the modal
path's coupling.eigenstrains.Eigenstrains) and T(t) for σ_y(T) (material.plasticity
.yield_stress_table). Static checks on the internal force f(η, t) = ∫Bᵀσ dV alone."""

from __future__ import annotations

import shutil
from pathlib import Path

import meshio
import numpy as np
import pytest
from dolfinx import fem
from mpi4py import MPI
from probe_compare import plastic_run_on_two_ranks_is_serial

from flexcreep.coupling.run import Timer, prepare_bodies, run
from flexcreep.fem import _compat
from flexcreep.io.output import OutputFolder
from flexcreep.io.probes import read_csv
from flexcreep.multibody.integrators import solve_linear
from flexcreep.scene import schema
from flexcreep.scene.builder import build

ROOT = Path(__file__).parents[2]
DEMO = ROOT / "demos" / "braked_arm.toml"
E, NU, ALPHA, SIGMA_Y, T_REF = 2.0e11, 0.29, 1.2e-5, 2.5e8, 293.15
BASE = ["output.xdmf=false", "output.plots=false", f"bodies.0.material.alpha={ALPHA}"]


def hot_body(tmp_path: Path, overrides):
    """The braked arm's link (L = 1 m, h = 0.1 m, steel, von Mises, Prager H = 2 GPa) as a
    BodyRun with its temperature overrides."""
    plan = build(schema.load(DEMO, BASE + list(overrides)))
    with OutputFolder(tmp_path, MPI.COMM_SELF, plan.name, [b.name for b in plan.bodies]) as out:
        body = prepare_bodies(plan, MPI.COMM_SELF, Timer(), out, False)[0]
    assert body.load is None  # the temperature acts at the points only, not as a load as well
    return body


def static(force, t: float, n: int) -> np.ndarray:
    """η with f(η, t) = 0 by Newton on the consistent tangent (no inertia, no load)."""
    eta = np.zeros(n)
    for _ in range(30):
        f, K = force(eta, t)
        eta = eta - solve_linear(K, f)
        if np.abs(f).max() <= 1e-9 * np.abs(force(np.zeros(n), t)[0]).max():
            return eta
    raise AssertionError("static Newton did not converge")


def test_a_through_thickness_gradient_bends_the_cantilever_stress_free(tmp_path):
    """T = T_ref + g y, g = ΔT/h, ΔT = 40 K across h = 0.1 m (40 × 4 P2 cells, plane stress):
    a free beam bends stress-free with curvature κ = αΔT/h (beam theory, exact in 2-D for a
    linear T). The clamped root face cannot curve, so its stresses are a self-equilibrated
    end effect (Saint-Venant) that decays within a few h. References and tolerances: (1) past
    x = 3h, |σ| ≤ 1e-3 EαΔT (the end effect decays as e^(−πx/h)) and the total strain is the
    thermal one, ε_xx = α g y, so ∂ε_xx/∂y = κ, to 1e-3 of κ; (2) the tip deflection
    (mean tip-face u_y) −κL²/2 of the beam to 1 % (the root's end effect: measured 4.5e-3);
    (3) the linear thermo-elastic solve K η = f_T of the modal path's eigenstrain load
    (coupling.eigenstrains) to 1e-8: below yield the two paths agree; no point yields."""
    dT, h, L = 40.0, 0.1, 1.0
    body = hot_body(
        tmp_path,
        [
            "bodies.0.mesh.divisions=[40, 4]",
            "bodies.0.temperature.kind='linear'",
            f"bodies.0.temperature.value={T_REF}",
            f"bodies.0.temperature.gradient=[0.0, {dT / h}, 0.0]",
        ],
    )
    force, bridge = body.material_body.force, body.eigen.bridge
    n = body.reduced.K.shape[0]
    eta = static(force, 0.0, n)
    stress, _ = force._update(eta, 0.0)
    total = bridge.strain(eta)
    force.material.revert()
    assert body.material_body.state.trial is None and np.all(body.material_body.state.p == 0.0)
    kappa = ALPHA * dT / h
    far = bridge.X[:, 0] > 3 * h
    scale = E * ALPHA * dT
    print(
        f"far-field |σ| {np.abs(stress[far]).max() / scale:.2e} of EαΔT, near root {np.abs(stress).max() / scale:.2f}"
    )
    assert np.abs(stress[far]).max() <= 1e-3 * scale
    slope = np.polyfit(bridge.X[far, 1], total[far, 0], 1)[0]
    assert slope == pytest.approx(kappa, rel=1e-3)
    tip = body.reduced.probes["tip"][1] @ eta
    print(f"tip deflection {tip:.6e} m, beam −κL²/2 = {-kappa * L**2 / 2:.6e} m ({tip / (-kappa * L**2 / 2) - 1:+.2e})")
    assert tip == pytest.approx(-kappa * L**2 / 2, rel=1e-2)
    linear = solve_linear(body.reduced.K, body.eigen.load(0.0))
    assert np.abs(eta - linear).max() <= 1e-8 * np.abs(linear).max()


def temperature_kinds(tmp_path: Path, T_end: float, t_end: float) -> dict[str, list[str]]:
    """Every temperature kind a modal body takes, each reaching T_end (uniform over the body)
    at t_end (the steady kinds at every time): uniform, linear (zero gradient), an expression
    of t, and a time series of two mesh files."""
    x, y = np.meshgrid(np.linspace(-0.1, 1.1, 7), np.linspace(-0.1, 0.1, 3))
    points = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    ids = np.arange(x.size).reshape(x.shape)
    quads = np.column_stack([ids[:-1, :-1].ravel(), ids[:-1, 1:].ravel(), ids[1:, 1:].ravel(), ids[1:, :-1].ravel()])
    tmp_path.mkdir(parents=True, exist_ok=True)
    files = []
    for name, T in (("cold", T_REF), ("hot", T_end)):
        files.append(tmp_path / f"{name}.vtu")
        meshio.write(files[-1], meshio.Mesh(points, [("quad", quads)], point_data={"T": np.full(x.size, T)}))
    return {
        "uniform": ["bodies.0.temperature.kind='uniform'", f"bodies.0.temperature.value={T_end}"],
        "linear": [
            "bodies.0.temperature.kind='linear'",
            f"bodies.0.temperature.value={T_end}",
            "bodies.0.temperature.gradient=[0.0, 0.0, 0.0]",
        ],
        "expression": [
            "bodies.0.temperature.kind='expression'",
            f"bodies.0.temperature.expression='{T_REF} + {(T_end - T_REF) / t_end}*t'",
        ],
        "file": [
            "bodies.0.temperature.kind='file'",
            "bodies.0.temperature.field='T'",
            f'bodies.0.temperature.files=["{files[0]}", "{files[1]}"]',
            f"bodies.0.temperature.times=[0.0, {t_end}]",
        ],
    }


@pytest.mark.parametrize("kind", ["uniform", "linear", "expression", "file"])
def test_a_fully_constrained_heated_plate_yields_at_the_closed_form_temperature(tmp_path, kind):
    """Every coordinate held (η = 0), heated uniformly by ΔT in plane stress: ε = 0, so
    σ_xx = σ_yy = −EαΔT/(1 − ν) and the von Mises stress is EαΔT/(1 − ν); reference: first
    yield at ΔT_y = σ_y(1 − ν)/(Eα) = 74.0 K (closed form). At 0.999 ΔT_y no point yields,
    at 1.001 ΔT_y every point does, and σ_xx is −EαΔT/(1 − ν) to 1e-10 below yield; each
    temperature kind through the one provider (the time series and the expression reach
    T_REF + ΔT at t_end, the steady kinds at every t)."""
    dT_y = SIGMA_Y * (1 - NU) / (E * ALPHA)
    t_end = 1.0
    for factor in (0.999, 1.001):
        kinds = temperature_kinds(tmp_path / f"{factor}", T_REF + factor * dT_y, t_end)
        body = hot_body(tmp_path / f"{kind}{factor}", ["bodies.0.mesh.divisions=[4, 1]", *kinds[kind]])
        force = body.material_body.force
        stress, _ = force._update(np.zeros(body.reduced.K.shape[0]), t_end)
        yielding = body.material_body.state.trial.yielding
        if factor < 1:
            assert not yielding.any()
            expected = -E * ALPHA * factor * dT_y / (1 - NU)
            assert np.abs(stress[:, :2] - expected).max() <= 1e-10 * abs(expected)
        else:
            assert yielding.all()


def test_yield_stress_table_sets_the_yield_of_a_constrained_plate_at_two_temperatures(tmp_path):
    """σ_y0(T) = 250 MPa at 293.15 K falling linearly to 100 MPa at 893.15 K
    (material.plasticity.yield_stress_table), perfectly plastic (kinematic modulus 0), the
    plate fully held and heated by T = T_ref + 600 t in 60 committed steps. Reference
    (closed form): elastic until EαΔT/(1 − ν) = σ_y0(T_ref + ΔT), i.e. ΔT_y = 250 MPa /
    (Eα/(1 − ν) + 0.25 MPa/K) = 62.5 K; beyond, the equibiaxial stress sits on the surface,
    |σ_xx| = σ_y0(T), checked at T = 593.15 K (175 MPa) and 893.15 K (100 MPa) to 1e-9."""
    table = "[[293.15, 2.5e8], [893.15, 1.0e8]]"
    body = hot_body(
        tmp_path,
        [
            "bodies.0.mesh.divisions=[4, 1]",
            "bodies.0.material.plasticity.yield_stress=",
            f"bodies.0.material.plasticity.yield_stress_table={table}",
            "bodies.0.material.plasticity.kinematic_modulus=0.0",
            "bodies.0.temperature.kind='expression'",
            f"bodies.0.temperature.expression='{T_REF} + 600*t'",
        ],
    )
    force, state = body.material_body.force, body.material_body.state
    zero = np.zeros(body.reduced.K.shape[0])
    slope = E * ALPHA / (1 - NU)
    dT_y = 2.5e8 / (slope + 2.5e5)
    first = None
    for step in range(1, 61):
        t = step / 60
        stress, _ = force._update(zero, t)
        if first is None and state.trial.yielding.any():
            first = 600 * t
        force.commit(zero, t)
        sigma_y = 2.5e8 - 2.5e5 * 600 * t
        if 600 * t in (300.0, 600.0):
            assert np.abs(-stress[:, :2] - sigma_y).max() <= 1e-9 * sigma_y
    assert dT_y <= first < dT_y + 10.0  # the first step past ΔT_y (10 K steps)


def test_a_held_hot_plate_yields_then_relaxes_by_creep_as_the_closed_form(tmp_path):
    """Creep and plasticity at the points of a nodal body (von Mises, perfectly plastic, Norton
    ε̇ = Aσⁿ with A = 1e-45 Pa⁻ⁿ/s, n = 5, one local solve: creep.during_dynamics): the plate
    fully held (η = 0) at a uniform ΔT = 120 K past its first-yield ΔT_y = 74 K, 400 steps of
    2.5 ms. Step 1 yields (p > 0), so the equibiaxial stress sits at σ = σ_y; after it the plate
    relaxes at fixed strain: σ(1 − ν)/E · dσ/dt = −σ ṗ/2 with ṗ = Aσⁿ, i.e. (closed form)
    σ(t)^(1−n) = σ_y^(1−n) + (n − 1) E A (t − t₁)/(2(1 − ν)). Tolerance: 1e-3 of σ at t = 1 s
    (backward Euler's O(h) error over the 25 % relaxation; measured 3.1e-4). The creep work
    equals the elastic energy released, V (1 − ν)/E (σ_y² − σ²) (the trapezoidal dissipation
    of a backward-Euler relaxation telescopes), to 1e-9, and no further plastic work is done."""
    n_exp, A, dT = 5.0, 1e-45, 120.0
    body = hot_body(
        tmp_path,
        [
            "bodies.0.mesh.divisions=[4, 1]",
            "bodies.0.material.plasticity.kinematic_modulus=0.0",
            "bodies.0.temperature.kind='uniform'",
            f"bodies.0.temperature.value={T_REF + dT}",
            "bodies.0.creep.law='norton'",
            f"bodies.0.creep.A={A}",
            f"bodies.0.creep.n={n_exp}",
            "bodies.0.creep.during_dynamics=true",
        ],
    )
    plastic = body.material_body
    force, state = plastic.force, plastic.state
    zero = np.zeros(body.reduced.K.shape[0])
    dt, steps = 2.5e-3, 400
    stresses = []
    for k in range(1, steps + 1):
        stress, _ = force._update(zero, k * dt)
        force.commit(zero, k * dt)
        stresses.append(stress[:, 0].copy())
        if k == 1:
            assert state.p.min() > 0 and np.abs(-stress[:, :2] - SIGMA_Y).max() <= 1e-9 * SIGMA_Y
            plastic_after_yield, crept_after_yield = plastic.dissipated, plastic.crept
    sigma = -np.array(stresses)  # compressive: (steps, points)
    assert np.ptp(sigma[-1]) <= 1e-9 * SIGMA_Y  # uniform over the points
    closed = (SIGMA_Y ** (1 - n_exp) + (n_exp - 1) * E * A * (1.0 - dt) / (2 * (1 - NU))) ** (1 / (1 - n_exp))
    print(
        f"relaxed to {sigma[-1, 0] / 1e6:.4f} MPa, closed form {closed / 1e6:.4f} MPa",
        f"({sigma[-1, 0] / closed - 1:+.1e})",
    )
    assert sigma[-1, 0] < 0.8 * SIGMA_Y  # it does relax
    assert sigma[-1, 0] == pytest.approx(closed, rel=1e-3)
    volume = float(body.eigen.bridge.weights.sum())
    assert volume == pytest.approx(1.0 * 0.1 * 0.01, rel=1e-12)
    released = volume * (1 - NU) / E * (sigma[0, 0] ** 2 - sigma[-1, 0] ** 2)
    assert plastic.crept - crept_after_yield == pytest.approx(released, rel=1e-9)
    assert plastic.dissipated == pytest.approx(plastic_after_yield, rel=1e-9)  # no plastic flow after step 1


HOT_ARM = ROOT / "demos" / "hot_plastic_arm.toml"
#: the hot plastic arm to just past its first yield (t ≈ 0.1 s, the end of its smooth start)
HOT_SHORT = ["output.xdmf=false", "output.plots=false", "simulation.t_end=0.13"]


def test_hot_plastic_arm_closes_its_energy_balance(tmp_path):
    """demos/hot_plastic_arm.toml to t = 0.13 s (520 steps of 0.25 ms, ρ∞ = 1): the hot arm
    (a steady 300 K/m gradient, σ_y0(T), Norton creep) yields at its root. Reference: the
    energy balance with both sinks, joint work = Δ energy_total + link_plastic_work +
    link_creep_work at every step (the temperature is steady, so it does no work).
    Tolerance: 1e-4 of the largest joint work (issue 11; the trapezoidal rule's O(h²))."""
    summary = run(build(schema.load(HOT_ARM, HOT_SHORT)), tmp_path / "hot", MPI.COMM_SELF, progress=False)
    header, data = read_csv(tmp_path / "hot" / "probes.csv")
    col = {c: data[:, header.index(c)] for c in header}
    work, plastic, crept = col["link_joint_work"], col["link_plastic_work"], col["link_creep_work"]
    mismatch = np.abs(work - (col["energy_total"] - col["energy_total"][0]) - plastic - crept).max()
    scale = np.abs(work).max()
    print(
        f"hot arm: work {scale:.2f} J, plastic {plastic[-1]:.4f} J, creep {crept[-1]:.4f} J, balance {mismatch:.2e} J"
    )
    assert plastic[-1] > 0 and crept[-1] > 0
    assert np.all(np.diff(plastic) >= -1e-12 * scale) and np.all(np.diff(crept) >= -1e-12 * scale)
    assert mismatch <= 1e-4 * scale
    zone = summary["bodies"]["link"]["plasticity"]
    assert zone["creep_work_j"] == pytest.approx(crept[-1], rel=1e-12) and zone["c_max"] > 0
    assert summary["plausibility"]["fired"] == []


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not installed")
def test_hot_plastic_arm_on_two_ranks_is_the_serial_one(tmp_path):
    """The short hot plastic arm (above), serial and on 2 ranks: each rank creeps and yields
    its own points, the temperature and σ_y0(T) at each. Reference: the serial run.
    Tolerance: every probe column to 1e-8 of its peak (as the braked arm's), the same plastic
    zone and creep."""
    plastic_run_on_two_ranks_is_serial(tmp_path, HOT_ARM, [*HOT_SHORT, "output.checkpoint_wall=0"], also=("c_max",))


def test_a_plastic_body_heated_in_time_closes_its_energy_balance_with_the_thermal_work(tmp_path):
    """The short hot plastic arm (above) heated while it swings, T = 773 K + 300 K/m·y + 400 K/s·t
    (52 K in 0.13 s): the heating does work on the stored energy, −∫σ:dε_th dV, probed as
    link_eigenstrain_work. Reference: the energy balance joint work + thermal work = Δ
    energy_total + plastic + creep work at every step, within 1e-4 of the largest joint work
    (as the steady arm's); without the thermal work it misses by more than 10× that, so the
    probe is what closes it; the run's own energy check does not fire."""
    heated = [
        *HOT_SHORT,
        "bodies.0.temperature.kind='expression'",
        "bodies.0.temperature.expression='773.15 + 300*y + 400*t'",
        "bodies.0.temperature.gradient=",
        "bodies.0.temperature.value=",
    ]
    summary = run(build(schema.load(HOT_ARM, heated)), tmp_path / "heated", MPI.COMM_SELF, progress=False)
    header, data = read_csv(tmp_path / "heated" / "probes.csv")
    col = {c: data[:, header.index(c)] for c in header}
    gained = col["energy_total"] - col["energy_total"][0] + col["link_plastic_work"] + col["link_creep_work"]
    scale = np.abs(col["link_joint_work"]).max()
    closed = np.abs(col["link_joint_work"] + col["link_eigenstrain_work"] - gained).max()
    open_ = np.abs(col["link_joint_work"] - gained).max()
    thermal = col["link_eigenstrain_work"][-1]
    print(f"heated arm: thermal work {thermal:.4g} J, balance {closed:.2e} J, without it {open_:.2e} J")
    assert closed <= 1e-4 * scale < 0.1 * open_
    assert summary["plausibility"]["fired"] == [] and summary["status"] == "ok"


def stretched(body, e: float) -> np.ndarray:
    """η of the uniform strain ε_xx = e, ε_yy = γ_xy = 0: u = (e x, 0) at every free node (P2
    holds it exactly, and the clamped root x = 0 is at u = 0)."""
    u = fem.Function(body.fe.V)
    u.interpolate(lambda X: np.vstack([e * X[0], 0.0 * X[1]]))
    return body.eigen.bridge.coordinates.vector(_compat.petsc_vec(u))


def path_work(force, etas, times) -> float:
    """Σ ½(f_k + f_{k+1})·(η_{k+1} − η_k) along a path of (η_k, t_k) from the committed state,
    committing each point: the work the coordinates did on the body (exactly Σ w σ̄·Δε at the
    points, f being ∫Bᵀσ dV)."""
    work, f_old = 0.0, None
    for k, (eta, t) in enumerate(zip(etas, times, strict=True)):
        f, _ = force(eta, t)
        if k:
            work += 0.5 * (f + f_old) @ (eta - etas[k - 1])
        force.commit(eta, t)
        f_old = f
    return work


PLANE_STRAIN = ["bodies.0.mesh.divisions=[4, 1]", "bodies.0.material.stress_state='plane_strain'"]


def test_a_hot_plane_strain_block_under_uniaxial_strain_yields_as_the_closed_form(tmp_path):
    """A plane-strain block (von Mises, perfectly plastic σ_y = 250 MPa) at a uniform ΔT = 50 K
    stretched uniformly, ε = (e, 0, ε_zz = 0). Closed forms (isotropic elasticity, ν = 0.29):
    the mechanical strain (e − αΔT, −αΔT, −αΔT) has the deviator of e alone, so the block yields
    at e_y = σ_y/(2G) whatever ΔT; the mean stress is K(e − 3αΔT) throughout (plastic flow is
    isochoric); after yield σ_xx − σ_yy = σ_y and σ_zz = σ_yy = K(e − 3αΔT) − σ_y/3, the stored
    energy is V[σ_y²/(6G) + K(e − 3αΔT)²/2] and the plastic work V(2σ_y/3)(e − e_y). Checked at
    20 steps to e = 2e_y (e_y a step point): σ_zz of the point state, the energy and the
    dissipation to 1e-9, and the balance work = ΔW + dissipation to 1e-10 of the work (exact
    algebra of the trapezoidal sums). A thermal strain folded in-plane, as an elastic plane-strain
    element takes it, would put σ_zz at −2νEαΔT/(1−2ν) instead of −EαΔT/(1−2ν)."""
    dT = 50.0
    body = hot_body(
        tmp_path,
        [
            *PLANE_STRAIN,
            "bodies.0.material.plasticity.kinematic_modulus=0.0",
            "bodies.0.temperature.kind='uniform'",
            f"bodies.0.temperature.value={T_REF + dT}",
        ],
    )
    force, state = body.material_body.force, body.material_body.state
    G, K = E / (2 * (1 + NU)), E / (3 * (1 - 2 * NU))
    e_y, th = SIGMA_Y / (2 * G), ALPHA * dT
    V = float(body.eigen.bridge.weights.sum())
    zero = stretched(body, 0.0)
    E0 = force.energy(zero, 0.0)
    assert E0 == pytest.approx(V * 4.5 * K * th**2, rel=1e-12)  # hydrostatic −3KαΔT: no yield
    strains = [k * e_y / 10 for k in range(21)]
    etas = [stretched(body, e) for e in strains]
    work = path_work(force, etas, [0.0] * len(etas))
    e = strains[-1]
    mean = K * (e - 3 * th)
    assert np.abs(state.stress[:, 0] - state.stress[:, 1] - SIGMA_Y).max() <= 1e-9 * SIGMA_Y
    assert np.abs(state.stress[:, 2] - (mean - SIGMA_Y / 3)).max() <= 1e-9 * SIGMA_Y
    stored = force.energy(etas[-1], 0.0)
    assert stored == pytest.approx(V * (SIGMA_Y**2 / (6 * G) + 0.5 * K * (e - 3 * th) ** 2), rel=1e-9)
    assert force.dissipated == pytest.approx(V * 2 * SIGMA_Y / 3 * (e - e_y), rel=1e-9)
    balance = work - (stored - E0) - force.dissipated
    print(f"plane-strain block: work {work:.6g} J, dissipated {force.dissipated:.6g} J, balance {balance:.1e} J")
    assert abs(balance) <= 1e-10 * abs(work)


def test_plane_strain_block_yields_only_past_the_closed_form_strain(tmp_path):
    """The cold plane-strain block (above, no temperature) under ε = (e, 0, 0): elastic with
    σ_zz = λ e (closed form, 1e-12) at e = 0.999 e_y, every point yielding at 1.001 e_y,
    e_y = σ_y/(2G) (the von Mises stress of uniaxial strain is 2G|e|)."""
    body = hot_body(tmp_path, [*PLANE_STRAIN, "bodies.0.material.plasticity.kinematic_modulus=0.0"])
    force, state = body.material_body.force, body.material_body.state
    G, lam = E / (2 * (1 + NU)), E * NU / ((1 + NU) * (1 - 2 * NU))
    e_y = SIGMA_Y / (2 * G)
    force(stretched(body, 0.999 * e_y), 0.0)
    assert not state.trial.yielding.any()
    assert np.abs(state.trial.stress[:, 2] - lam * 0.999 * e_y).max() <= 1e-12 * SIGMA_Y
    force(stretched(body, 1.001 * e_y), 0.0)
    assert state.trial.yielding.all()


E_TABLE = "[[293.15, 2.0e11], [893.15, 1.0e11]]"
ALPHA_SMALL = 1e-7  # [1/K]: the 600 K of heating stresses the held bar by 4 MPa only, well below yield


def test_a_heated_plastic_bar_follows_its_modulus_table(tmp_path):
    """material.E_table E(T) = 200 GPa at 293.15 K falling linearly to 100 GPa at 893.15 K in a
    plastic plane-stress body (von Mises, Prager H = 2 GPa, α = 1e-7/K), T = T_ref + 600 t. Held at a fixed
    small uniform stretch e = 2e-4 (elastic) while it heats, the stress is D(E(T)) (ε − ε_th)
    at each committed step (closed form: the elastic strain carries over as E changes, so the
    stress scales with E(T); a hypoelastic σₙ + D₁Δε would keep the cold stress), to 1e-12;
    then stretched past yield while heating, the tangent equals a central finite difference
    of the internal force to 1e-6 relative, and the energy balance work + thermal work = ΔW +
    plastic work closes to 1e-10 of the work (the modulus change's ½σₙ·(Cₙ − C₁)σ₁ included)."""
    body = hot_body(
        tmp_path,
        [
            "bodies.0.mesh.divisions=[4, 1]",
            "bodies.0.material.E=",
            f"bodies.0.material.E_table={E_TABLE}",
            f"bodies.0.material.alpha={ALPHA_SMALL}",
            "bodies.0.temperature.kind='expression'",
            f"bodies.0.temperature.expression='{T_REF} + 600*t'",
        ],
    )
    force, state = body.material_body.force, body.material_body.state
    e = 2e-4
    eta = stretched(body, e)
    for k in range(11):
        t = k / 10
        force.commit(eta, t)
        E_T, th = 2e11 - 1e11 * t, ALPHA_SMALL * 600 * t
        expected = E_T / (1 - NU**2) * np.array([e - th - NU * th, NU * (e - th) - th, 0.0, 0.0])
        assert np.abs(state.stress - expected).max() <= 1e-12 * E * e, t
    assert not state.p.any()
    # past yield while heating: the tangent of the point state at E(T)
    etas = [stretched(body, e * (1 + 2 * k)) for k in range(11)]
    heated_before, energy_before = force.heated, force.energy(eta, 1.0)
    work = path_work(force, etas, [1.0 - k / 20 for k in range(11)])
    assert state.p.max() > 1e-3
    rng = np.random.default_rng(3)
    direction = rng.standard_normal(etas[-1].size) * np.abs(etas[-1]).max()
    h, further = 1e-7, 1.001 * etas[-1]  # a further plastic step: off the kink of the committed state
    f_plus, _ = force(further + h * direction, 0.5)
    f_minus, _ = force(further - h * direction, 0.5)
    _, tangent = force(further, 0.5)
    assert state.trial.yielding.all()
    force.material.revert()
    difference = (f_plus - f_minus) / (2 * h)
    error = np.abs(tangent @ direction - difference).max() / np.abs(difference).max()
    print(f"E(T) tangent against finite differences: {error:.1e}")
    assert error <= 1e-6
    thermal = force.heated - heated_before
    balance = work + thermal - (force.energy(etas[-1], 0.5) - energy_before) - force.dissipated
    print(
        f"E(T) bar: work {work:.5g} J, thermal {thermal:.3g} J, plastic {force.dissipated:.4g} J, balance {balance:.1e}"
    )
    assert force.dissipated > 0 and abs(balance) <= 1e-10 * abs(work)


def test_a_stretched_plane_strain_block_relaxes_by_creep_as_the_closed_form(tmp_path):
    """Creep and plasticity at the points of a plane-strain nodal body (von Mises, perfectly
    plastic, Norton ε̇ = Aqⁿ, A = 1e-45 Pa⁻ⁿ/s, n = 5, one local solve), hot (ΔT = 50 K), held at
    the uniaxial strain e = 2e_y (it yields in the first step, q = σ_y), 400 steps of 2.5 ms.
    At fixed strain the deviator relaxes by q̇ = −3G Aqⁿ, i.e. (closed form) q(t)^(1−n) =
    σ_y^(1−n) + 3(n − 1)G A (t − t₁), to 1e-3 (backward Euler's O(h)); the mean stress stays
    K(e − 3αΔT) (creep is isochoric) and σ_zz = σ_yy = mean − q/3, to 1e-9; the creep work
    equals the deviatoric energy released, V (σ_y² − q²)/(6G), to 1e-9."""
    n_exp, A, dT = 5.0, 1e-45, 50.0
    body = hot_body(
        tmp_path,
        [
            *PLANE_STRAIN,
            "bodies.0.material.plasticity.kinematic_modulus=0.0",
            "bodies.0.temperature.kind='uniform'",
            f"bodies.0.temperature.value={T_REF + dT}",
            "bodies.0.creep.law='norton'",
            f"bodies.0.creep.A={A}",
            f"bodies.0.creep.n={n_exp}",
            "bodies.0.creep.during_dynamics=true",
        ],
    )
    plastic = body.material_body
    force, state = plastic.force, plastic.state
    G, K = E / (2 * (1 + NU)), E / (3 * (1 - 2 * NU))
    e = 2 * SIGMA_Y / (2 * G)
    eta = stretched(body, e)
    dt, steps = 2.5e-3, 400
    for k in range(1, steps + 1):
        force(eta, k * dt)
        force.commit(eta, k * dt)
        if k == 1:
            assert state.p.min() > 0
            crept_after_yield = plastic.crept
    q = state.stress[:, 0] - state.stress[:, 1]
    closed = (SIGMA_Y ** (1 - n_exp) + 3 * (n_exp - 1) * G * A * (steps - 1) * dt) ** (1 / (1 - n_exp))
    print(f"plane-strain relaxation: q = {q[0] / 1e6:.4f} MPa, closed form {closed / 1e6:.4f} MPa")
    assert q.max() < 0.9 * SIGMA_Y and np.abs(q - closed).max() <= 1e-3 * closed
    mean = K * (e - 3 * ALPHA * dT)
    assert np.abs(state.stress[:, 2] - (mean - q / 3)).max() <= 1e-9 * SIGMA_Y
    assert np.abs(state.stress[:, 1] - state.stress[:, 2]).max() <= 1e-9 * SIGMA_Y
    V = float(body.eigen.bridge.weights.sum())
    released = V * (SIGMA_Y**2 - q[0] ** 2) / (6 * G)
    assert plastic.crept - crept_after_yield == pytest.approx(released, rel=1e-9)
