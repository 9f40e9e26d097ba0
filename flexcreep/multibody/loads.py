"""Structural damping and applied loads of a modal body: the paper's [C_s] (Eq. 78) and the
generalized forces of surface tractions, surface moments and body forces (Eqs. 80–83).

A load acts at a ``LoadSite`` of a body: a reference point X_P (body frame) and the maps Φ_P,
Ψ_P (3, n) of the modal coordinates to the displacement and the small rotation there. The
site moves with the body, X_P + Φ_P η, and turns at ω + Ψ_P η̇, so a force f and moment m
there have the power f·(v_O + ω × (X_P + Φ_P η) + Φ_P η̇) + m·(ω + Ψ_P η̇): on the body's
(a_O, α, η̈) rows the generalized force is (f, (X_P + Φ_P η) × f + m, Φ_Pᵀ f + Ψ_Pᵀ m).
A uniform traction t on a facet set acts as its resultant A t at the facet centroid with the
facet means of Φ and ½ curl Φ (exact: ∫Φᵀ t dA = A Φ̄ᵀ t), a uniform surface moment density
likewise, and a uniform body force b as the resultant V b at the body's centroid with its
volume means. Pure numpy: the fem layer computes the sites once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from flexcreep._typing import FloatArray
from flexcreep.multibody.reduced_body import ReducedBody, dense


@dataclass
class LoadSite:
    """Where a load acts: ``point`` X_P (3,), ``displacement`` Φ_P and ``rotation`` Ψ_P (3, n)
    (body frame; for a facet set or the whole body: the centroid and the mean maps)."""

    point: FloatArray
    displacement: FloatArray
    rotation: FloatArray


@dataclass
class AppliedLoad:
    """A resultant force [N] and moment [N m] at ``site``, functions of t returning 3
    components (or None; on a facet set or the whole body they stand for the uniform traction
    or body force with these resultants). ``inertial``: components in the inertial frame (a
    dead load), else in the body frame (it turns with the body)."""

    site: LoadSite
    force: Callable[[float], ArrayLike] | None = None
    moment: Callable[[float], ArrayLike] | None = None
    inertial: bool = False
    name: str = "load"

    def resultants(self, t: float, rotation: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Force and moment at t in the body frame [N, N m] (``rotation``: body -> inertial)."""
        f = np.zeros(3) if self.force is None else np.asarray(self.force(t), dtype=float)
        m = np.zeros(3) if self.moment is None else np.asarray(self.moment(t), dtype=float)
        if self.inertial:
            f, m = rotation.T @ f, rotation.T @ m
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(m))):
            raise FloatingPointError(
                f"{self.name}: the applied force {f.tolist()} or moment {m.tolist()} at t = {t:g} s is not finite"
            )
        return f, m


@dataclass
class LoadState:
    """A load at one instant, inertial: force f, moment m, the site's position r_P, the body
    rotation A and the site's small rotation Ψ_P η (body frame)."""

    force: FloatArray
    moment: FloatArray
    position: FloatArray
    rotation: FloatArray
    turn: FloatArray


def load_work(before: list[LoadState], after: list[LoadState]) -> float:
    """The work of loads over a step [J], second order: ½(f₀ + f₁)·(r₁ − r₀) (the force's
    power f·ṙ_P exactly integrated along the site's path but for f) plus ½(m₀ + m₁)·Δφ, Δφ the
    rotation vector of A₁A₀ᵀ and ½(A₀ + A₁) Δ(Ψ_P η) of the site's turn (its rate ω + Ψ_P η̇)."""
    work = 0.0
    for a, b in zip(before, after):
        work += float(0.5 * (a.force + b.force) @ (b.position - a.position))
        turn = rotation_vector(b.rotation @ a.rotation.T) + 0.5 * (a.rotation + b.rotation) @ (b.turn - a.turn)
        work += float(0.5 * (a.moment + b.moment) @ turn)
    return work


def rotation_vector(R: FloatArray) -> FloatArray:
    """φ with R = exp(φ̃) for a rotation by less than π (the log map)."""
    axis = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])  # sin φ · unit axis
    sine = np.linalg.norm(axis)
    angle = np.arctan2(sine, 0.5 * (np.trace(R) - 1.0))
    phi: FloatArray = axis * (angle / sine if sine > 1e-12 else 1.0 + angle * angle / 6.0)
    return phi


def modal_damping(body: ReducedBody, ratios: ArrayLike) -> FloatArray:
    """C_d = M V diag(2 ζ_k ω_k) Vᵀ M of damping ratios ζ_k: V the M-normalised eigenvectors of
    the reduced (K, M) with frequencies ω_k ascending, so each reduced mode decays at its ratio.
    ``ratios``: ζ_1, ζ_2, ... from the lowest mode on; modes beyond the list (e.g. those the
    correction vectors add) take its last entry."""
    zeta: FloatArray = np.asarray(ratios, dtype=float).ravel()
    n = body.n_modes
    if not 1 <= zeta.size <= n or not np.all(np.isfinite(zeta)) or np.any(zeta < 0):
        raise ValueError(
            f"body {body.name!r}: damping ratios {zeta.tolist()} are not allowed: need 1 to "
            f"{n} finite ratios ≥ 0 (one per mode from the lowest)"
        )
    zeta = np.concatenate([zeta, np.full(n - zeta.size, zeta[-1])])
    M = dense(body.M)  # a nodal body's sparse M and K: its ratio damping is a dense matrix
    L = np.linalg.cholesky(M)
    lam, W = np.linalg.eigh(np.linalg.solve(L, np.linalg.solve(L, dense(body.K)).T))  # L⁻¹ K L⁻ᵀ
    V = np.linalg.solve(L.T, W)  # Vᵀ M V = I
    omega = np.sqrt(np.maximum(lam, 0.0))
    MV = M @ V
    C: FloatArray = MV @ np.diag(2.0 * zeta * omega) @ MV.T
    return C


def rayleigh_damping(body: ReducedBody, alpha: float, beta: float) -> FloatArray:
    """C_d = α M + β K on the modal coordinates [α: 1/s, β: s]: mode k decays at the ratio
    ζ_k = α/(2ω_k) + β ω_k/2."""
    if not (np.isfinite(alpha) and np.isfinite(beta) and alpha >= 0 and beta >= 0):
        raise ValueError(
            f"body {body.name!r}: Rayleigh coefficients [{alpha}, {beta}] are not allowed: need finite α ≥ 0 and β ≥ 0"
        )
    C: FloatArray = alpha * body.M + beta * body.K  # sparse for a nodal body
    return C
