"""Elastic–plastic large-deformation nodal bodies (fem.nodal_body.NodalBridge with kinematics
= "large"): the Green–Lagrange strain E fed to the point material, its second Piola–Kirchhoff
stress S back into ∫ δEᵀS dV, the tangent the point tangent's ∫ δEᵀ D_t δE dV plus UFL's
stress stiffness. Against the St Venant–Kirchhoff body (fem.large_deformation), finite
differences, the closed form of a bar in tension beyond yield in GL/PK2 measures, a superposed
rigid rotation (objectivity) and the small-strain plastic body at small loads."""

from __future__ import annotations

import numpy as np
import pytest
from bodies import make_body
from dolfinx import fem
from scipy.optimize import brentq

from flexcreep.fem import _compat
from flexcreep.fem.large_deformation import GreenLagrangeForce
from flexcreep.fem.nodal_body import NodalBridge, NodalInternalForce
from flexcreep.materials.plastic_state import PlasticState
from flexcreep.materials.plasticity import Hardening
from flexcreep.multibody.integrators import solve_linear

L, H_LINK, T_LINK = 1.0, 0.05, 0.01
SIGMA_Y, HARDENING = 200e6, 10e9


@pytest.fixture(scope="module")
def body():
    """A 2-D plane-stress steel bar 1 m × 50 mm × 10 mm, 20 × 2 P2 cells, nodal coordinates."""
    link = make_body(L, H_LINK, T_LINK, divisions=(20, 2), degree=2)
    link.keep_nodal_coordinates()
    return link


def plastic_force(body, kinematics, sigma_y=SIGMA_Y, hardening=HARDENING):
    """The point-material internal force of a von Mises body with linear isotropic hardening,
    on the large-deformation bridge's quadrature (degree 4) whatever the kinematics: the same
    points for both."""
    material = body.model.material
    bridge = NodalBridge(body, body.nodal, degree=4, kinematics=kinematics)
    state = PlasticState(material, Hardening(sigma_y0=sigma_y, isotropic=hardening), bridge.n_points, "plane_stress")
    force = NodalInternalForce(body, bridge, state, "plane_stress")
    return force, state, bridge


def load_path(force, load, factors, rtol=1e-10):
    """Static equilibrium f(η) = λ load through the load factors, Newton on the force's tangent,
    the point state committed at each converged factor (as fem.large_deformation's ramp)."""
    eta = np.zeros_like(load)
    for factor in factors:
        for _ in range(30):
            f, K = force(eta)
            residual = f - factor * load
            if np.linalg.norm(residual) <= rtol * factor * np.linalg.norm(load):
                break
            correction = solve_linear(K, residual)
            eta = eta - correction
            if np.linalg.norm(correction) <= 1e-12 * np.linalg.norm(eta):
                break  # the round-off floor of axial forces far above their resultant
        else:
            raise AssertionError(f"Newton did not converge at load factor {factor}")
        force.commit(eta)
    return eta


def test_below_yield_it_is_the_st_venant_kirchhoff_body(body):
    """At a random finite displacement (|u| ~ 1 cm per node) with a yield stress no point
    reaches, the point-material force and tangent equal the St Venant–Kirchhoff body's UFL
    derivatives of its energy (fem.large_deformation.GreenLagrangeForce, same D) to 1e-12 (the
    bridge's quadrature is exact for that energy), and beyond yield (σ_y = 20 MPa: most points
    yield in the trial) the tangent equals a central difference of the force to 1e-6."""
    force, state, _ = plastic_force(body, "large", sigma_y=1e20)
    eta = 1e-2 * np.random.default_rng(0).standard_normal(body.nodal.n)
    f, K = force(eta)
    state.revert()
    f_svk, K_svk = GreenLagrangeForce(body)(eta)
    assert np.abs(f - f_svk).max() <= 1e-12 * np.abs(f_svk).max()
    assert np.abs(K - K_svk).max() <= 1e-12 * np.abs(K_svk).max()
    force, state, _ = plastic_force(body, "large", sigma_y=20e6)
    eta = 1e-5 * np.random.default_rng(1).standard_normal(body.nodal.n)
    _, K = force(eta)
    assert state.trial.p.max() > 0
    step = 1e-11 * np.random.default_rng(2).standard_normal(body.nodal.n)
    difference = force(eta + step)[0] - force(eta - step)[0]
    state.revert()
    error = np.abs(difference - 2 * K @ step).max() / np.abs(2 * K @ step).max()
    print(f"tangent against the central difference: {error:.2e}")
    assert error < 1e-6


def uniaxial(nominal: float) -> tuple[float, float]:
    """(S, p) of a bar in uniaxial tension at the nominal stress N/A₀ (first Piola–Kirchhoff),
    von Mises with linear hardening on the additive split E = S/E + E_p of the Green–Lagrange
    strain: S = σ_y + H p, E_xx = S/E + p, F_xx = √(1 + 2E_xx), N/A₀ = F_xx S (root of a scalar)."""

    def residual(S):
        return np.sqrt(1 + 2 * (S / 2.0e11 + (S - SIGMA_Y) / HARDENING)) * S - nominal

    S = brentq(residual, SIGMA_Y, nominal, xtol=1e-6)
    return S, (S - SIGMA_Y) / HARDENING


def test_a_bar_in_tension_beyond_yield_follows_the_closed_form(body):
    """A dead axial tip load of nominal stress N/A₀ = 735 MPa in 10 steps (σ_y = 200 MPa,
    H = 10 GPa: p ≈ 5 %, stretch ≈ 1.05). Reference: the closed form in GL/PK2 measures
    (``uniaxial``). Tolerance: 1e-4 on S_xx and p at every point of the middle fifth of the bar
    (measured 3e-5; the clamped root's plane stays 0.3 m away), |S_yy| below 1e-5 S_xx; the
    small-strain plastic body under the same load has σ_xx = N/A₀ there, 5 % above S (the
    stretch the test resolves). Unloaded (NodalInternalForce.unloaded: f = 0 by Newton), the
    middle is stress-free to 1e-4 of S with the plastic strain left, E_xx = p to 1e-4 (measured
    4e-7 and 1e-8)."""
    site = body.load_site("tip", "tip").displacement[0]
    nominal = 735e6
    S_exact, p_exact = uniaxial(nominal)
    for kinematics, expected in (("large", S_exact), ("small", nominal)):
        force, state, bridge = plastic_force(body, kinematics)
        eta = load_path(force, nominal * H_LINK * T_LINK * site, np.linspace(0.1, 1.0, 10))
        middle = np.abs(bridge.X[:, 0] - 0.5 * L) < 0.1 * L
        S, p = state.stress[middle], state.p[middle]
        print(
            f"{kinematics}: S_xx {S[:, 0].min():.6e} .. {S[:, 0].max():.6e} (expected {expected:.6e}), p {p.max():.5f}"
        )
        assert np.abs(S[:, 0] / expected - 1).max() < 1e-4
        assert np.abs(S[:, 1]).max() < 1e-5 * expected
        if kinematics == "large":
            assert np.abs(p / p_exact - 1).max() < 1e-4
            unloaded = force.unloaded(eta, 0.0)
            force(unloaded)
            trial, strain = state.trial, bridge.strain(unloaded)[middle]
            state.revert()
            print(
                f"unloaded: |S| {np.abs(trial.stress[middle]).max():.3e} Pa, "
                f"E_xx − p {np.abs(strain[:, 0] - p).max():.2e}"
            )
            assert np.abs(trial.stress[middle]).max() < 1e-4 * S_exact
            assert np.abs(strain[:, 0] / p - 1).max() < 1e-4
    assert nominal / S_exact - 1 > 0.04


def nodal_positions(body) -> np.ndarray:
    """The undeformed positions X of the free nodes as coordinates (component-major, as η)."""
    X = fem.Function(body.V)
    bs = body.V.dofmap.index_map_bs
    X.x.array[:] = body.V.tabulate_dof_coordinates()[:, :bs].reshape(-1)
    return body.nodal.vector(_compat.petsc_vec(X))


def rotated(eta: np.ndarray, X: np.ndarray, angle: float) -> np.ndarray:
    """The coordinates of the configuration x = X + u(η) turned rigidly by ``angle`` about z
    (the origin): u' = R(X + u) − X, 2-D component-major."""
    c, s = np.cos(angle), np.sin(angle)
    x, y = np.split(X + eta, 2)
    return np.concatenate([c * x - s * y, s * x + c * y]) - X


def test_a_rigid_rotation_leaves_the_yielded_state_unchanged(body):
    """The bar yielded in tension (N/A₀ = 600 MPa, p ≈ 3.8 %) turned rigidly by 30° about the
    root: a trial from the committed state at the turned configuration leaves S and p at every
    point off the root's cells unchanged (to 1e-9 of S and of p: the committed state sits on the yield
    surface, so round-off may flow; E is invariant under a rotation F → RF,
    and so the point state) and turns the nodal forces off those cells with it (f' = R f:
    ∫ F S δE-conjugate forces rotate, to 1e-9 of |f|). The root's clamped nodes cannot turn
    with the body, hence its cells are left out. The small-strain body under the same turn
    takes a spurious stress of order E(1 − cos 30°) (checked above 100 MPa)."""
    site = body.load_site("tip", "tip").displacement[0]
    X = nodal_positions(body)
    cell = L / 20
    nodes = np.split(X, 2)[0] > 1.2 * cell  # free nodes whose cells do not touch the root's
    for kinematics in ("large", "small"):
        force, state, bridge = plastic_force(body, kinematics)
        eta = load_path(force, 600e6 * H_LINK * T_LINK * site, np.linspace(0.2, 1.0, 5))
        f, _ = force(eta)
        state.revert()
        committed, p = state.stress.copy(), state.p.copy()
        f_turned, _ = force(rotated(eta, X, np.pi / 6))
        trial = state.trial
        state.revert()
        off_root = bridge.X[:, 0] > cell
        change = np.abs(trial.stress[off_root] - committed[off_root]).max()
        print(f"{kinematics}: stress change {change:.3e} Pa, p {p.max():.4f}")
        if kinematics == "small":
            assert change > 100e6
            continue
        assert change < 1e-9 * np.abs(committed).max()
        assert np.abs(trial.p[off_root] - p[off_root]).max() < 1e-9 * p.max()
        fx, fy = np.split(f, 2)
        c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
        expected = np.concatenate([c * fx - s * fy, s * fx + c * fy])
        deviation = np.abs((f_turned - expected)[np.concatenate([nodes, nodes])]).max()
        assert deviation < 1e-9 * np.abs(f).max()


def test_at_small_loads_it_is_the_small_strain_plastic_body(body):
    """A transverse dead tip load bending the bar well beyond first yield (σ_y = 20 MPa, the
    root's elastic stress 1.3 σ_y; tip deflection δ ≈ 1.8e-3 L) in 10 steps, both on the same
    quadrature points: the large-deformation plastic body's transverse displacements equal the
    small-strain plastic nodal body's to 2e-4 (measured 4.6e-5: the geometric nonlinearity at
    that δ/L), with the same plastic zone (p > 0 at the same points) and its largest p within
    1e-3; its tip also shortens, by Rayleigh's −(3/5)δ²/L of the bent bar (within 3 %,
    measured 0.8 %; the small-strain body: not, < 1e-2 of that, measured 2e-3)."""
    site = body.load_site("tip", "tip").displacement[1]
    P = 1.3 * 20e6 * T_LINK * H_LINK**2 / (6 * L)  # root stress 6PL/(th²) = 1.3 σ_y < the plastic moment's 1.5
    results = {}
    for kinematics in ("large", "small"):
        force, state, _ = plastic_force(body, kinematics, sigma_y=20e6, hardening=2e9)
        eta = load_path(force, P * site, np.linspace(0.1, 1.0, 10))
        results[kinematics] = eta, state.p.copy()
    (eta, p), (eta_small, p_small) = results["large"], results["small"]
    transverse = slice(body.nodal.nodes, None)  # u_y; the large body's u_x adds the bent bar's shortening
    difference = np.linalg.norm((eta - eta_small)[transverse]) / np.linalg.norm(eta_small[transverse])
    print(f"tip {site @ eta:.4e} m, |η − η_small|/|η_small| = {difference:.2e} (u_y), p_max {p.max():.3e}")
    tip_x = body.load_site("tip", "tip").displacement[0]
    rayleigh = -0.6 * float(site @ eta) ** 2 / L
    print(f"shortening {float(tip_x @ eta):.4e} m, Rayleigh {rayleigh:.4e} m")
    assert p_small.max() > 0 and difference < 2e-4
    assert float(tip_x @ eta) == pytest.approx(rayleigh, rel=0.03)
    assert abs(float(tip_x @ eta_small)) < 1e-2 * abs(rayleigh)
    assert np.array_equal(p > 0, p_small > 0)
    assert p.max() == pytest.approx(p_small.max(), rel=1e-3)
