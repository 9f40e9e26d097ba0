"""Geometrically nonlinear nodal bodies (``kinematics = "large"``; the seed paper's Eqs. 47–51).

A nodal body (fem.nodal_body) whose internal force is that of finite displacements in its
floating frame, total-Lagrangian: with the deformation gradient F = I + ∇u (∇ on the
undeformed body), the Green–Lagrange strain

    E = ½(FᵀF − I) = ½(∇u + ∇uᵀ + ∇uᵀ∇u)

and the St Venant–Kirchhoff law S = D : E (S the second Piola–Kirchhoff stress, D the body's
linear elastic law: FlexibleBody.stress_of_strain, so isotropic, orthotropic, laminated and
graded materials alike; in 2-D the plane law of its stress state, thickness change ignored),
the stored energy is Π(u) = ∫ ½ S : E dV over the undeformed body. UFL differentiates it:

    f(u) = ∂Π/∂u = ∫ (B + B_L(u))ᵀ S dV                    (Eqs. 47–48)
    K_T(u) = ∂f/∂u = K + K_L(u) + K_σ(S(u))              (Eqs. 49–51)

(K the linear stiffness, K_L the initial-displacement matrix, K_σ the stress stiffness of the
current S), assembled on the free dofs. In the floating frame the inertia of a nodal body is
already exact for any displacement (its coordinates are nodal positions), so with this force
the body's equations are those of finite deformation: the stiffening of a spinning or
tensioned link comes out of K_T, with no K_σ state of unit loads.

``equilibrium_path`` follows the static equilibrium f(η) = λ F of a dead load by Newton on K_T
along a ramp of load factors, halving a step that fails and ending with
fem.nodal.LimitLoadReached when it cannot go on: a non-converged state is never returned.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from flexcreep.fem import _compat
from flexcreep.fem.nodal import LoadStep, NewtonFailure, follow_load_path
from flexcreep.multibody.integrators import solve_linear

if TYPE_CHECKING:
    from flexcreep.fem.body import FlexibleBody

KINEMATICS = ("small", "large")


def green_lagrange(u):
    """E = ½(FᵀF − I) = ½(∇u + ∇uᵀ + ∇uᵀ∇u), F = I + ∇u: the total-Lagrangian strain of a
    displacement (UFL), in the second form: FᵀF − I would cancel the identity in round-off."""
    H = ufl.grad(u)
    return 0.5 * (H + H.T + H.T * H)


class GreenLagrangeForce:
    """The internal force f(η) and tangent K_T(η) of a nodal body at finite displacement
    (module docstring): the multibody.body.InternalForce of ``kinematics = "large"``. The body
    must keep its nodal coordinates (FlexibleBody.keep_nodal_coordinates). Elastic: no state
    to commit; every call is collective (assembly and an allreduce on every rank)."""

    def __init__(self, body: FlexibleBody):
        if body.nodal is None:
            raise ValueError(f"body {body.name!r}: large deformation needs nodal coordinates (coordinates = 'nodal')")
        self.body, self.coordinates = body, body.nodal
        self.u = fem.Function(body.V)
        strain = green_lagrange(self.u)
        energy = body.depth * 0.5 * ufl.inner(body.stress_of_strain(strain), strain) * body.dx_elastic
        force = ufl.derivative(energy, self.u, ufl.TestFunction(body.V))
        self._energy = fem.form(energy)
        self._force = fem.form(force)
        self._tangent = fem.form(ufl.derivative(force, self.u, ufl.TrialFunction(body.V)))
        self._K = fem.petsc.create_matrix(self._tangent)  # reassembled at every call

    def _write(self, eta: np.ndarray) -> None:
        if not np.all(np.isfinite(eta)):
            raise FloatingPointError(f"body {self.body.name!r}: the nodal displacement is not finite")
        self.coordinates.write(eta, self.u)

    def force(self, eta: np.ndarray) -> np.ndarray:
        """f(η) = ∫(B + B_L)ᵀS dV on the free dofs, (n,) on every rank."""
        self._write(eta)
        b = fem.petsc.assemble_vector(self._force)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        out = self.coordinates.vector(b)
        b.destroy()
        return out

    def __call__(self, eta: np.ndarray, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(f(η), K_T(η)) on the free dofs (an elastic body's do not depend on the time t)."""
        f = self.force(eta)  # writes u
        _compat.reassemble_matrix(self._K, self._tangent, [], diagonal=0.0)
        K = self.coordinates.matrix(self._K)
        return f, 0.5 * (K + K.T)

    def energy(self, eta: np.ndarray, t: float = 0.0) -> float:
        """Π(η) = ∫ ½ S : E dV [J]."""
        self._write(eta)
        return self.body._scalar(self._energy)

    def commit(self, eta: np.ndarray, t: float = 0.0) -> None:
        """Nothing to commit: the force is a function of η alone."""


def large_deformation_force(kinematics: str, body: FlexibleBody) -> GreenLagrangeForce | None:
    """The internal force of a body of the given ``kinematics`` (None: small, its K η)."""
    if kinematics not in KINEMATICS:
        raise ValueError(f"kinematics = {kinematics!r} is not allowed: need one of {KINEMATICS}")
    return GreenLagrangeForce(body) if kinematics == "large" else None


def equilibrium_path(
    force: GreenLagrangeForce,
    load: np.ndarray,
    factors,
    min_step: float,
    rtol: float = 1e-9,
    max_iterations: int = 25,
) -> tuple[np.ndarray, list[LoadStep]]:
    """Static equilibrium f(η) = λ ``load`` (a dead generalized load, (n,)) through the
    increasing load factors ``factors`` from η = 0, by Newton on K_T: each factor in one step
    if Newton converges (|R| ≤ rtol λ|load|, or a correction below 1e-12 |η|: the round-off
    floor of the axial forces of a slender body), else by halved steps (doubled again after each
    success). A step below ``min_step`` that fails ends the path with LimitLoadReached (its
    ``factor``: the last converged one). Returns (η at the last factor, the converged steps)."""
    eta = np.zeros_like(load, dtype=float)

    def attempt(lam: float, trial: float) -> tuple[int, list[float]]:
        nonlocal eta
        eta, iterations, residuals = _newton(force, trial * load, eta, rtol, max_iterations)
        return iterations, residuals

    stop = f"body {force.body.name!r}: large-deformation equilibrium not found beyond load factor"
    steps = follow_load_path(factors, min_step, attempt, stop)  # moves eta along
    return eta, steps


def _newton(force, external, eta, rtol, max_iterations):
    """Newton on f(η) = external from ``eta``: (η, iterations, |R_k|/|external|)."""
    scale = max(float(np.linalg.norm(external)), 1e-300)
    eta, residuals = eta.copy(), []
    for iteration in range(max_iterations):
        f, K = force(eta)
        R = f - external
        residuals.append(float(np.linalg.norm(R)) / scale)
        if not np.isfinite(residuals[-1]):
            raise FloatingPointError("the residual is not finite")
        if residuals[-1] <= rtol:
            return eta, iteration, residuals
        try:
            correction = solve_linear(K, R)
        except (np.linalg.LinAlgError, RuntimeError) as err:  # a singular tangent (LAPACK, SuperLU): the step fails
            raise NewtonFailure(str(err)) from err
        eta = eta - correction
        if np.linalg.norm(correction) <= 1e-12 * np.linalg.norm(eta):
            # |R| sits at the round-off floor of internal forces far larger than their resultant
            return eta, iteration + 1, residuals
    raise NewtonFailure(
        f"Newton did not converge in {max_iterations} iterations (|R|/|F| = {residuals[-1]:.3e}, tolerance {rtol:.1e})"
    )
