"""A flexible body on a prescribed revolute joint to ground (axis z, origin fixed).

The generalized speeds are the joint rate θ̇ (prescribed, so its Kane equation yields
the joint torque) and the elastic rates η̇ (free). The joint rotates the body frame
about the inertial z axis: A = R_z(θ), ω = α/θ̈ = θ̇ e_z, a_O = 0.

It is the fast path of a one-body tree (multibody.tree.Tree) that is such a link: the run
pipeline builds the tree and integrates this instead where ``SwingingLink.of_tree`` finds
it fits; both give the same probes (tests/coupling/test_fast_path.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeAlias

import numpy as np
import scipy.sparse

from flexcreep._typing import ComplexArray, FloatArray, IndexArray
from flexcreep.multibody.body import EigenstrainLoad
from flexcreep.multibody.floating_frame import FrameMotion, ModalBodyTerms, skew
from flexcreep.multibody.integrators import Residual, solve_linear
from flexcreep.multibody.reduced_body import ReducedBody, dense

if TYPE_CHECKING:
    from flexcreep.multibody.tree import JointMotion, TreeBody

#: what a run's probes record at one instant: per body its joint angle, per body its joint's
#: (force on it, torque about its axis), and the energies
ProbeState: TypeAlias = tuple[list[float], list[tuple[FloatArray, float]], dict[str, float]]
#: a link's modal eigenstrain load Φᵀ f_T: an EigenstrainLoad, a constant (n,) array or a function of t
ModalLoad: TypeAlias = EigenstrainLoad | FloatArray | Callable[[float], FloatArray]

_Z = np.array([0.0, 0.0, 1.0])


def rotation_z(theta: float) -> FloatArray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class Diagnostics:
    """Derived quantities at one instant (body-frame vectors)."""

    joint_force: FloatArray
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
    velocity-dependent term is a precomputed unit-rate matrix times θ̇, θ̈ or θ̇², and so
    is the geometric stiffness of the body's unit load states (θ̈, θ̇², −g_body): the
    per-step work is a handful of n × n products.
    """

    #: R is affine in (η, η̇, η̈) at a given t (the joint is prescribed, the eigenstrain load is
    #: a function of t): GeneralizedAlpha solves each step with one correction
    affine = True

    def __init__(
        self,
        body: ReducedBody,
        motion: JointMotion,
        gravity: FloatArray,
        eigenstrain_load: ModalLoad | None = None,
    ) -> None:
        """``eigenstrain_load``: the modal load Φᵀ f_T of thermal/creep eigenstrains (Eq. 85),
        an EigenstrainLoad, a constant (n,) array or a function of t returning one; None for none."""
        self.body = body
        if eigenstrain_load is not None and not isinstance(eigenstrain_load, EigenstrainLoad):
            eigenstrain_load = EigenstrainLoad(eigenstrain_load)
        self.eigenstrain_load: EigenstrainLoad | None = eigenstrain_load
        self.terms = ModalBodyTerms(body, eigenstrain_load)
        self.modal_index: dict[int, IndexArray] = {0: np.arange(body.n_modes)}
        self.joint_index: dict[int, int] = {}
        self.slide_index: dict[int, int] = {}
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
        # Geometric stiffening: K_σ of the unit states the body was reduced with (else 0; sparse
        # for a nodal body, whose every n × n term is: its step costs O(nonzeros))
        zero = scipy.sparse.csr_matrix((self.n, self.n)) if body.nodal else np.zeros((self.n, self.n))
        Ks = body.K_sigma
        self._K_alpha = Ks.get("alpha_z", zero)
        self._K_omega2 = Ks.get("omega_z2", zero)
        self._K_accel = [Ks.get("a_" + c, zero) for c in "xyz"]  # coefficient (a_O − g)_c
        self._gravity_stiffens = any("a_" + c in Ks for c in "xyz")

    def frame(self, t: float) -> FrameMotion:
        m = self.motion
        return FrameMotion(rotation_z(m.angle(t)), m.rate(t) * _Z, m.acceleration(t) * _Z, np.zeros(3))

    def gravity_body(self, theta: float) -> FloatArray:
        c, s = math.cos(theta), math.sin(theta)
        gx, gy, gz = self.gravity
        return np.array([c * gx + s * gy, -s * gx + c * gy, gz])

    def residual(self, t: float, q: FloatArray, v: FloatArray, qdd: FloatArray) -> Residual:
        m = self.motion
        rate, accel = m.rate(t), m.acceleration(t)
        g_body = self.gravity_body(m.angle(t))
        damping = (2.0 * rate) * self._G
        stiff = self.body.K + accel * (self._G + self._K_alpha) + (rate * rate) * (self._H + self._K_omega2)
        if self._gravity_stiffens:
            stiff = stiff - sum(float(g_body[c]) * K for c, K in enumerate(self._K_accel))
        load = accel * self._load_Z + (rate * rate) * self._load_ZZ - self._Ct @ g_body
        if self.eigenstrain_load is not None:
            load = load - self.eigenstrain_force(t)
        R = self.terms.M @ qdd + damping @ v + stiff @ q + load
        return R, self.terms.M, damping, stiff

    def eigenstrain_force(self, t: float) -> FloatArray:
        """Φᵀ f_T at t (evaluated once per time: see EigenstrainLoad)."""
        assert self.eigenstrain_load is not None  # called only for a link with one
        return self.eigenstrain_load(t)

    def static_gravity_deflection(self, t: float) -> FloatArray:
        """η of the static equilibrium at the pose θ(t) under gravity and the eigenstrain
        loads, without inertia: K η = Cᵀ g_body + f_T (the link resting at its pose)."""
        rhs = self._Ct @ self.gravity_body(self.motion.angle(t))
        if self.eigenstrain_load is not None:
            rhs = rhs + self.eigenstrain_force(t)
        return solve_linear(self.body.K, rhs)

    def quasi_static_deflection(self, t: float) -> FloatArray:
        """η in equilibrium with every load at t (gravity, centrifugal, Euler) for η̇ = η̈ = 0.

        The modal equations are linear in η for a prescribed joint: R(η) = S η + R(0)."""
        zero = np.zeros(self.n)
        R0, _, _, S = self.residual(t, zero, zero, zero)
        return -solve_linear(S, R0)

    def spinning_eigenvalues(self, spin: float) -> ComplexArray:
        """Eigenvalues s of the modal equations linearised about a steady spin θ̇ = Ω (no
        gravity): M η̈ + 2Ω G η̇ + [K + Ω²(H + K_σ,Ω²)] η = 0, with H the spin softening and
        K_σ,Ω² the centrifugal stiffening (zero if the body was reduced without it).
        Returned with Im s ≥ 0, sorted by |s|: a stable mode has s = i ω; a real s > 0 is
        a divergence (the spin exceeds what the link can carry)."""
        stiff = self.body.K + spin * spin * (self._H + self._K_omega2)
        return quadratic_eigenvalues(*(dense(A) for A in (self.terms.M, 2.0 * spin * self._G, stiff)))

    def initial_deflection(self, kind: str, t: float) -> FloatArray:
        """η(t0) for a scene's ``simulation.initial``: rest, static_gravity or quasi_static."""
        if kind == "rest":
            return np.zeros(self.n)
        if kind == "static_gravity":
            return self.static_gravity_deflection(t)
        if kind == "quasi_static":
            return self.quasi_static_deflection(t)
        raise ValueError(f"simulation.initial = {kind!r}: need rest, static_gravity or quasi_static")

    def strain_energy(self, t: float, q: FloatArray) -> float:
        """½ηᵀKη − f_T·η (ModalBodyTerms.strain_energy)."""
        return self.terms.strain_energy(q, t)

    def diagnostics(self, t: float, q: FloatArray, v: FloatArray, qdd: FloatArray) -> Diagnostics:
        """Joint loads and energies from the same unit-rate matrices (no 4-index work).

        With w_⊥ the in-plane part of w = X + Φη and r = ∫(Z̃w)ᵀΦ dm = p + G η
        (p = the unit-θ̈ rigid load): τ = r·η̈ − 2θ̇ (s + Hη)·η̇ + θ̈ ∫|w_⊥|² dm − (ẑ × ∫w dm)·g,
        with s = the unit-θ̇² rigid load and ∫|w_⊥|² dm = J_xx + J_yy − 2 s·η − ηᵀHη;
        T = ½ θ̇² ∫|w_⊥|² dm + θ̇ r·η̇ + ½ η̇ᵀMη̇.  (The general ModalBodyTerms versions of
        these formulas are the reference they are tested against.)"""
        m, b = self.motion, self.body
        rate, accel = m.rate(t), m.acceleration(t)
        g_body = self.gravity_body(m.angle(t))
        first = b.S + b.C @ q  # ∫w dm
        Hq = self._H @ q
        r = self._load_Z + self._G @ q
        inertia = b.J[0, 0] + b.J[1, 1] - 2.0 * (self._load_ZZ @ q) - q @ Hq  # ∫|w_⊥|² dm
        z_first = np.array([-first[1], first[0], 0.0])  # ẑ × ∫w dm
        torque = r @ qdd - 2.0 * rate * ((self._load_ZZ + Hq) @ v) + accel * inertia - z_first @ g_body
        Cv = b.C @ v
        force = (
            b.C @ qdd
            + 2.0 * rate * np.array([-Cv[1], Cv[0], 0.0])
            + accel * z_first
            - rate * rate * np.array([first[0], first[1], 0.0])
            - b.mass * g_body
        )
        return Diagnostics(
            joint_force=force,
            joint_torque=float(torque),
            kinetic=float(0.5 * rate * rate * inertia + rate * (r @ v) + 0.5 * (v @ (self.terms.M @ v))),
            strain=self.strain_energy(t, q),
            gravity=float(-(g_body @ first)),
        )

    # -- the fast path of a one-body tree ---------------------------------------------------------
    @classmethod
    def of_tree(cls, bodies: list[TreeBody], gravity: FloatArray) -> SwingingLink | None:
        """This link for a tree of TreeBody ``bodies`` that is one, else None: a single body on a prescribed joint
        about +z to ground, without a slide, damping, applied loads or an internal force. It then
        integrates the same equations as the tree (tests/coupling/test_fast_path.py: probes equal to 1e-12
        of their peaks), several times faster (benchmarks/core.py), and offers the tree's run
        interface (frames, probe_state, initial_coordinates) with the same layout of q (the
        modal coordinates)."""
        if len(bodies) != 1:
            return None
        b = bodies[0]
        joint = b.joint
        general = set(b.body.K_sigma) - {"alpha_z", "omega_z2", "a_x", "a_y", "a_z"}
        if (
            joint.free
            or joint.slide is not None
            or not np.array_equal(joint.axis, _Z)
            or np.any(b.attach)
            or general
            or b.damping is not None
            or b.loads
            or b.internal is not None
        ):
            return None
        assert joint.prescribed is not None  # not free
        return cls(b.body, joint.prescribed, gravity, b.eigenstrain)

    def frames(self, t: float, q: FloatArray, u: FloatArray) -> list[tuple[float, FloatArray, FloatArray]]:
        return [(self.motion.angle(t), rotation_z(self.motion.angle(t)), np.zeros(3))]

    def probe_state(self, t: float, q: FloatArray, u: FloatArray, udot: FloatArray) -> ProbeState:
        """As Tree.probe_state: the joint angle, the joint's force and torque, energies."""
        d = self.diagnostics(t, q, u, udot)
        energies = {"kinetic": d.kinetic, "strain": d.strain, "gravity": d.gravity, "springs": 0.0}
        return [self.motion.angle(t)], [(d.joint_force, d.joint_torque)], energies

    def initial_coordinates(self, kind: str, t: float, q: FloatArray, u: FloatArray) -> FloatArray:
        return self.initial_deflection(kind, t)


# Importing numba and loading the cached kernels costs about 0.6 s CPU at a run's start; the
# kernel saves about 0.1 ms per step (benchmarks/core.py, section 4), so it pays from about
# 6000 steps: "auto" compiles runs of at least this many steps.
AUTO_COMPILED_STEPS = 5000


def link_class(kernel: str, steps: int) -> type[SwingingLink]:
    """The class of the fast path for a scene's ``simulation.kernel`` and a run of ``steps``
    steps: with "compiled" (or "auto" and at least AUTO_COMPILED_STEPS steps), the link whose
    step is a numba kernel (multibody.compiled.CompiledLink) where numba is installed, else
    SwingingLink. Imported here, on demand: numba's import takes a few tenths of a second."""
    if kernel == "compiled" or (kernel == "auto" and steps >= AUTO_COMPILED_STEPS):
        try:
            from flexcreep.multibody.compiled import CompiledLink
        except ImportError:  # numba is not installed
            return SwingingLink
        return CompiledLink
    return SwingingLink


def quadratic_eigenvalues(M: FloatArray, C: FloatArray, K: FloatArray) -> ComplexArray:
    """Eigenvalues s of M ÿ + C ẏ + K y = 0 with Im s ≥ 0 (one of each conjugate pair, and
    the real ones ≥ 0, the divergences), sorted by |s|."""
    n = len(M)
    Minv = np.linalg.inv(M)
    s: ComplexArray = np.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]]))
    s = s[(s.imag > 0) | ((np.abs(s.imag) <= 1e-9 * np.abs(s)) & (s.real >= 0))]
    return s[np.argsort(np.abs(s))]
