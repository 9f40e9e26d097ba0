"""Large-deformation nodal bodies (fem.large_deformation: Green–Lagrange strain, St Venant–
Kirchhoff, f and K_T the UFL derivatives of the strain energy) against the elastica of a
cantilever under a dead tip load, the linear nodal body at small loads, the centrifugally
stiffened rotating-beam table, and finite differences of their own energy."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from bodies import STEEL, make_body
from references.rotating_beam import chordwise_mu
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from flexcreep.fem.large_deformation import GreenLagrangeForce, equilibrium_path
from flexcreep.fem.nodal import LimitLoadReached
from flexcreep.multibody.floating_frame import FrameMotion, ModalBodyTerms
from flexcreep.multibody.integrators import solve_linear
from flexcreep.multibody.reduced_body import dense
from flexcreep.multibody.system import quadratic_eigenvalues

E, RHO = STEEL["E"], STEEL["density"]
L, T = 1.0, 0.01
RAMP = (0.25, 0.5, 0.75, 1.0)  # load factors of the static path


def elastica(k: float) -> tuple[float, float]:
    """Tip (shortening, deflection) / L of the inextensible Euler–Bernoulli cantilever under a
    dead transverse tip load P, k = PL²/EI: θ'' = −k cos θ on s ∈ [0, 1], θ(0) = 0, θ'(1) = 0,
    shot on θ'(0) (DOP853, rtol 1e-11) with x' = cos θ, y' = sin θ."""

    def rhs(s, y):
        return [y[1], -k * math.cos(y[0]), math.cos(y[0]), math.sin(y[0])]

    def shoot(slope):
        return solve_ivp(rhs, (0.0, 1.0), [0.0, slope, 0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-13).y[:, -1]

    slope = brentq(lambda c: shoot(c)[1], 0.0, k, xtol=1e-14)
    _, _, x, y = shoot(slope)
    return 1.0 - x, y


def cantilever(h=0.01, divisions=(30, 1), kind="rectangle", t=T):
    """A nodal P2 steel link with its large-deformation force, its reduced body, the generalized
    tip load of a unit force along y (2-D) or z (3-D; the tip-face mean) and EI of that bending."""
    body = make_body(L, h, t, divisions=divisions, degree=2, kind=kind)
    body.keep_nodal_coordinates()
    reduced = body.reduce(1)
    axis = 1 if kind == "rectangle" else 2
    load = body.load_site("tip", "tip").displacement[axis]
    EI = E * (t * h**3 if axis == 1 else h * t**3) / 12
    return GreenLagrangeForce(body), reduced, load, EI, axis


def elastica_tips(ks, **mesh) -> list[tuple[float, float]]:
    """Tip (u_x, u_y) / L of the 2-D cantilever at each k = PL²/EI on the load ramp."""
    force, reduced, load, EI, axis = cantilever(**mesh)
    tip = reduced.probes["tip"]
    out = []
    for k in ks:
        eta, _ = equilibrium_path(force, k * EI / L**2 * load, RAMP, 1e-3)
        out.append((float(tip[0] @ eta) / L, float(tip[axis] @ eta) / L))
    return out


@pytest.mark.mpi
def test_cantilever_follows_the_elastica():
    """2-D plane stress link, L/h = 100, 30 × 1 P2 cells (360 dofs), a dead tip load P with
    PL²/EI = 1, 2, 5, 10 reached by the load ramp 0.25, 0.5, 0.75, 1 through the body's own
    Newton. Reference: the elastica (independent shooting solver above; Bisshopp & Drucker
    1945 tabulate the same: at PL²/EI = 10, x/L = 0.445, y/L = 0.811). Tolerance: 1 % on both
    the shortening and the deflection (measured −0.43 % and −0.23 %: the mesh's linear
    stiffness is 0.23 % soft; serial and on 2 ranks in the MPI tier)."""
    ks = (1.0, 2.0, 5.0, 10.0)
    for k, (ux, uy) in zip(ks, elastica_tips(ks)):
        shortening, deflection = elastica(k)
        errors = (-ux / shortening - 1, uy / deflection - 1)
        print(f"PL²/EI = {k:4g}: u_x/L = {ux:.5f} ({errors[0]:+.2%}), u_y/L = {uy:.5f} ({errors[1]:+.2%})")
        assert max(map(abs, errors)) < 0.01
    assert elastica(10.0) == pytest.approx((1 - 0.445, 0.811), abs=1.5e-3)  # the solver against the table


def test_a_step_newton_cannot_take_is_reported():
    """PL²/EI = 10 in one step with 3 Newton iterations and no step cutting (min_step = 1):
    Newton cannot reach it, and the path ends with LimitLoadReached at load factor 0 naming the
    body, instead of returning the unconverged state. With 12 iterations and step cutting the
    same single target is reached through halved steps (more than one)."""
    force, _, load, EI, _ = cantilever()
    with pytest.raises(LimitLoadReached, match=r"body 'link'.*load factor 0") as failure:
        equilibrium_path(force, 10 * EI / L**2 * load, [1.0], min_step=1.0, max_iterations=3)
    assert failure.value.factor == 0.0 and failure.value.steps == []
    eta, steps = equilibrium_path(force, 10 * EI / L**2 * load, [1.0], min_step=1e-3, max_iterations=12)
    print("cut steps:", [(round(s.factor, 4), s.iterations) for s in steps])
    assert steps[-1].factor == 1.0 and len(steps) > 1 and np.all(np.isfinite(eta))


def test_small_loads_give_the_linear_body():
    """At PL²/EI = 1e-3 and 2e-3 the large-deformation equilibrium η equals the linear nodal
    body's K⁻¹F up to the geometric nonlinearity, which is second order: |η − η_lin| / |η_lin|
    ≤ 1e-3 and doubles (to 2 %) when the load doubles (|η − η_lin| grows by 4, the ratio
    tested against 4 within 2 %; the axial shortening ∝ P² dominates it)."""
    force, reduced, load, EI, _ = cantilever()
    differences = []
    for k in (1e-3, 2e-3):
        F = k * EI / L**2 * load
        eta, _ = equilibrium_path(force, F, [1.0], 1e-3)
        linear = solve_linear(reduced.K, F)
        differences.append(np.linalg.norm(eta - linear))
        assert differences[-1] / np.linalg.norm(linear) < 1e-3
    print(f"|η − η_lin| ratio at twice the load: {differences[1] / differences[0]:.4f}")
    assert differences[1] / differences[0] == pytest.approx(4.0, rel=0.02)


def spin_frame(spin: float) -> FrameMotion:
    """The body frame turning steadily about z at ``spin`` [rad/s]."""
    return FrameMotion(np.eye(3), np.array([0.0, 0.0, spin]), np.zeros(3), np.zeros(3))


def steady_spin(terms: ModalBodyTerms, frame: FrameMotion) -> np.ndarray:
    """η of relative equilibrium in a steadily spinning frame (no gravity), by Newton on the
    body's own elastic equation (residual and Jacobian of multibody.floating_frame)."""
    zero = np.zeros(3)
    eta = np.zeros(terms.n)
    scale = np.linalg.norm(terms.elastic_equation(frame, zero, eta, eta, eta)[0])
    for _ in range(30):
        R, _, _, K = terms.elastic_equation(frame, zero, eta, 0 * eta, 0 * eta)
        if np.linalg.norm(R) <= 1e-9 * scale:
            return eta
        eta = eta - solve_linear(K, R)
    raise AssertionError(f"steady spin {frame.omega[2]} rad/s: Newton did not converge (|R| = {np.linalg.norm(R):.3e})")


def in_plane_mu(terms: ModalBodyTerms, spin: float, scale: float, stretched: bool) -> np.ndarray:
    """The lowest two in-plane frequency parameters μ = ω √(ρAL⁴/EI) of small vibrations about
    the steady spin (``stretched``: about its relative equilibrium, else about η = 0): the
    quadratic eigenproblem of M, the gyroscopic 2Ω̃ coupling and the body's stiffness Jacobian."""
    frame = spin_frame(spin)
    eta = steady_spin(terms, frame) if stretched else np.zeros(terms.n)
    _, M, G, K = terms.elastic_equation(frame, np.zeros(3), eta, 0 * eta, 0 * eta)
    s = quadratic_eigenvalues(*(dense(A) for A in (M, G, K)))  # a nodal body's are sparse
    return np.sort(s.imag[s.imag > 1e-9 * np.abs(s)])[:2] * scale


@pytest.mark.mpi
def test_rotating_beam_stiffens_through_its_kinematics():
    """2-D link L/h = 50, 30 × 1 P2 cells (360 dofs), spinning about z at speed parameter
    λ = Ω √(ρAL⁴/EI) = 0, 4, 8, 12, reduced with no K_σ state: the first two in-plane μ of
    the large-deformation body about its centrifugally stretched equilibrium within 1 % of the
    rotating-beam table √(μ_flap² − λ²) (references/rotating_beam.py, Wright et al. 1982;
    measured ≤ 0.13 %; the table neglects the axial extension and Coriolis coupling the body
    has). The linear nodal body (spin softening, no stiffening) is more than 15 % low at λ = 2
    and diverges by λ = 4 (no stable pair near μ_1): the stiffening comes from the kinematics."""
    h = 0.02
    body = make_body(L, h, T, divisions=(30, 1), degree=2)
    body.keep_nodal_coordinates()
    reduced = body.reduce(1)
    assert not reduced.K_sigma
    large, linear = ModalBodyTerms(reduced, internal=GreenLagrangeForce(body)), ModalBodyTerms(reduced)
    scale = math.sqrt(RHO * h * T * L**4 / (E * T * h**3 / 12))
    for lam in (0.0, 4.0, 8.0, 12.0):
        error = in_plane_mu(large, lam / scale, scale, stretched=True) / chordwise_mu(lam, 2) - 1
        print(f"λ = {lam:4.1f}: large-deformation errors {error}")
        assert np.all(np.abs(error) < 0.01)
    assert in_plane_mu(linear, 2.0 / scale, scale, False)[0] < 0.85 * chordwise_mu(2.0, 1)[0]
    softened = in_plane_mu(linear, 4.0 / scale, scale, False)
    assert not np.any(np.abs(softened / chordwise_mu(4.0, 1)[0] - 1) < 0.1)


@pytest.mark.parametrize(("kind", "divisions"), [("rectangle", (6, 1)), ("box", (3, 1, 1))])
def test_force_and_tangent_are_derivatives_of_the_energy(kind, divisions):
    """At a large displacement (the linear response to a tip load of 30 % of L), central finite
    differences (step 1e-6 of |η|) of the energy Π(η) give f(η) and of f(η) give K_T(η) δ, in 2-D
    and 3-D. Tolerance: 1e-6 of |f| and of |K_T δ| (the differences' truncation is ~1e-9)."""
    force, reduced, load, _, axis = cantilever(h=0.1, divisions=divisions, kind=kind)
    tip = reduced.probes["tip"][axis]
    eta = solve_linear(reduced.K, load)
    eta *= 0.3 * L / (tip @ eta)
    f, K = force(eta)
    rng = np.random.default_rng(1)
    direction = rng.standard_normal(eta.size)
    step = 1e-6 * np.linalg.norm(eta) * direction / np.linalg.norm(direction)
    slope = (force.energy(eta + step) - force.energy(eta - step)) / 2
    assert slope == pytest.approx(f @ step, rel=1e-6)
    difference = (force.force(eta + step) - force.force(eta - step)) / 2
    assert np.linalg.norm(difference - K @ step) <= 1e-6 * np.linalg.norm(K @ step)
    assert np.linalg.norm(f - reduced.K @ eta) > 0.01 * np.linalg.norm(f)  # far from linear here


def test_three_dimensional_cantilever_converges_to_the_elastica():
    """3-D box link (L/h = 50, square section, P2 tetrahedra: n × 1 × 1 hexahedra of 6), an
    out-of-plane dead tip load PL²/EI = 1. Reference: the elastica. A single layer of
    tetrahedra membrane-locks when it bends far, so the 3-D body is checked by convergence:
    from n = 8 (432 dofs) to n = 16 (864 dofs) the error of the shortening and of the deflection
    falls by more than 3 (measured 8.1 % → 2.4 % and 4.5 % → 1.4 %), to below 3 % (the 2-D
    test is the 1 % acceptance)."""
    shortening, deflection = elastica(1.0)
    errors = []
    for n in (8, 16):
        force, reduced, load, EI, axis = cantilever(h=0.02, divisions=(n, 1, 1), kind="box", t=0.02)
        tip = reduced.probes["tip"]
        eta, _ = equilibrium_path(force, EI / L**2 * load, (0.5, 1.0), 1e-3)
        errors.append(np.abs([(tip[0] @ eta) / L / shortening + 1, (tip[axis] @ eta) / L / deflection - 1]))
        print(f"3-D, {n} cells along: errors {errors[-1]}")
    assert np.all(errors[1] < errors[0] / 3) and np.all(errors[1] < 0.03)


def test_two_ranks_give_the_serial_elastica():
    """The 2-D elastica at PL²/EI = 2 and 10 on 2 ranks (mpirun, this file as a script) equals
    the serial tip displacements. Tolerance: 1e-8 relative (Newton converges to 1e-9 of the
    load on either; the nodal numbering differs between 1 and 2 ranks, the tips do not)."""
    ks = (2.0, 10.0)
    serial = elastica_tips(ks)
    env = {
        "OMPI_ALLOW_RUN_AS_ROOT": "1",
        "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
        "OMPI_MCA_rmaps_base_oversubscribe": "1",
    }
    root = Path(__file__).parents[2]
    result = subprocess.run(
        ["mpirun", "-n", "2", sys.executable, __file__, *map(str, ks)],
        env={**__import__("os").environ, **env, "PYTHONPATH": f"{root}:{root / 'tests'}"},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    parallel = json.loads(result.stdout.strip().splitlines()[-1])
    np.testing.assert_allclose(parallel, serial, rtol=1e-8)


if __name__ == "__main__":  # the 2-rank half of test_two_ranks_give_the_serial_elastica
    from mpi4py import MPI

    tips = elastica_tips([float(k) for k in sys.argv[1:]])
    if MPI.COMM_WORLD.rank == 0:
        print(json.dumps(tips))
