"""A flexible body on a prescribed revolute joint to ground (axis z, origin fixed).

The generalized speeds are the joint rate θ̇ (prescribed, so its Kane equation yields
the joint torque) and the elastic rates η̇ (free). The joint rotates the body frame
about the inertial z axis: A = R_z(θ), ω = α/θ̈ = θ̇ e_z, a_O = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexcreep.multibody.floating_frame import FrameMotion, ModalBodyTerms, skew
from flexcreep.multibody.motion import PrescribedAngle
from flexcreep.multibody.reduced_body import ReducedBody

_Z = np.array([0.0, 0.0, 1.0])


def rotation_z(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class Diagnostics:
    """Derived quantities at one instant (body-frame vectors)."""

    joint_force: np.ndarray
    joint_torque: float
    kinetic: float
    strain: float
    gravity: float

    @property
    def energy(self) -> float:
        return self.kinetic + self.strain + self.gravity


class SwingingLink:
    """R(t, η, η̇, η̈) = 0 for the elastic coordinates of a link on a driven joint.

    With the axis fixed, ω̃ = θ̇ Z̃ and α̃ + ω̃ω̃ = θ̈ Z̃ + θ̇² Z̃Z̃, so every
    velocity-dependent term is a precomputed unit-rate matrix times θ̇, θ̈ or θ̇²:
    the per-step work is a handful of n × n products.
    """

    def __init__(self, body: ReducedBody, motion: PrescribedAngle, gravity: np.ndarray):
        self.body = body
        self.terms = ModalBodyTerms(body)
        self.motion = motion
        self.gravity = np.zeros(3)
        self.gravity[: len(gravity)] = gravity
        self.n = body.n_modes
        Z = skew(_Z)
        ZZ = Z @ Z
        self._G = self.terms.contract(Z)  # ∫Φᵀ Z̃ Φ dm
        self._H = self.terms.contract(ZZ)
        self._load_Z = Z.reshape(9) @ self.terms._Dt9  # rigid-body load per unit θ̈
        self._load_ZZ = ZZ.reshape(9) @ self.terms._Dt9  # ... per unit θ̇²
        self._Ct = np.ascontiguousarray(body.C.T)

    def frame(self, t: float) -> FrameMotion:
        m = self.motion
        return FrameMotion(rotation_z(m.angle(t)), m.rate(t) * _Z, m.acceleration(t) * _Z, np.zeros(3))

    def gravity_body(self, theta: float) -> np.ndarray:
        c, s = math.cos(theta), math.sin(theta)
        gx, gy, gz = self.gravity
        return np.array([c * gx + s * gy, -s * gx + c * gy, gz])

    def residual(self, t, q, v, qdd):
        m = self.motion
        rate, accel = m.rate(t), m.acceleration(t)
        damping = (2.0 * rate) * self._G
        stiff = self.body.K + accel * self._G + (rate * rate) * self._H
        load = accel * self._load_Z + (rate * rate) * self._load_ZZ - self._Ct @ self.gravity_body(m.angle(t))
        R = self.terms.M @ qdd + damping @ v + stiff @ q + load
        return R, self.terms.M, damping, stiff

    def static_gravity_deflection(self, t: float) -> np.ndarray:
        """η of the static equilibrium under gravity alone at the pose θ(t): K η = Cᵀ g_body."""
        return np.linalg.solve(self.body.K, self._Ct @ self.gravity_body(self.motion.angle(t)))

    def quasi_static_deflection(self, t: float) -> np.ndarray:
        """η in equilibrium with every load at t (gravity, centrifugal, Euler) for η̇ = η̈ = 0.

        The modal equations are linear in η for a prescribed joint: R(η) = S η + R(0)."""
        zero = np.zeros(self.n)
        R0, _, _, S = self.residual(t, zero, zero, zero)
        return -np.linalg.solve(S, R0)

    def initial_deflection(self, kind: str, t: float) -> np.ndarray:
        """η(t0) for a scene's ``simulation.initial``: rest, static_gravity or quasi_static."""
        if kind == "rest":
            return np.zeros(self.n)
        if kind == "static_gravity":
            return self.static_gravity_deflection(t)
        if kind == "quasi_static":
            return self.quasi_static_deflection(t)
        raise ValueError(f"simulation.initial = {kind!r}: need rest, static_gravity or quasi_static")

    def diagnostics(self, t, q, v, qdd) -> Diagnostics:
        frame = self.frame(t)
        g_body = frame.rotation.T @ self.gravity
        terms = self.terms
        moments = terms.deformed_moments(q)
        loads = terms.joint_loads(frame, g_body, q, v, qdd, moments)
        return Diagnostics(
            joint_force=loads.force,
            joint_torque=float(loads.moment[2]),
            kinetic=terms.kinetic_energy(frame, q, v, moments),
            strain=terms.strain_energy(q),
            gravity=terms.gravity_energy(frame, self.gravity, q),
        )
