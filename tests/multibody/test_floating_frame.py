"""Kane's floating-frame terms against direct point-mass kinematics (mesh-free).

A "body" of a few point masses with an arbitrary modal basis has exactly computable
invariants. Its absolute accelerations are obtained independently, by differentiating
the inertial positions r_i(t) = A(θ(t)) (X_i + Φ_i η(t)) with finite differences along
a smooth trajectory; Kane's equations, the joint loads and the kinetic energy must then
agree with the closed-form expressions of ModalBodyTerms.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexcreep.multibody.floating_frame import FrameMotion, ModalBodyTerms
from flexcreep.multibody.reduced_body import ReducedBody
from flexcreep.multibody.system import rotation_z

rng = np.random.default_rng(7)
N_POINTS, N_MODES = 5, 3
masses = rng.uniform(0.5, 2.0, N_POINTS)
X = rng.uniform(-1, 1, (N_POINTS, 3))
PHI = rng.normal(size=(N_POINTS, 3, N_MODES))  # Φ_i: (3, n) at each point
K = np.diag([10.0, 40.0, 90.0])
GRAVITY = np.array([0.3, -9.81, 0.5])


def point_mass_body(m=masses, points=X, Phi=PHI, stiffness=K, name="points") -> ReducedBody:
    """Point masses ``m`` at ``points`` (body frame) with the modal displacements ``Phi``
    (N, 3, n) and the modal stiffness ``stiffness``: its invariants exactly, as sums over the points."""
    return ReducedBody(
        name=name,
        mass=m.sum(),
        S=np.einsum("i,ia->a", m, points),
        J=np.einsum("i,ia,ib->ab", m, points, points),
        C=np.einsum("i,iak->ak", m, Phi),
        D=np.einsum("i,ia,ibk->abk", m, points, Phi),
        E=np.einsum("i,iak,ibl->abkl", m, Phi, Phi),
        K=stiffness,
        omegas=np.sqrt(np.diag(stiffness)),
    )


def theta(t):
    return 0.7 * np.sin(2.0 * t) + 0.3 * t**2


def eta(t):
    return np.array([0.1 * np.cos(3 * t), 0.05 * np.sin(5 * t), 0.02 * t**2])


def positions(t):
    A = rotation_z(theta(t))
    return np.einsum("ab,ib->ia", A, X + PHI @ eta(t))


def derivative(f, t, order, h=1e-3):
    if order == 1:
        return (f(t + h) - f(t - h)) / (2 * h)
    return (f(t + h) - 2 * f(t) + f(t - h)) / h**2


def frame_at(t) -> FrameMotion:
    z = np.array([0.0, 0.0, 1.0])
    return FrameMotion(rotation_z(theta(t)), derivative(theta, t, 1) * z, derivative(theta, t, 2) * z, np.zeros(3))


T = 0.4


def test_modal_equations_match_point_mass_kinematics():
    """Σ m_i Φ_iᵀ (Aᵀ r̈_i − g_B) + K η equals the closed-form residual (FD of r: 1e-5 rel)."""
    terms = ModalBodyTerms(point_mass_body())
    frame = frame_at(T)
    g_body = frame.rotation.T @ GRAVITY
    accel = np.einsum("ba,ib->ia", frame.rotation, derivative(positions, T, 2))  # body components
    direct = np.einsum("i,iak,ia->k", masses, PHI, accel - g_body) + K @ eta(T)
    R, *_ = terms.elastic_equation(frame, g_body, eta(T), derivative(eta, T, 1), derivative(eta, T, 2))
    np.testing.assert_allclose(R, direct, rtol=1e-5, atol=1e-5 * np.abs(direct).max())


def test_joint_loads_match_point_mass_momentum():
    """Joint force Σ m (r̈ − g) and moment Σ m w × (a − g) about the joint (FD: 1e-5 rel)."""
    terms = ModalBodyTerms(point_mass_body())
    frame = frame_at(T)
    g_body = frame.rotation.T @ GRAVITY
    accel = np.einsum("ba,ib->ia", frame.rotation, derivative(positions, T, 2)) - g_body
    w = X + PHI @ eta(T)
    force = np.einsum("i,ia->a", masses, accel)
    moment = np.einsum("i,ia->a", masses, np.cross(w, accel))
    loads = terms.joint_loads(frame, g_body, eta(T), derivative(eta, T, 1), derivative(eta, T, 2))
    np.testing.assert_allclose(loads.force, force, rtol=1e-5, atol=1e-5 * np.abs(force).max())
    np.testing.assert_allclose(loads.moment, moment, rtol=1e-5, atol=1e-5 * np.abs(moment).max())


def test_energies_match_point_masses():
    """Kinetic ½Σ m |ṙ|² (FD: 1e-6 rel), strain ½ηᵀKη and gravity −Σ m g·r (exact)."""
    terms = ModalBodyTerms(point_mass_body())
    frame = frame_at(T)
    v = derivative(positions, T, 1)
    kinetic = 0.5 * np.einsum("i,ia,ia->", masses, v, v)
    assert terms.kinetic_energy(frame, eta(T), derivative(eta, T, 1)) == pytest.approx(kinetic, rel=1e-6)
    gravity = -np.einsum("i,ia,a->", masses, positions(T), GRAVITY)
    assert terms.gravity_energy(frame, GRAVITY, eta(T)) == pytest.approx(gravity, rel=1e-12)


def test_jacobians_are_the_residual_derivatives():
    """∂R/∂η̈, ∂R/∂η̇, ∂R/∂η against central finite differences (1e-7 relative)."""
    terms = ModalBodyTerms(point_mass_body())
    frame = frame_at(T)
    g_body = frame.rotation.T @ GRAVITY
    args = [eta(T), derivative(eta, T, 1), derivative(eta, T, 2)]
    _, Mq, Cv, Kq = terms.elastic_equation(frame, g_body, *args)
    for slot, jacobian in ((2, Mq), (1, Cv), (0, Kq)):
        fd = np.zeros_like(jacobian)
        for k in range(N_MODES):
            plus, minus = [a.copy() for a in args], [a.copy() for a in args]
            plus[slot][k] += 1e-6
            minus[slot][k] -= 1e-6
            fd[:, k] = (
                terms.elastic_equation(frame, g_body, *plus)[0] - terms.elastic_equation(frame, g_body, *minus)[0]
            ) / 2e-6
        np.testing.assert_allclose(jacobian, fd, rtol=1e-7, atol=1e-7 * np.abs(jacobian).max())


def test_swinging_link_specialisation_equals_general_terms():
    """SwingingLink's precomputed unit-rate matrices give the general floating-frame residual
    and Jacobians for a revolute joint about z (1e-12 relative)."""
    from flexcreep.multibody.motion import PrescribedAngle
    from flexcreep.multibody.system import SwingingLink

    body = point_mass_body()
    link = SwingingLink(body, PrescribedAngle.from_scene(angle="0.7*sin(2*t) + 0.3*t**2"), GRAVITY)
    frame = link.frame(T)
    args = (eta(T), derivative(eta, T, 1), derivative(eta, T, 2))
    general = ModalBodyTerms(body).elastic_equation(frame, frame.rotation.T @ GRAVITY, *args)
    special = link.residual(T, *args)
    for g, s in zip(general, special):
        np.testing.assert_allclose(s, g, rtol=1e-12, atol=1e-12 * np.abs(g).max())


def test_swinging_link_diagnostics_equal_general_terms():
    """SwingingLink's planar joint loads and energies equal the general ModalBodyTerms
    formulas (which are checked against point masses above), 1e-12 relative."""
    from flexcreep.multibody.motion import PrescribedAngle
    from flexcreep.multibody.system import SwingingLink

    body = point_mass_body()
    link = SwingingLink(body, PrescribedAngle.from_scene(angle="0.7*sin(2*t) + 0.3*t**2"), GRAVITY)
    frame = link.frame(T)
    g_body = frame.rotation.T @ GRAVITY
    args = (eta(T), derivative(eta, T, 1), derivative(eta, T, 2))
    terms = ModalBodyTerms(body)
    loads = terms.joint_loads(frame, g_body, *args)
    d = link.diagnostics(T, *args)
    np.testing.assert_allclose(d.joint_force, loads.force, rtol=1e-12, atol=1e-12 * np.abs(loads.force).max())
    assert d.joint_torque == pytest.approx(loads.moment[2], rel=1e-12)
    assert d.kinetic == pytest.approx(terms.kinetic_energy(frame, args[0], args[1]), rel=1e-12)
    assert d.gravity == pytest.approx(terms.gravity_energy(frame, GRAVITY, args[0]), rel=1e-12)
    assert d.strain == pytest.approx(terms.strain_energy(args[0]), rel=1e-12)
