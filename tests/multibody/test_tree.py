"""Trees of modal bodies, planar and spatial (Kane's equations by recursion), mesh-free."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from references.spatial import rigid_spatial_pendulum_reference, rotation_taking, turned_body
from scipy.integrate import solve_ivp
from test_floating_frame import GRAVITY, PHI, X, eta, point_mass_body

from flexcreep.multibody.integrators import GeneralizedAlpha, _difference_jacobian, _linearisation
from flexcreep.multibody.motion import PrescribedAngle
from flexcreep.multibody.reduced_body import ReducedBody
from flexcreep.multibody.system import SwingingLink
from flexcreep.multibody.tree import FreeSlide, Joint, Tree, TreeBody, central_jacobian, elastic_rotation

G = 9.81


def point_mass(m, L) -> ReducedBody:
    """A rigid body: mass m at (L, 0, 0) of its frame (no modes)."""
    return ReducedBody(
        name="mass",
        mass=m,
        S=np.array([m * L, 0, 0]),
        J=np.diag([m * L * L, 0, 0]),
        C=np.zeros((3, 0)),
        D=np.zeros((3, 3, 0)),
        E=np.zeros((3, 3, 0, 0)),
        K=np.zeros((0, 0)),
        omegas=np.zeros(0),
    )


def integrate(tree, q0, u0, dt, t_end, rho_inf=1.0, every=None):
    ga = GeneralizedAlpha(rho_inf, dt)
    s = ga.initial_state(tree, 0.0, q0, u0)
    out = [s]
    for i in range(round(t_end / dt)):
        s = ga.step(tree, s)
        if every and (i + 1) % every == 0:
            out.append(s)
    return s, out


def test_one_body_on_a_prescribed_joint_is_the_swinging_link():
    """A tree of one flexible body on a prescribed joint gives SwingingLink's residual
    (same Kane equations, other route: 1e-10 relative)."""
    body = point_mass_body()
    motion = PrescribedAngle.from_scene(angle="0.7*sin(2*t) + 0.3*t**2")
    tree = Tree([TreeBody(body, Joint(prescribed=motion))], GRAVITY[:2])
    link = SwingingLink(body, motion, GRAVITY[:2])
    args = (0.4, eta(0.4), 0.3 * eta(0.5), -2.0 * eta(0.1))
    R_tree, M_tree, *_ = tree.residual(*args)
    R_link, M_link, *_ = link.residual(*args)
    np.testing.assert_allclose(R_tree, R_link, rtol=1e-10, atol=1e-10 * np.abs(R_link).max())
    np.testing.assert_allclose(M_tree, M_link, rtol=1e-12, atol=1e-12)


def double_pendulum_reference(m1, m2, L1, L2, a1, a2, t):
    """Classical point-mass double pendulum, absolute angles ϑ from the downward vertical."""

    def rhs(_, y):
        t1, t2, w1, w2 = y
        d = t1 - t2
        Mm = np.array([[(m1 + m2) * L1, m2 * L2 * math.cos(d)], [L1 * math.cos(d), L2]])
        f = np.array(
            [-m2 * L2 * w2**2 * math.sin(d) - (m1 + m2) * G * math.sin(t1), L1 * w1**2 * math.sin(d) - G * math.sin(t2)]
        )
        return [w1, w2, *np.linalg.solve(Mm, f)]

    sol = solve_ivp(rhs, (0, t[-1]), [a1, a2, 0.0, 0.0], t_eval=t, method="DOP853", rtol=1e-11, atol=1e-12)
    return sol.y[0], sol.y[1]


def test_rigid_double_pendulum_matches_the_classical_equations():
    """Two point masses on free hinges (φ1 = ϑ1 − π/2, φ2 = φ1 + θ2): both absolute angles
    follow the classical double pendulum (scipy DOP853, rtol 1e-11) within 1e-3 rad over
    2 s (generalized-α, ρ∞ = 1, h = 1e-3 s)."""
    m1, m2, L1, L2, a1, a2 = 1.0, 0.7, 1.0, 0.8, 1.2, -0.6
    tree = Tree(
        [
            TreeBody(point_mass(m1, L1), Joint()),
            TreeBody(
                point_mass(m2, L2),
                Joint(),
                parent=0,
                attach=np.array([L1, 0, 0]),
                attach_displacement=np.zeros((3, 0)),
                attach_rotation=np.zeros(0),
            ),
        ],
        np.array([0.0, -G]),
    )
    q0 = np.array([a1 - math.pi / 2, a2 - a1])
    _, states = integrate(tree, q0, np.zeros(2), 1e-3, 2.0, every=10)
    t = np.array([s.t for s in states])
    ref1, ref2 = double_pendulum_reference(m1, m2, L1, L2, a1, a2, t)
    ours1 = np.array([s.q[0] for s in states]) + math.pi / 2
    ours2 = ours1 + np.array([s.q[1] for s in states])
    error = max(np.abs(ours1 - ref1).max(), np.abs(ours2 - ref2).max())
    print(f"rigid double pendulum: max angle deviation {error:.2e} rad over 2 s")
    assert error < 1e-3


def flexible_double_pendulum():
    """Two synthetic flexible bodies (point masses with random modes); the child hangs at the
    parent's point 2 and takes its modal displacement and (made-up) slope there."""
    body = point_mass_body()
    psi = np.array([0.3, -0.2, 0.1])
    return Tree(
        [
            TreeBody(body, Joint()),
            TreeBody(
                body, Joint(stiffness=5.0), parent=0, attach=X[2], attach_displacement=PHI[2], attach_rotation=psi
            ),
        ],
        np.array([0.0, -G]),
    )


@pytest.mark.slow
def test_free_flexible_double_pendulum_conserves_energy():
    """Unactuated, undamped (a hinge spring is conservative), ρ∞ = 1, h = 1e-3 s: the total
    energy of the flexible double pendulum stays constant to 1e-5 relative over 10 s."""
    tree = flexible_double_pendulum()
    q0 = np.concatenate([[0.9, -0.5], 0.05 * np.ones(3), -0.03 * np.ones(3)])
    e0 = tree.energy(0.0, q0, np.zeros(tree.n))
    _, states = integrate(tree, q0, np.zeros(tree.n), 1e-3, 10.0, every=100)
    energies = np.array([tree.energy(s.t, s.q, s.v) for s in states])
    scale = np.abs(energies - energies.mean()).max() + abs(e0)
    drift = np.abs(energies - e0).max() / abs(e0)
    print(f"flexible double pendulum: energy {e0:.6f} J, max drift {drift:.2e} over 10 s")
    assert drift < 1e-5 and scale > 0


def test_kane_residual_is_the_power_balance():
    """For the conservative free tree, dE/dt along any (u, u̇) equals uᵀ R(q, u, u̇): Kane's
    equations and the energy are the same mechanics (finite difference of E, 1e-6)."""
    tree = flexible_double_pendulum()
    rng = np.random.default_rng(3)
    q, u, udot = rng.normal(size=tree.n) * 0.2, rng.normal(size=tree.n) * 0.5, rng.normal(size=tree.n)
    assert energy_rate(tree, q, u, udot) == pytest.approx(u @ tree.residual(0.0, q, u, udot)[0], rel=1e-6)


def energy_rate(tree, q, u, udot, h=1e-6) -> float:
    """dE/dt along (q, u, u̇) at t = 0 by central differences of the tree's energy."""
    return (
        tree.energy(0.0, q + h * u + 0.5 * h * h * udot, u + h * udot)
        - tree.energy(0.0, q - h * u + 0.5 * h * h * udot, u - h * udot)
    ) / (2 * h)


@pytest.mark.slow
def test_free_spinning_flexible_body_conserves_angular_momentum():
    """A flexible body on a torque-free hinge, no gravity, spun at 3 rad/s from a deflected
    shape: its angular momentum about the hinge axis (z) stays constant to 1e-6 relative over
    5 s (ρ∞ = 1, h = 1e-3 s) while the elastic energy exchanges with the rotation."""
    tree = Tree([TreeBody(point_mass_body(), Joint())], np.zeros(2))
    q0 = np.concatenate([[0.0], [0.08, -0.05, 0.03]])
    u0 = np.concatenate([[3.0], np.zeros(3)])
    H0 = tree.angular_momentum(0.0, q0, u0)[2]
    _, states = integrate(tree, q0, u0, 1e-3, 5.0, every=50)
    H = np.array([tree.angular_momentum(s.t, s.q, s.v)[2] for s in states])
    rates = np.array([s.v[0] for s in states])
    drift = np.abs(H - H0).max() / abs(H0)
    print(
        f"free spinning body: H = {H0:.6f} kg m²/s, drift {drift:.2e}; hinge rate varies "
        f"{rates.min():.3f}..{rates.max():.3f} rad/s"
    )
    assert drift < 1e-6
    assert rates.max() - rates.min() > 1e-3  # the deformation really exchanges momentum


def test_pendulum_on_a_prescribed_sliding_support():
    """A point-mass pendulum whose pivot slides horizontally, x_s = 0.2 sin(3t) (a prescribed
    translation ζ): its angle ϑ from the downward vertical follows
    ϑ̈ = −(g/L) sin ϑ − (ẍ_s/L) cos ϑ (scipy DOP853, rtol 1e-11) within 1e-5 rad over 3 s."""
    L, m = 0.7, 1.3
    slide = PrescribedAngle.from_scene(angle="0.2*sin(3*t)")
    tree = Tree([TreeBody(point_mass(m, L), Joint(slide=slide))], np.array([0.0, -G]))
    a0 = 0.4
    _, states = integrate(tree, np.array([a0 - math.pi / 2]), np.zeros(1), 1e-3, 3.0, every=10)

    def rhs(t, y):
        return [y[1], -G / L * math.sin(y[0]) + 0.2 * 9.0 * math.sin(3 * t) / L * math.cos(y[0])]

    t = np.array([s.t for s in states])
    ref = solve_ivp(rhs, (0, t[-1]), [a0, 0.0], t_eval=t, method="DOP853", rtol=1e-11, atol=1e-12).y[0]
    ours = np.array([s.q[0] for s in states]) + math.pi / 2
    error = np.abs(ours - ref).max()
    print(f"sliding-support pendulum: max deviation {error:.2e} rad")
    assert error < 1e-5


# -- spatial trees -----------------------------------------------------------------------------


def test_elastic_rotation_has_the_exact_tangent_and_bias():
    """exp(φ̃) along φ(t) = φ0 + φ1 t + φ2 t²: its angular velocity Ṙ Rᵀ (central finite
    difference of the rotation matrix, h = 1e-5) is T(φ) φ̇ to 1e-8, and the derivative of
    T φ̇ (finite difference) is T φ̈ + bias to 1e-6, on both sides of the series switch
    (|φ| = 0.05 and 0.8)."""
    rng = np.random.default_rng(5)
    for size in (0.05, 0.8):
        phi0, phi1, phi2 = rng.normal(size=(3, 3))
        phi0 *= size / np.linalg.norm(phi0)
        phi = lambda t: phi0 + phi1 * t + phi2 * t * t  # noqa: E731
        dphi = lambda t: phi1 + 2.0 * phi2 * t  # noqa: E731
        h = 1e-5
        R, T, bias = elastic_rotation(phi(0.0), dphi(0.0))
        Rdot = (elastic_rotation(phi(h), dphi(h))[0] - elastic_rotation(phi(-h), dphi(-h))[0]) / (2 * h)
        W = Rdot @ R.T
        np.testing.assert_allclose(W, -W.T, atol=1e-8)
        np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], T @ dphi(0.0), atol=1e-8)

        def omega(t):
            return elastic_rotation(phi(t), dphi(t))[1] @ dphi(t)

        domega = (omega(h) - omega(-h)) / (2 * h)
        np.testing.assert_allclose(domega, T @ (2.0 * phi2) + bias, atol=1e-6)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)


def test_one_body_about_any_axis_is_the_swinging_link_of_the_turned_body():
    """A flexible body on a prescribed joint about an inclined axis a is the z-axis
    SwingingLink of the same body turned by Q (Q a = z) under the turned gravity Q g: the
    elastic equations are frame-invariant scalars (residual and mass matrix to 1e-10)."""
    body = point_mass_body()
    motion = PrescribedAngle.from_scene(angle="0.7*sin(2*t) + 0.3*t**2")
    axis = np.array([0.4, -0.5, 0.75])
    axis /= np.linalg.norm(axis)
    Q = rotation_taking(axis, np.array([0.0, 0.0, 1.0]))
    tree = Tree([TreeBody(body, Joint(prescribed=motion, axis=axis))], GRAVITY)
    link = SwingingLink(turned_body(body, Q), motion, Q @ GRAVITY)
    args = (0.4, eta(0.4), 0.3 * eta(0.5), -2.0 * eta(0.1))
    R_tree, M_tree, *_ = tree.residual(*args)
    R_link, M_link, *_ = link.residual(*args)
    np.testing.assert_allclose(R_tree, R_link, rtol=1e-10, atol=1e-10 * np.abs(R_link).max())
    np.testing.assert_allclose(M_tree, M_link, rtol=1e-10, atol=1e-12)


def spatial_flexible_double_pendulum():
    """Two synthetic flexible bodies on free joints about skew axes; the child hangs at the
    parent's point 2 with its modal displacement and a made-up 3-D slope map there (large,
    so that |φ| crosses the exponential map's series switch), and slides freely on a spring
    along a skew axis of the parent. Speeds: 2 joint angles, the slide, 2 × 3 modes."""
    body = point_mass_body()
    psi = np.random.default_rng(11).normal(size=(3, 3))
    elbow = Joint(
        stiffness=5.0,
        axis=np.array([1.0, 0.5, 0.2]),
        slide=FreeSlide(stiffness=200.0, rest=0.05),
        slide_axis=np.array([0.6, -0.8, 0.0]),
    )
    return Tree(
        [
            TreeBody(body, Joint(axis=np.array([0.3, 0.2, 1.0]))),
            TreeBody(body, elbow, parent=0, attach=X[2], attach_displacement=PHI[2], attach_rotation=psi),
        ],
        GRAVITY,
    )


def test_spatial_kane_residual_is_the_power_balance():
    """Spatial tree with 3-D slopes and a free slide: dE/dt along any (u, u̇) equals uᵀ R (finite difference of
    E, 1e-6) — the exponential map's tangent and bias are the exact derivatives."""
    tree = spatial_flexible_double_pendulum()
    rng = np.random.default_rng(4)
    for _ in range(3):
        q, u, udot = rng.normal(size=tree.n) * 0.3, rng.normal(size=tree.n) * 0.5, rng.normal(size=tree.n)
        assert energy_rate(tree, q, u, udot) == pytest.approx(u @ tree.residual(0.0, q, u, udot)[0], rel=1e-6)


def test_free_spatial_flexible_double_pendulum_conserves_energy():
    """Skew joint axes, 3-D slopes, 3-D gravity, a sprung free slide; unactuated and
    undamped, ρ∞ = 1, h = 1e-3 s: the total energy stays constant to 1e-5 relative over 4 s."""
    tree = spatial_flexible_double_pendulum()
    q0 = np.concatenate([[0.9, -0.5, 0.0], 0.05 * np.ones(3), -0.03 * np.ones(3)])
    u0 = np.concatenate([[1.0, -2.0, 0.3], np.zeros(6)])
    e0 = tree.energy(0.0, q0, u0)
    _, states = integrate(tree, q0, u0, 1e-3, 4.0, every=100)
    energies = np.array([tree.energy(s.t, s.q, s.v) for s in states])
    drift = np.abs(energies - e0).max() / abs(e0)
    swing = np.ptp([s.q[1] for s in states])
    slide = np.ptp([s.q[2] for s in states])
    print(
        f"spatial flexible double pendulum: energy {e0:.6f} J, max drift {drift:.2e} over 4 s, "
        f"elbow swings {swing:.2f} rad, slides {slide:.3f} m"
    )
    assert drift < 1e-5
    assert swing > 0.5 and slide > 0.01  # it really moves


def massless() -> ReducedBody:
    return point_mass(0.0, 0.0)


@pytest.mark.slow
def test_flexible_body_on_a_spherical_joint_conserves_its_angular_momentum_vector():
    """A flexible body on three revolute joints at one point (axes z, y', x'': a spherical
    joint through two massless links), no gravity, spun from a deflected shape: the pivot
    force has no moment about the pivot, so the whole 3-vector H stays constant to 1e-6 of
    |H| over 3 s (ρ∞ = 1, h = 1e-3 s) while the body tumbles."""
    joint_frame = dict(attach_displacement=np.zeros((3, 0)), attach_rotation=np.zeros((3, 0)))
    tree = Tree(
        [
            TreeBody(massless(), Joint(axis=np.array([0.0, 0.0, 1.0]))),
            TreeBody(massless(), Joint(axis=np.array([0.0, 1.0, 0.0])), parent=0, **joint_frame),
            TreeBody(point_mass_body(), Joint(axis=np.array([1.0, 0.0, 0.0])), parent=1, **joint_frame),
        ],
        np.zeros(3),
    )
    q0 = np.concatenate([[0.2, 0.3, -0.1], [0.08, -0.05, 0.03]])
    u0 = np.concatenate([[1.0, -0.7, 2.0], np.zeros(3)])
    H0 = tree.angular_momentum(0.0, q0, u0)
    _, states = integrate(tree, q0, u0, 1e-3, 3.0, every=50)
    H = np.array([tree.angular_momentum(s.t, s.q, s.v) for s in states])
    drift = np.abs(H - H0).max() / np.linalg.norm(H0)
    rates = np.array([s.v[:3] for s in states])
    print(
        f"spherical joint: H = {np.round(H0, 4)}, drift {drift:.2e}; joint rates range "
        f"{np.ptp(rates, axis=0).round(2)} rad/s"
    )
    assert drift < 1e-6
    assert np.ptp(rates, axis=0).min() > 0.1  # it tumbles: every joint rate changes


def rigid_cloud(masses, points) -> ReducedBody:
    """A rigid body of point masses (no modes)."""
    m, P = np.asarray(masses), np.asarray(points)
    return ReducedBody(
        name="cloud",
        mass=m.sum(),
        S=m @ P,
        J=np.einsum("i,ia,ib->ab", m, P, P),
        C=np.zeros((3, 0)),
        D=np.zeros((3, 3, 0)),
        E=np.zeros((3, 3, 0, 0)),
        K=np.zeros((0, 0)),
        omegas=np.zeros(0),
    )


@pytest.mark.slow
def test_rigid_spatial_double_pendulum_matches_lagrange():
    """Two rigid bodies (point clouds) on free joints: the first about z, the second about
    an axis of the first tilted 45° out of the plane (x + z), so the second swings out of
    the plane; gravity −y. Both joint angles follow the independent Lagrange model within
    1e-3 rad over 2 s (generalized-α, ρ∞ = 1, h = 1e-3 s)."""
    rng = np.random.default_rng(8)
    clouds = [(rng.uniform(0.5, 1.5, 4), rng.uniform(-0.2, 0.2, (4, 3)) + np.array([0.6, 0, 0])) for _ in range(2)]
    axes = [np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 1.0]) / math.sqrt(2)]
    attach, gravity = np.array([1.0, 0.1, 0.0]), np.array([0.0, -G, 0.0])
    tree = Tree(
        [
            TreeBody(rigid_cloud(*clouds[0]), Joint(axis=axes[0])),
            TreeBody(
                rigid_cloud(*clouds[1]),
                Joint(axis=axes[1]),
                parent=0,
                attach=attach,
                attach_displacement=np.zeros((3, 0)),
                attach_rotation=np.zeros((3, 0)),
            ),
        ],
        gravity,
    )
    q0, u0 = np.array([-1.0, 0.8]), np.array([0.5, -1.0])
    _, states = integrate(tree, q0, u0, 1e-3, 2.0, every=10)
    t = np.array([s.t for s in states])
    ref = rigid_spatial_pendulum_reference(clouds, axes, attach, gravity, q0, u0, t)
    ours = np.array([s.q for s in states]).T
    error = np.abs(ours - ref).max()
    print(
        f"rigid spatial double pendulum: max angle deviation {error:.2e} rad over 2 s; "
        f"second joint swings {np.ptp(ours[1]):.2f} rad"
    )
    assert error < 1e-3


@pytest.mark.slow
def test_pendulum_on_a_free_sprung_cart():
    """A cart (mass M at its joint, revolute locked) slides freely along x on a spring k and
    carries a point-mass pendulum (m, L) on a free hinge; gravity −y. Cart position x and
    pendulum angle ϑ from the downward vertical follow Lagrange's equations
    (M + m)ẍ + mL(ϑ̈ cos ϑ − ϑ̇² sin ϑ) + kx = 0, L ϑ̈ + ẍ cos ϑ + g sin ϑ = 0
    (scipy DOP853, rtol 1e-11) within 5e-5 (m, rad) over 3 s (ρ∞ = 1, h = 1e-3 s: the
    integrator's O(h²) phase error, 1.3e-5 measured)."""
    M, m, L, k = 2.0, 0.8, 0.6, 30.0
    locked = PrescribedAngle.from_scene(angle="0")
    tree = Tree(
        [
            TreeBody(point_mass(M, 0.0), Joint(prescribed=locked, slide=FreeSlide(stiffness=k))),
            TreeBody(
                point_mass(m, L), Joint(), parent=0, attach_displacement=np.zeros((3, 0)), attach_rotation=np.zeros(0)
            ),
        ],
        np.array([0.0, -G]),
    )
    a0, x0 = 0.7, 0.1
    hinge, slide = tree.joint_index[1], tree.slide_index[0]
    q0 = np.zeros(2)
    q0[hinge], q0[slide] = a0 - math.pi / 2, x0
    _, states = integrate(tree, q0, np.zeros(2), 1e-3, 3.0, every=10)

    def rhs(_, y):
        x, th, v, w = y
        Mm = np.array([[M + m, m * L * math.cos(th)], [math.cos(th), L]])
        f = np.array([m * L * w * w * math.sin(th) - k * x, -G * math.sin(th)])
        return [v, w, *np.linalg.solve(Mm, f)]

    t = np.array([s.t for s in states])
    ref = solve_ivp(rhs, (0, t[-1]), [x0, a0, 0.0, 0.0], t_eval=t, method="DOP853", rtol=1e-11, atol=1e-12).y
    ours_x = np.array([s.q[slide] for s in states])
    ours_th = np.array([s.q[hinge] for s in states]) + math.pi / 2
    error = max(np.abs(ours_x - ref[0]).max(), np.abs(ours_th - ref[1]).max())
    print(f"pendulum on a sprung cart: max deviation {error:.2e} (m, rad); cart range {np.ptp(ours_x):.3f} m")
    assert error < 5e-5


def damped_flexible_double_pendulum():
    """flexible_double_pendulum with a damped elbow and structural damping on both bodies."""
    tree = flexible_double_pendulum()
    n = tree.bodies[0].body.n_modes
    damping = 0.02 * np.eye(n) + 0.01
    elbow = tree.bodies[1]
    return Tree(
        [
            replace(tree.bodies[0], damping=damping),
            replace(elbow, joint=replace(elbow.joint, damping=0.4), damping=damping),
        ],
        tree.gravity,
    )


@pytest.mark.parametrize("make", [damped_flexible_double_pendulum, spatial_flexible_double_pendulum])
def test_tree_jacobian_is_the_derivative_of_the_residual(make):
    """The residual's ∂R/∂q and ∂R/∂u (multibody.tree_jacobian: the configuration and rate
    dependence of every inertia term included) equal central differences of R (step 1e-6,
    truncation ~1e-10) to 1e-6 of their largest entry, on random states of a planar tree
    (damped joint, structural damping) and a spatial one (skew axes, 3-D slopes across the
    exponential map's series switch, a free slide)."""
    tree = make()
    tree.exact_jacobian = True
    rng = np.random.default_rng(8)
    for _ in range(3):
        q, u, udot = rng.normal(size=tree.n) * 0.4, rng.normal(size=tree.n), rng.normal(size=tree.n)
        t = float(rng.uniform())
        _, _, C, K = tree.residual(t, q, u, udot)
        K_fd = central_jacobian(lambda x: tree.residual(t, x, u, udot)[0], q, 1e-6)
        C_fd = central_jacobian(lambda v: tree.residual(t, q, v, udot)[0], u, 1e-6)
        np.testing.assert_allclose(K, K_fd, rtol=0, atol=1e-6 * np.abs(K_fd).max())
        np.testing.assert_allclose(C, C_fd, rtol=0, atol=1e-6 * np.abs(C_fd).max())


@pytest.mark.parametrize("make", [damped_flexible_double_pendulum, spatial_flexible_double_pendulum])
def test_exact_tree_jacobian_gives_newton_one_correction_per_step(make):
    """With the exact Jacobian, generalized-α's Newton (rtol 1e-10) converges from its
    predictor in one correction on every step of 0.3 s of a swinging free tree (2 residual
    evaluations per step: quadratic convergence), where the inertia-only Jacobian needs more;
    both give the same motion (1e-9 of the angles)."""
    q0 = np.zeros(make().n)
    q0[:2], q0[-6:] = [0.9, -0.5], 0.04
    runs = []
    for exact in (True, False):
        tree = make()
        tree.exact_jacobian = exact
        ga = GeneralizedAlpha(0.9, 1e-3)
        s = ga.initial_state(tree, 0.0, q0, np.zeros(tree.n))
        corrections = []
        for _ in range(300):
            s = ga.step(tree, s)
            corrections.append(ga.iterations)
        runs.append((s.q[:2], max(corrections)))
    (angles, exact_corrections), (reference, approximate_corrections) = runs
    assert exact_corrections == 1 < approximate_corrections
    np.testing.assert_allclose(angles, reference, rtol=0, atol=1e-9)


def test_newton_relinearises_a_modal_tree_with_its_exact_jacobian():
    """Where Newton contracts slowly it relinearises (GeneralizedAlpha._newton): a modal tree
    gives the exact matrices (Tree.exact_linearisation), one Jacobian in place of n residual
    evaluations; along the step's affine map q̈ → (q, q̇) they equal the forward-difference
    Jacobian of the residual to 1e-6 of its largest entry (spatial tree, random state)."""
    tree = spatial_flexible_double_pendulum()
    rng = np.random.default_rng(5)
    q, u, qdd = rng.normal(size=tree.n) * 0.4, rng.normal(size=tree.n), rng.normal(size=tree.n)
    ga = GeneralizedAlpha(0.8, 1e-3)
    c = (1 - ga.alpha_f) / (1 - ga.alpha_m)
    dq, dv = ga.dt**2 * ga.beta * c, ga.dt * ga.gamma * c

    def states(a):
        return q + dq * (a - qdd), u + dv * (a - qdd)

    def iteration_matrix(M, C, K):
        return M + dv * C + dq * K

    R = tree.residual(0.2, q, u, qdd)[0]
    exact = _linearisation(tree, 0.2, states, qdd, R, np.ones(tree.n), iteration_matrix)
    differenced = _difference_jacobian(tree, 0.2, states, qdd, R, np.ones(tree.n))
    np.testing.assert_allclose(exact, differenced, rtol=0, atol=1e-6 * np.abs(differenced).max())
