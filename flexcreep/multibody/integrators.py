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

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, TypeAlias

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from flexcreep._typing import FloatArray

#: (R, ∂R/∂q̈, ∂R/∂q̇, ∂R/∂q) of a second-order system
Residual: TypeAlias = tuple[FloatArray, FloatArray, FloatArray, FloatArray]
#: q̈ -> (q, q̇) of one solve: affine in q̈
States: TypeAlias = Callable[[FloatArray], tuple[FloatArray, FloatArray]]
#: (∂R/∂q̈, ∂R/∂q̇, ∂R/∂q) -> the matrix of a Newton correction
IterationMatrix: TypeAlias = Callable[[FloatArray, FloatArray, FloatArray], FloatArray]
#: a Jacobian: dense, or sparse (scipy.sparse) where the system has nodal bodies
Matrix: TypeAlias = FloatArray | scipy.sparse.spmatrix


class LinearSolver(Protocol):
    """A⁻¹ b for the Newton corrections: solve_linear (serial reference), or a distributed
    PETSc KSP solve (fem.dynamics_solver.KSPSolver). A failed solve raises NewtonDivergence
    naming its reason: the step is then refused and the caller keeps its last state."""

    def __call__(self, A: Matrix, b: FloatArray) -> FloatArray: ...


class SecondOrderSystem(Protocol):
    def residual(self, t: float, q: FloatArray, v: FloatArray, qdd: FloatArray) -> Residual:
        """Return (R, ∂R/∂q̈, ∂R/∂q̇, ∂R/∂q)."""


class NewtonDivergence(RuntimeError):
    """A step whose Newton iterations did not converge (the caller keeps its last state)."""


@dataclass
class State:
    t: float
    q: FloatArray
    v: FloatArray
    qdd: FloatArray  # physical acceleration q̈
    a: FloatArray  # generalized-α acceleration-like variable

    def copy(self) -> State:
        return State(self.t, self.q.copy(), self.v.copy(), self.qdd.copy(), self.a.copy())


class GeneralizedAlpha:
    def __init__(
        self,
        rho_inf: float,
        dt: float,
        rtol: float = 1e-10,
        max_iterations: int = 25,
        linear_solver: LinearSolver | None = None,
    ):
        """``linear_solver``: how a Newton correction is solved (default solve_linear)."""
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
        self.iterations = 0  # Newton corrections of the last solve
        self.solve: LinearSolver = solve_linear if linear_solver is None else linear_solver

    def initial_state(self, system: SecondOrderSystem, t: float, q: FloatArray, v: FloatArray) -> State:
        """Consistent initial acceleration: solve R(t, q, v, q̈) = 0 for q̈."""
        qdd = self._solver(system)(system, t, lambda qdd: (q, v), lambda Mq, Cv, Kq: Mq, np.zeros_like(q))
        return State(t, q.copy(), v.copy(), qdd, qdd.copy())

    def step(self, system: SecondOrderSystem, s: State) -> State:
        """One step from s to t + dt; raises NewtonDivergence (s is left untouched). A system
        with a compiled step of its own (multibody.compiled.CompiledLink) takes that."""
        compiled = getattr(system, "compiled_step", None)
        if compiled is not None:
            stepped: State = compiled(self, s)
            return stepped
        h, am, af, beta, gamma = self.dt, self.alpha_m, self.alpha_f, self.beta, self.gamma
        # Known parts of a, q, q̇ at t + h, and their sensitivities to q̈_{n+1}.
        c = (1 - af) / (1 - am)
        a_known = (af * s.qdd - am * s.a) / (1 - am)
        q_known = s.q + h * s.v + h * h * (0.5 - beta) * s.a
        v_known = s.v + h * (1 - gamma) * s.a
        dq, dv = h * h * beta * c, h * gamma * c

        def states(qdd: FloatArray) -> tuple[FloatArray, FloatArray]:
            a = a_known + c * qdd
            return q_known + (h * h * beta) * a, v_known + (h * gamma) * a

        qdd = self._solver(system)(system, s.t + h, states, lambda Mq, Cv, Kq: Mq + dv * Cv + dq * Kq, s.qdd)
        q, v = states(qdd)
        return State(s.t + h, q, v, qdd, a_known + c * qdd)

    def _solver(self, system: SecondOrderSystem) -> Callable[..., FloatArray]:
        """How R = 0 is solved for ``system``: one correction where its residual is affine in q̈
        (``system.affine``), else Newton."""
        return self._solve_affine if getattr(system, "affine", False) else self._newton

    def _newton(
        self,
        system: SecondOrderSystem,
        t: float,
        states: States,
        iteration_matrix: IterationMatrix,
        qdd: FloatArray,
    ) -> FloatArray:
        """Solve R(t, q(q̈), q̇(q̈), q̈) = 0 for q̈ (q, q̇ affine in q̈, given by ``states``).

        Converged when |R| ≤ rtol × (|R₀| + |M q̈| + |C q̇| + |K q|) at the first iterate (or
        the round-off floor of those products, where it is larger: see _roundoff), or when a
        correction no longer changes q̈ (the residual is at round-off).

        A system's Jacobian may be approximate (a tree with nodal bodies, K_σ or applied
        loads omits how its inertia terms vary with the configuration and the rates), which
        on hard steps (a free joint started against a spring, many modes) can slow Newton
        down or make it diverge. When an iteration reduces |R| by less than
        ``CONTRACTION`` (or increases it), Newton goes on from the best iterate with the
        exact Jacobian there (``system.exact_linearisation``, a modal tree's) or else the
        finite-difference one of the whole residual (n more residual evaluations), and
        halves its steps while |R| still grows along it: quadratic convergence wherever the
        equations are smooth, at no cost on the steps that do not need it."""
        tolerance: float | None = None
        exact: FloatArray | None = None
        exact_at: FloatArray | None = None
        R_best, delta = qdd, np.zeros_like(qdd)  # both set by the first iterate, which is always the best
        best_norm, best, step = math.inf, qdd.copy(), 1.0
        for iteration in range(self.max_iterations):
            q, v = states(qdd)
            R, Mq, Cv, Kq = system.residual(t, q, v, qdd)
            norm = math.sqrt(R @ R)
            if tolerance is None:
                if not math.isfinite(norm):
                    raise FloatingPointError(f"t = {t:g}: the residual is not finite (NaN/inf in the equations)")
                tolerance = self.rtol * (norm + _norm(Mq @ qdd) + _norm(Cv @ v) + _norm(Kq @ q))
                tolerance = max(tolerance, _roundoff(Mq, qdd) + _roundoff(Cv, v) + _roundoff(Kq, q)) + 1e-300
            if norm <= tolerance:
                self.iterations = iteration
                return qdd
            accepted = norm < best_norm
            if accepted:
                slow = norm > CONTRACTION * best_norm
                best_norm, best, R_best, step = norm, qdd, R, 1.0
                if slow:  # (re)linearise here
                    exact, exact_at = _linearisation(system, t, states, qdd, R, delta, iteration_matrix), qdd
                delta = self.solve(exact if exact is not None else iteration_matrix(Mq, Cv, Kq), R)
            elif exact_at is not best:  # |R| grew: back to the best iterate, linearised there
                exact, exact_at = _linearisation(system, t, states, best, R_best, delta, iteration_matrix), best
                delta = self.solve(exact, R_best)
            else:  # |R| grew even along the exact Newton direction: backtrack
                step *= 0.5
            qdd = best - step * delta
            if _norm(step * delta) <= 1e-13 * _norm(qdd):
                if accepted:
                    self.iterations = iteration + 1
                    return qdd  # the correction no longer changes q̈: |R| is at round-off
                break  # backtracked to nothing: no decrease possible
        raise NewtonDivergence(
            f"step to t = {t:g}: Newton did not converge in {self.max_iterations} iterations "
            f"(|R| = {best_norm:.3e} > {tolerance:.3e}); reduce the time step"
        )

    def _solve_affine(
        self,
        system: SecondOrderSystem,
        t: float,
        states: States,
        iteration_matrix: IterationMatrix,
        qdd: FloatArray,
    ) -> FloatArray:
        """R = 0 for a system whose residual is affine in q̈ along the step (``system.affine``:
        its M, C, K depend on t alone, as a link on a prescribed joint): R(q̈) = R₀ + A (q̈ − q̈₀)
        with A the exact iteration matrix, so one correction solves it, to round-off. It is
        Newton's first iterate, where Newton would stop after evaluating R there once more."""
        q, v = states(qdd)
        R, Mq, Cv, Kq = system.residual(t, q, v, qdd)
        if not math.isfinite(R @ R):
            raise FloatingPointError(f"t = {t:g}: the residual is not finite (NaN/inf in the equations)")
        self.iterations = 1
        return qdd - self.solve(iteration_matrix(Mq, Cv, Kq), R)


#: an iteration must shrink |R| at least this much, or Newton switches to the exact Jacobian
CONTRACTION = 0.25


def solve_linear(A: Matrix, b: FloatArray) -> FloatArray:
    """A⁻¹ b: by dense LU for a dense A (modal systems: tens of unknowns), by SuperLU for a
    sparse one (a system with nodal bodies: their mesh-pattern blocks and the few dense rows
    and columns of the rigid coordinates, which its fill-reducing ordering takes last, so the
    factorisation is a Schur complement on them). A singular matrix raises (LinAlgError or
    SuperLU's RuntimeError), never a NaN solution."""
    if scipy.sparse.issparse(A):
        solution: FloatArray = scipy.sparse.linalg.splu(scipy.sparse.csc_matrix(A)).solve(b)
        return solution
    return np.linalg.solve(A, b)  # type: ignore[return-value, unused-ignore]


def _linearisation(
    system: SecondOrderSystem,
    t: float,
    states: States,
    qdd: FloatArray,
    R: FloatArray,
    correction: FloatArray,
    iteration_matrix: IterationMatrix,
) -> FloatArray:
    """dR/dq̈ along the step's affine map at q̈: from the system's exact linearisation where
    it has one (a modal tree: Tree.exact_linearisation), else by finite differences."""
    exact = getattr(system, "exact_linearisation", None)
    if exact is not None:
        q, v = states(qdd)
        matrices = exact(t, q, v, qdd)
        if matrices is not None:
            return iteration_matrix(*matrices)
    return _difference_jacobian(system, t, states, qdd, R, correction)


def _difference_jacobian(
    system: SecondOrderSystem, t: float, states: States, qdd: FloatArray, R: FloatArray, correction: FloatArray
) -> FloatArray:
    """dR/dq̈ along the step's affine map (q, q̇)(q̈), by forward differences; the
    increments scale with q̈ and with the last Newton correction (the size of the change
    that matters here), so that entries near zero are differenced too."""
    n = qdd.size
    J = np.empty((n, n))
    floor = max(np.max(np.abs(correction)), 1e-3 * np.max(np.abs(qdd)), 1e-300)
    h = 1.5e-8 * np.maximum(np.abs(qdd), floor)
    for i in range(n):
        probe = qdd.copy()
        probe[i] += h[i]
        q, v = states(probe)
        J[:, i] = (system.residual(t, q, v, probe)[0] - R) / h[i]
    return J


def _roundoff(A: FloatArray, x: FloatArray) -> float:
    """16 ε |(|A| |x|)|: the round-off floor of the product A x. It exceeds rtol |A x| where A x
    cancels much (a nodal body's stiffness times a smooth displacement: ‖|K||q|‖ ≫ ‖K q‖),
    and is far below it for modal systems (their K is diagonal)."""
    return float(16.0 * np.finfo(float).eps) * _norm(abs(A) @ np.abs(x))


def _norm(x: FloatArray) -> float:
    return math.sqrt(x @ x)


def _check_finite(x: FloatArray, t: float) -> None:
    if not np.all(np.isfinite(x)):
        raise FloatingPointError(f"non-finite state at t = {t:g}")
