"""Kane's equations of one modal body in a floating frame, closed-form in its invariants.

The body frame moves with origin acceleration a_O, angular velocity ω and angular
acceleration α (all in body components). A material point sits at
w = X + u, u = Φ η, and its absolute acceleration in body components is

    a = Φ η̈ + 2 ω̃ Φ η̇ + (α̃ + ω̃ω̃) w + a_O                              (Coriolis, Euler,
                                                                       centrifugal, frame)

The partial velocities of the elastic speeds η̇_k are Φ_k (paper Eq. 63 with the modal
map of Eq. 87), so Kane's equations for the elastic coordinates read

    ∫ Φ_kᵀ (a − g) dm + (K η)_k = 0,

    M η̈ + 2 G(ω) η̇ + (K + H(α̃ + ω̃ω̃)) η = −Σ_ab (α̃ + ω̃ω̃)_ab D[b,a,:] − Cᵀ(a_O − g),

with G(Ω) = Σ_ab Ω_ab E[a,b] (the skew coupling ∫Φᵀ ω̃ Φ dm) and H the same
contraction of α̃ + ω̃ω̃. The partial angular velocity of the joint rate is its axis,
so the joint's generalized constraint force is the axis component of the moment of
the inertia and gravity forces about the joint; the reaction force is ∫(a − g) dm.
Every term costs O(n²) per step: the mesh never enters. A nodal body (its coordinates the
free nodal displacements, reduced_body.NodalCoupling) has the same terms, with E contracted
from its scalar mass matrix instead of a 4-index array, every n × n term sparse (O(nonzeros)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
import scipy.sparse

from flexcreep._typing import FloatArray
from flexcreep.multibody.body import EigenstrainLoad, ElasticEquation, InternalForce, Moments
from flexcreep.multibody.reduced_body import NodalCoupling, ReducedBody
from flexcreep.multibody.stiffening import GENERAL_STATES, coefficients


def skew(w: FloatArray) -> FloatArray:
    """w̃ with w̃ x = w × x."""
    # Python floats: ~5× faster for one 3-vector (the cast: numpy's stubs cannot know it is 1-D)
    x, y, z = cast("list[float]", np.asarray(w, dtype=float).tolist())
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


@dataclass
class FrameMotion:
    """Kinematics of a body frame, in body components."""

    rotation: FloatArray  # (3, 3) A: body -> inertial
    omega: FloatArray  # (3,) [rad/s]
    alpha: FloatArray  # (3,) [rad/s^2]
    a_origin: FloatArray  # (3,) [m/s^2]


@dataclass
class JointLoads:
    force: FloatArray  # (3,) reaction force on the body, body frame [N]
    moment: FloatArray  # (3,) reaction moment on the body about the joint, body frame [N m]


class ModalBodyTerms:
    """The modal body of the body contract (multibody.body.BodyTerms): precomputed
    contractions of a ReducedBody's invariants for fast per-step terms, and its eigenstrain
    load Φᵀ f_T (None: none)."""

    def __init__(
        self, body: ReducedBody, eigenstrain: EigenstrainLoad | None = None, internal: InternalForce | None = None
    ) -> None:
        """``internal``: a nonlinear internal force replacing K η and K (None: linear elastic)."""
        n = body.n_modes
        self.body = body
        self.eigenstrain = eigenstrain
        self.internal = internal
        self.n = n
        self.M = body.M
        self.K = body.K
        self.C = body.C
        self._Dt9 = body.D.transpose(1, 0, 2).reshape(9, n)  # D[b,a,:] at (a,b)
        self._nodal = body.E if isinstance(body.E, NodalCoupling) else None  # E as m alone
        if not isinstance(body.E, NodalCoupling):
            self._E9 = body.E.reshape(9, n * n)  # E[a,b] flattened for Σ_ab Ω_ab E[a,b]
            self._E_T = np.ascontiguousarray(body.E.transpose(0, 1, 3, 2))  # [a,b,k,l] = E[a,b,l,k]
        # K_σ of the general unit states the body was reduced with, stacked (states, n·n)
        general = [i for i, name in enumerate(GENERAL_STATES) if name in body.K_sigma]
        self._K_sigma_index = np.array(general, dtype=int)
        if self._nodal is not None:  # sparse: summed term by term
            self._K_sigma_list = [body.K_sigma[GENERAL_STATES[i]] for i in general]
        else:
            self._K_sigma = np.array([body.K_sigma[GENERAL_STATES[i]].reshape(n * n) for i in general])
        self.stiffens = bool(general)

    def contract(self, Omega: FloatArray) -> FloatArray:
        """Σ_ab Ω_ab E[a,b]  (n × n)."""
        if self._nodal is not None:
            sparse: FloatArray = self._nodal.contract(Omega)  # a nodal body's: sparse
            return sparse
        contracted: FloatArray = (Omega.reshape(9) @ self._E9).reshape(self.n, self.n)
        return contracted

    def elastic_equation(
        self,
        frame: FrameMotion,
        g_body: FloatArray,
        eta: FloatArray,
        deta: FloatArray,
        ddeta: FloatArray,
        t: float = 0.0,
    ) -> ElasticEquation:
        """Residual of the modal equations and its Jacobians (∂/∂η̈, ∂/∂η̇, ∂/∂η) at time t."""
        w_tilde = skew(frame.omega)
        Omega2 = skew(frame.alpha) + w_tilde @ w_tilde
        G2 = 2.0 * self.contract(w_tilde)
        stiff = self.K + self.contract(Omega2)
        load = Omega2.reshape(9) @ self._Dt9 + (frame.a_origin - g_body) @ self.C
        if self.internal is not None:  # f(η) and its tangent in place of K η and K
            force, tangent = self.internal(eta, t)
            inertial = self.contract(Omega2)
            residual = self.M @ ddeta + G2 @ deta + inertial @ eta + force + load
            return residual, self.M, G2, tangent + inertial
        residual = self.M @ ddeta + G2 @ deta + stiff @ eta + load
        return residual, self.M, G2, stiff

    def geometric_stiffness(
        self,
        frame: FrameMotion,
        g_body: FloatArray,
        tip_force: FloatArray | None = None,
        tip_moment: FloatArray | None = None,
    ) -> FloatArray:
        """K_G = Σ_j c_j K_σj (n × n) of the body's current stress state: the inertial body
        force −(B X + b), B = α̃ + ω̃ω̃, b = a_O − g, and the loads on its tip-face centre
        (the reactions of its children's joints, body frame, moment about the tip centre).
        Zero if the body was reduced without general unit states."""
        if not self.stiffens:
            return np.zeros((self.n, self.n))
        w_tilde = skew(frame.omega)
        zero = np.zeros(3)
        c = coefficients(
            skew(frame.alpha) + w_tilde @ w_tilde,
            frame.a_origin - g_body,
            zero if tip_force is None else tip_force,
            zero if tip_moment is None else tip_moment,
        )
        if self._nodal is not None:
            summed: FloatArray = sum(  # sparse
                (ci * K for ci, K in zip(c[self._K_sigma_index].tolist(), self._K_sigma_list)),
                scipy.sparse.csr_matrix((self.n, self.n)),
            )
            return summed
        K_G: FloatArray = (c[self._K_sigma_index] @ self._K_sigma).reshape(self.n, self.n)
        return K_G

    # -- diagnostics (not on the Newton path) ----------------------------------------------
    def deformed_moments(self, eta: FloatArray) -> Moments:
        """∫w dm, ∫w_a Φ_bk dm and ∫w⊗w dm of the deformed body (w = X + Φη)."""
        b = self.body
        E_eta = self._E_T @ eta if self._nodal is None else self._nodal.transposed_product(eta)  # Σ_l E[a,b,l,k] η_l
        first = b.S + b.C @ eta
        Wd = b.D + E_eta
        D_eta = b.D @ eta
        Jw = b.J + D_eta + D_eta.T + E_eta @ eta
        return first, Wd, Jw

    def joint_loads(
        self,
        frame: FrameMotion,
        g_body: FloatArray,
        eta: FloatArray,
        deta: FloatArray,
        ddeta: FloatArray,
        moments: Moments | None = None,
    ) -> JointLoads:
        """Force and moment the joint exerts on the body: ∫(a − g) dm and ∫ w × (a − g) dm."""
        b = self.body
        first, Wd, Jw = moments or self.deformed_moments(eta)
        w_tilde = skew(frame.omega)
        Omega2 = skew(frame.alpha) + w_tilde @ w_tilde
        rel = frame.a_origin - g_body
        force = b.C @ ddeta + 2.0 * w_tilde @ (b.C @ deta) + Omega2 @ first + b.mass * rel
        # Q_ab = ∫ w_a (a − g)_b dm
        Q = Wd @ ddeta + 2.0 * (Wd @ deta) @ w_tilde.T + Jw @ Omega2.T + np.outer(first, rel)
        moment = np.array([Q[1, 2] - Q[2, 1], Q[2, 0] - Q[0, 2], Q[0, 1] - Q[1, 0]])
        return JointLoads(force, moment)

    def kinetic_energy(
        self, frame: FrameMotion, eta: FloatArray, deta: FloatArray, moments: Moments | None = None
    ) -> float:
        """½ ∫ |ω × w + u̇|² dm (the joint origin is fixed in this slice: v_O = 0)."""
        _, Wd, Jw = moments or self.deformed_moments(eta)
        w_tilde = skew(frame.omega)
        rot = np.sum((w_tilde.T @ w_tilde) * Jw)  # Σ ω̃_ab ω̃_ac Jw[b,c]
        cross = 2.0 * np.sum(w_tilde * (Wd @ deta).T)  # 2 Σ ω̃_ab ∫ w_b (Φη̇)_a
        return float(0.5 * (rot + cross + deta @ (self.M @ deta)))

    def generalized_load(self, t: float) -> FloatArray | None:
        """Φᵀ f_T(t) of the eigenstrains (None without)."""
        return None if self.eigenstrain is None else self.eigenstrain(t)

    def strain_energy(self, eta: FloatArray, t: float = 0.0) -> float:
        """½ηᵀKη − f_T·η: with eigenstrains, ½∫(ε − ε*)ᵀD(ε − ε*) dV up to a constant."""
        energy = float(0.5 * eta @ (self.K @ eta)) if self.internal is None else self.internal.energy(eta, t)
        if self.eigenstrain is not None:
            energy -= float(self.eigenstrain(t) @ eta)
        return energy

    def gravity_energy(self, frame: FrameMotion, g_inertial: FloatArray, eta: FloatArray) -> float:
        """−g · A ∫ w dm (joint at the inertial origin)."""
        return float(-g_inertial @ (frame.rotation @ (self.body.S + self.body.C @ eta)))
