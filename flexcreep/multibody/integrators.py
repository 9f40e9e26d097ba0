"""Implicit generalized-α time integration (Chung & Hulbert 1993) with Newton iterations.

We use the form of Arnold & Brüls (2007) for second-order systems R(t, q, q̇, q̈) = 0:
the equations hold exactly at t_{n+1}, and an acceleration-like variable a carries the
α-weighting,

    (1 − α_m) a_{n+1} + α_m a_n = (1 − α_f) q̈_{n+1} + α_f q̈_n,
    q_{n+1} = q_n + h q̇_n + h² (½ − β) a_n + h² β a_{n+1},
    q̇_{n+1} = q̇_n + h (1 − γ) a_n + h γ a_{n+1},

with α_m = (2ρ∞ − 1)/(ρ∞ + 1), α_f = ρ∞/(ρ∞ + 1), γ = ½ − α_m + α_f,
β = ¼ (1 − α_m + α_f)². Second-order accurate for every ρ∞ ∈ [0, 1]; ρ∞ = 1 is the
(non-dissipative, energy-conserving for linear systems) trapezoidal rule, ρ∞ = 0
annihilates the highest frequencies in one step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


class SecondOrderSystem(Protocol):
    def residual(self, t: float, q: np.ndarray, v: np.ndarray, qdd: np.ndarray):
        """Return (R, ∂R/∂q̈, ∂R/∂q̇, ∂R/∂q)."""


class NewtonDivergence(RuntimeError):
    """A step whose Newton iterations did not converge (the caller keeps its last state)."""


@dataclass
class State:
    t: float
    q: np.ndarray
    v: np.ndarray
    qdd: np.ndarray  # physical acceleration q̈
    a: np.ndarray  # generalized-α acceleration-like variable

    def copy(self) -> "State":
        return State(self.t, self.q.copy(), self.v.copy(), self.qdd.copy(), self.a.copy())


class GeneralizedAlpha:
    def __init__(self, rho_inf: float, dt: float, rtol: float = 1e-10, max_iterations: int = 8):
        if not 0.0 <= rho_inf <= 1.0:
            raise ValueError(f"rho_inf = {rho_inf} is not allowed: need 0 <= rho_inf <= 1")
        if not dt > 0.0:
            raise ValueError(f"dt = {dt} is not allowed: need dt > 0")
        self.rho_inf = rho_inf
        self.dt = dt
        self.alpha_m = (2 * rho_inf - 1) / (rho_inf + 1)
        self.alpha_f = rho_inf / (rho_inf + 1)
        self.gamma = 0.5 - self.alpha_m + self.alpha_f
        self.beta = 0.25 * (1 - self.alpha_m + self.alpha_f) ** 2
        self.rtol = rtol
        self.max_iterations = max_iterations

    def initial_state(self, system: SecondOrderSystem, t: float, q: np.ndarray, v: np.ndarray) -> State:
        """Consistent initial acceleration: solve R(t, q, v, q̈) = 0 for q̈."""
        qdd = np.zeros_like(q)
        for _ in range(self.max_iterations):
            R, Mq, Cv, Kq = system.residual(t, q, v, qdd)
            if _converged(R, (Mq, Cv, Kq), (qdd, v, q), self.rtol):
                _check_finite(qdd, t)
                return State(t, q.copy(), v.copy(), qdd, qdd.copy())
            qdd = qdd - np.linalg.solve(Mq, R)
        raise NewtonDivergence(f"initial acceleration at t = {t:g}: Newton did not converge")

    def step(self, system: SecondOrderSystem, s: State) -> State:
        """One step from s to t + dt; raises NewtonDivergence (s is left untouched)."""
        h, am, af, beta, gamma = self.dt, self.alpha_m, self.alpha_f, self.beta, self.gamma
        t = s.t + h
        # Predicted parts (independent of q̈_{n+1}) and the sensitivities to q̈_{n+1}.
        c = (1 - af) / (1 - am)
        a_known = (af * s.qdd - am * s.a) / (1 - am)
        q_known = s.q + h * s.v + h * h * (0.5 - beta) * s.a
        v_known = s.v + h * (1 - gamma) * s.a
        qdd = s.qdd.copy()
        for _ in range(self.max_iterations):
            a = a_known + c * qdd
            q = q_known + h * h * beta * a
            v = v_known + h * gamma * a
            R, Mq, Cv, Kq = system.residual(t, q, v, qdd)
            if _converged(R, (Mq, Cv, Kq), (qdd, v, q), self.rtol):
                _check_finite(q, t)
                return State(t, q, v, qdd, a)
            correction = np.linalg.solve(Mq + (h * gamma * c) * Cv + (h * h * beta * c) * Kq, R)
            qdd = qdd - correction
            if np.linalg.norm(correction) <= 1e-12 * np.linalg.norm(qdd):
                # the residual sits at round-off (stiff or ill-scaled terms): the update is final
                a = a_known + c * qdd
                q = q_known + h * h * beta * a
                _check_finite(q, t)
                return State(t, q, v_known + h * gamma * a, qdd, a)
        raise NewtonDivergence(
            f"step to t = {t:g}: Newton did not converge in {self.max_iterations} iterations "
            f"(|R| = {np.linalg.norm(R):.3e}); reduce the time step"
        )


def _converged(R, jacobians, states, rtol) -> bool:
    """|R| small against the inertia, damping and stiffness terms it balances."""
    norm = np.linalg.norm(R)
    if not np.isfinite(norm):
        raise FloatingPointError("the residual is not finite (NaN/inf in the equations of motion)")
    scale = sum(np.linalg.norm(J @ x) for J, x in zip(jacobians, states))
    return norm <= rtol * scale or norm <= 1e-14 * np.linalg.norm(np.diag(jacobians[0]))


def _check_finite(x, t) -> None:
    if not np.all(np.isfinite(x)):
        raise FloatingPointError(f"non-finite state at t = {t:g}")
