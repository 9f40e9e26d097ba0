"""Quasi-static equilibrium of a whole finite-element body with a point-wise material.

For phases where the modal basis is not the right description — a link creeping for
weeks, whose creep strain field is whatever its stresses make it, or a body whose plastic
zone localises — the body is solved on its full nodal coordinates: stresses and tangents
come from a mesh-free constitutive update at the quadrature points (the same points and
order as the quadrature bridge), the internal force ∫ Bᵀσ dV and the tangent
∫ Bᵀ D_alg B dV are assembled by UFL, and PETSc's SNES (Newton with a line search) iterates
on the displacement with the joint clamped (or other Dirichlet conditions), each correction a
KSP solve: a direct LU (MUMPS) by default, GMRES with algebraic multigrid for large 3-D bodies.
With the consistent tangent of the point update, Newton converges quadratically. Under MPI
everything is distributed: each rank updates the points of the cells it owns (the material
state holds only those), and the residual, the tangent and the solve are PETSc's parallel
objects.

The body is anything with ``name, comm, mesh, dim, V, depth, bcs``: a link
(:class:`flexcreep.fem.body.FlexibleBody`) or a specimen (:class:`flexcreep.fem.solid.Solid`).

``NodalStatics.solve`` finds equilibrium under one load from the committed material state;
``NodalStatics.load_path`` drives a material on the constitutive protocol
(update / commit / revert) through proportional load levels: the state is committed only
when a step converges, a step that fails is reverted and halved, and when the step falls
below a stated minimum the path ends with :class:`LimitLoadReached` — the limit load of a
perfectly plastic body (or the load beyond which Newton cannot follow), never a silent
divergence. A failed point update fails every rank at once (``on_every_rank``) inside SNES's
residual callback, which then returns a NaN residual so that SNES stops, and its exception is
raised when SNES has returned (petsc4py 3.18 cannot flag a domain error from the callback);
a Newton that does not converge names SNES's reason.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from flexcreep.fem import _compat
from flexcreep.fem.quadrature import QuadratureBridge, voigt_strain
from flexcreep.materials.damage import CreepRupture


class NewtonFailure(RuntimeError):
    """Quasi-static Newton iterations did not converge (the caller keeps its last state)."""


class LimitLoadReached(NewtonFailure):
    """A load path stopped: the step beyond ``factor`` (the last converged load factor) failed
    even when cut to the minimum step. ``steps``: the converged :class:`LoadStep` records."""

    def __init__(self, message: str, factor: float, steps: list):
        super().__init__(message)
        self.factor = factor
        self.steps = steps


@dataclass
class LoadStep:
    """A converged step of a load path: its load factor, Newton iterations and residual
    history |R_k| / |f_ext| (one entry per iteration, the last one converged)."""

    factor: float
    iterations: int
    residuals: list[float]


def follow_load_path(factors, min_step: float, attempt, stop: str, record=None) -> list[LoadStep]:
    """The step control of a proportional load path through the increasing load factors
    ``factors`` from λ = 0: each factor in one step if ``attempt(λ0, λ1)`` (a solve from the
    state at λ0 to λ1, returning its Newton iterations and |R_k| / |f_ext|) succeeds, else by
    halved steps (doubled again after each success); ``record(step)`` after each converged
    step. An attempt that fails raises NewtonFailure or FloatingPointError, leaving the state
    at λ0; one below ``min_step`` ends the path with LimitLoadReached, its message
    ``stop`` followed by λ0 (the last converged factor). Returns the converged steps."""
    factors = [float(f) for f in factors]
    if not factors or factors[0] <= 0 or any(b <= a for a, b in itertools.pairwise(factors)):
        raise ValueError(f"factors = {factors!r} is not allowed: need increasing load factors > 0")
    if not min_step > 0:
        raise ValueError(f"min_step = {min_step!r} is not allowed: need a load-factor step > 0")
    steps: list[LoadStep] = []
    lam, step = 0.0, factors[0]
    for target in factors:
        while lam < target:
            trial = min(lam + step, target)
            try:
                iterations, residuals = attempt(lam, trial)
            except (NewtonFailure, FloatingPointError) as err:
                if trial - lam <= min_step * (1.0 + 1e-9):  # (λ + Δ) − λ is Δ up to round-off
                    raise LimitLoadReached(
                        f"{stop} {lam:.6g}: the step to {trial:.6g} failed at the minimum step {min_step:.3g} ({err})",
                        lam,
                        steps,
                    ) from err
                step = max(0.5 * (trial - lam), min_step)
                continue
            lam = trial
            steps.append(LoadStep(lam, iterations, residuals))
            if record is not None:
                record(steps[-1])
            step *= 2.0
    return steps


def on_every_rank(comm, update, *args):
    """``update(*args)`` (a point-wise update of this rank's points) on every rank, failing on
    all of them if it fails (FloatingPointError) on any: a point that fails on one rank must
    not leave the others waiting in the next collective. A creep rupture on any rank is a
    CreepRupture on all of them (its points: this rank's)."""
    error, points = None, np.zeros(0, dtype=np.intp)
    try:
        result = update(*args)
    except CreepRupture as err:
        error, points = (True, str(err)), err.points
    except ArithmeticError as err:  # FloatingPointError, or a local return that did not converge
        error = (False, str(err))
    errors = [e for e in comm.allgather(error) if e is not None]
    ruptures = [message for rupture, message in errors if rupture]
    if ruptures:
        raise CreepRupture(ruptures[0], points)
    if errors:
        raise FloatingPointError(errors[0][1])
    return result


LINEAR_SOLVERS = ("direct", "iterative")
LINE_SEARCHES = ("basic", "bt", "l2", "cp")


class NodalStatics:
    def __init__(
        self, body, bridge: QuadratureBridge, bcs=None, linear_solver: str = "direct", line_search: str = "basic"
    ):
        """``bcs``: Dirichlet conditions (default: the body's clamped joint). ``linear_solver``:
        "direct" (LU, MUMPS where PETSc has it) or "iterative" (GMRES with algebraic multigrid:
        hypre's BoomerAMG, else GAMG on the rigid-body modes; for large 3-D bodies). ``line_search``: SNES's line
        search, "basic" (the full Newton step), "bt" (backtracking), "l2" or "cp" (critical
        point). Backtracking needs a descent direction of |R|, which the elastic tangent at
        the start of a step from a yielded state is not: on a perfectly plastic path it stalls
        (DIVERGED_LINE_SEARCH); "cp" and "l2" follow it. PETSc options under the prefix
        ``flexcreep_<body>_statics_`` override both."""
        if linear_solver not in LINEAR_SOLVERS:
            raise ValueError(
                f"linear_solver = {linear_solver!r} is not allowed: need one of {', '.join(LINEAR_SOLVERS)}"
            )
        if line_search not in LINE_SEARCHES:
            raise ValueError(f"line_search = {line_search!r} is not allowed: need one of {', '.join(LINE_SEARCHES)}")
        self.body = body
        self.bridge = bridge
        self.bcs = body.bcs if bcs is None else bcs
        d = body.dim
        ncomp = 3 if d == 2 else 6
        self.ncomp = ncomp
        self.u = fem.Function(body.V)
        self._sigma = fem.Function(_compat.quadrature_space(body.mesh, bridge.degree, (ncomp,)))
        self._tangent = fem.Function(_compat.quadrature_space(body.mesh, bridge.degree, (ncomp, ncomp)))
        dxq = ufl.dx(domain=body.mesh, metadata={"quadrature_degree": bridge.degree, "quadrature_scheme": "default"})
        v, du = ufl.TestFunction(body.V), ufl.TrialFunction(body.V)
        self._internal = fem.form(body.depth * ufl.inner(self._sigma, voigt_strain(v, d)) * dxq)
        self._jacobian = fem.form(
            body.depth * ufl.inner(ufl.dot(self._tangent, voigt_strain(du, d)), voigt_strain(v, d)) * dxq
        )
        self._strain = fem.Expression(voigt_strain(self.u, d), bridge.points)
        self._J = fem.petsc.create_matrix(self._jacobian)
        self._F = fem.petsc.create_vector(self._internal)  # ghosted, as assembly needs
        self._x = _compat.petsc_vec(self.u).duplicate()  # SNES's iterate: u follows the points SNES evaluates
        self._updated_at = self._x.duplicate()  # the u of the last point update
        self._n_local = bridge.n_points
        self._snes = _newton(body, self._J, linear_solver, line_search)
        self._snes.setFunction(self._residual, self._F)
        self._snes.setJacobian(self._assemble_tangent, self._J)
        self._update, self._external = None, None
        self._failure: ArithmeticError | None = None  # a failed point update of the current solve
        self._scale = 1.0  # |f_ext| of the current solve
        self.residuals: list[float] = []
        self._snes.setMonitor(lambda snes, iteration, norm: self.residuals.append(norm / self._scale))
        # seconds spent in the point updates, the assemblies and the linear solves, by ``clock``
        # (wall; a benchmark on a shared machine sets time.process_time, this process's CPU)
        self.timings = {"update": 0.0, "assembly": 0.0, "solve": 0.0}
        self.clock = time.perf_counter

    def strain(self) -> np.ndarray:
        """ε(u) at the bridge's points, (N, ncomp)."""
        values = _compat.eval_expression(self._strain, self.body.mesh, self.bridge.cells)
        return np.asarray(values).reshape(self._n_local, self.ncomp)

    def solve(self, update, external: PETSc.Vec, rtol: float = 1e-10, max_iterations: int = 25):
        """Newton (PETSc's SNES) on R(u) = ∫Bᵀσ(ε(u)) − f_ext = 0 from the current u.
        ``update(strain)`` returns (stress (N, c), tangent (N, c, c)) of this rank's points — a
        trial state the caller commits; it is called once per residual and always ends at the
        returned u. ``external`` is the assembled external load. Converged when |R| <
        rtol |f_ext|, or when a correction no longer changes u (|Δu| < 1e-12 |u|: the residual
        is then at the round-off floor of the internal forces, which are much larger than
        their resultant). Returns the iteration count; ``self.residuals`` holds |R_k| / |f_ext|
        of every iteration. Raises NewtonFailure naming SNES's reason (iterations exhausted,
        linear solve failed, line search failed), FloatingPointError (a point update failed
        on some rank, a non-finite residual) or the point update's CreepRupture."""
        self._update, self._external = update, external
        self._scale = max(external.norm(), 1e-300)
        self.residuals = []
        snes, u = self._snes, _compat.petsc_vec(self.u)
        snes.setTolerances(atol=rtol * self._scale, rtol=0.0, stol=1e-12, max_it=max_iterations)
        if snes.getKSP().getType() != "preonly":
            # an iterative correction need not be more accurate than 1 % of Newton's tolerance (below
            # that, near convergence, it would only stagnate at round-off)
            snes.getKSP().setTolerances(rtol=1e-8, atol=1e-2 * rtol * self._scale, max_it=1000)
        timings = self.timings
        spent = timings["update"] + timings["assembly"]
        start = self.clock()
        u.copy(self._x)
        self._failure = None
        snes.solve(None, self._x)
        self._x.copy(u)
        self.u.x.scatter_forward()
        timings["solve"] += self.clock() - start - (timings["update"] + timings["assembly"] - spent)
        if self._failure is not None:
            raise self._failure
        reason = snes.getConvergedReason()
        if reason == PETSc.SNES.ConvergedReason.DIVERGED_FNORM_NAN:
            raise FloatingPointError(f"body {self.body.name!r}: quasi-static residual is not finite")
        if reason <= 0:
            ksp = snes.getKSP()
            raise NewtonFailure(
                f"body {self.body.name!r}: quasi-static Newton (SNES) failed: {_SNES_REASONS.get(reason, reason)} "
                f"after {snes.getIterationNumber()} iterations (|R| = {snes.getFunctionNorm():.3e}, tolerance "
                f"{rtol * self._scale:.3e}; last linear solve: {_KSP_REASONS.get(ksp.getConvergedReason())})"
            )
        if not self._x.equal(self._updated_at):  # a line search that ended elsewhere: the trial state of the final u
            self._update_points(self._x)
        return snes.getIterationNumber()

    def _update_points(self, x: PETSc.Vec) -> bool:
        """u ← x, then the point update at ε(u) into the quadrature functions σ and D_alg. A
        failed update (on every rank at once) is kept in ``_failure`` for solve() to raise
        once SNES has stopped: an exception raised through SNES would leave its vectors
        locked (PETSc 3.22)."""
        start = self.clock()
        u = _compat.petsc_vec(self.u)
        x.copy(u)
        self.u.x.scatter_forward()
        try:
            stress, tangent = on_every_rank(self.body.comm, self._update, self.strain())
        except ArithmeticError as error:  # FloatingPointError, CreepRupture
            self._failure = self._failure or error
            return False
        finally:
            self.timings["update"] += self.clock() - start
        self._write(self._sigma, stress)
        self._write(self._tangent, tangent)
        u.copy(self._updated_at)
        return True

    def _residual(self, snes, x: PETSc.Vec, F: PETSc.Vec) -> None:
        if not self._update_points(x):
            F.set(np.nan)  # SNES stops: DIVERGED_FNORM_NAN, or a failed line search
            return
        start = self.clock()
        with F.localForm() as local:
            local.set(0.0)
        fem.petsc.assemble_vector(F, self._internal)
        F.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        F.axpy(-1.0, self._external)
        fem.petsc.set_bc(F, self.bcs, x, -1.0)
        self.timings["assembly"] += self.clock() - start

    def _assemble_tangent(self, snes, x: PETSc.Vec, J: PETSc.Mat, P: PETSc.Mat) -> None:
        if not x.equal(self._updated_at):  # the tangent of the last residual's points unless x moved since
            self._update_points(x)
        start = self.clock()
        _compat.reassemble_matrix(J, self._jacobian, self.bcs)
        self.timings["assembly"] += self.clock() - start

    def load_path(
        self,
        material,
        load: PETSc.Vec,
        factors,
        min_step: float,
        record=None,
        T=None,
        label: str = "load factor",
        rtol: float = 1e-10,
        max_iterations: int = 25,
    ) -> list[LoadStep]:
        """Proportional loading f_ext = λ ``load`` through the increasing load factors
        ``factors`` from the committed state (λ = 0, u = 0 at the start): each is reached in
        one step if Newton converges, else by halved steps (doubled again after each
        success). A converged step commits ``material`` (update(strain, None, λ0, λ1, T),
        commit, revert: the constitutive protocol; λ is the pseudo-time) and calls
        ``record(step)``; a failed one reverts it and restores u. A step below ``min_step``
        that fails ends the path with LimitLoadReached (λ the last converged factor, named
        ``label`` in the message). Returns the converged steps."""
        u = _compat.petsc_vec(self.u)
        external = load.duplicate()

        def attempt(lam: float, trial: float) -> tuple[int, list[float]]:
            load.copy(external)
            external.scale(trial)
            saved = u.copy()
            try:
                iterations = self.solve(
                    lambda eps: material.update(eps, None, lam, trial, T), external, rtol, max_iterations
                )
            except (NewtonFailure, FloatingPointError):
                material.revert()
                saved.copy(u)
                self.u.x.scatter_forward()
                raise
            finally:
                saved.destroy()
            material.commit()
            return iterations, list(self.residuals)

        try:
            return follow_load_path(
                factors, min_step, attempt, f"body {self.body.name!r}: limit load reached at {label} =", record
            )
        finally:
            external.destroy()

    def load_vector(self, stress: np.ndarray) -> PETSc.Vec:
        """∫ Bᵀ σ dV of a stress given at the points (e.g. D ε*, an eigenstrain's load)."""
        self._write(self._sigma, stress)
        b = fem.petsc.assemble_vector(self._internal)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        return b

    def _write(self, function, values):
        array = function.x.array
        n = values.size
        array[:n] = values.reshape(-1)  # owned cells first; ghost cells are never integrated
        array[n:] = 0.0


def _names(enum) -> dict:
    return {getattr(enum, name): name for name in dir(enum) if name.isupper()}


_SNES_REASONS = _names(PETSc.SNES.ConvergedReason)
_KSP_REASONS = _names(PETSc.KSP.ConvergedReason)


def _newton(body, J: PETSc.Mat, linear_solver: str, line_search: str) -> PETSc.SNES:
    """SNES Newton with a line search and its KSP, under the body's options prefix."""
    prefix = f"flexcreep_{body.name}_statics_"
    snes = PETSc.SNES().create(body.comm)
    snes.setOptionsPrefix(prefix)
    snes.setType("newtonls")
    ksp = snes.getKSP()
    pc = ksp.getPC()
    if linear_solver == "direct":
        ksp.setType("preonly")
        pc.setType("lu")
        if PETSc.Sys.hasExternalPackage("mumps"):
            pc.setFactorSolverType("mumps")
        elif body.comm.size > 1:
            raise ValueError(
                f"body {body.name!r}: linear_solver = 'direct' on {body.comm.size} ranks needs PETSc with MUMPS, "
                "which this PETSc lacks: use linear_solver = 'iterative'"
            )
    else:
        # GMRES, not CG: an algebraic multigrid's smoothers can leave the preconditioner indefinite
        # (CG with GAMG stopped with DIVERGED_INDEFINITE_PC on a hardening 3-D bar), and a
        # material's tangent need not be symmetric
        ksp.setType("gmres")
        ksp.setPCSide(PETSc.PC.Side.RIGHT)  # the true residual's norm, for the absolute tolerance of solve()
        # BoomerAMG where PETSc has hypre (Debian's does): GAMG on the rigid-body modes, PETSc's
        # own, converged on PETSc 3.18 but not within 1000 iterations on 3.22 (the cylinder)
        pc.setType("hypre" if PETSc.Sys.hasExternalPackage("hypre") else "gamg")
        J.setNearNullSpace(rigid_body_modes(body.V))
    # through the options database (petsc4py 3.18 has no line-search object), unless the user set them;
    # no divergence test: the iteration limit or success decides
    defaults = {"snes_linesearch_type": line_search, "snes_divergence_tolerance": -1}
    if linear_solver == "iterative" and body.dim == 3:
        defaults["pc_hypre_boomeramg_strong_threshold"] = 0.5  # hypre's advice for 3-D problems
    options = PETSc.Options(prefix)
    added = [name for name in defaults if not options.hasName(name)]
    for name in added:
        options[name] = defaults[name]
    snes.setFromOptions()
    for name in added:
        options.delValue(name)
    return snes


def rigid_body_modes(V) -> PETSc.NullSpace:
    """The translations and infinitesimal rotations of the mesh on the vector space V,
    orthonormalised: the near null space that lets algebraic multigrid coarsen elasticity."""
    dim = V.mesh.geometry.dim
    n_owned = V.dofmap.index_map.size_local
    x = V.tabulate_dof_coordinates()[:n_owned]
    rotations = [(0, 1)] if dim == 2 else [(0, 1), (1, 2), (2, 0)]
    fields = []
    for i in range(dim):
        field = np.zeros((n_owned, dim))
        field[:, i] = 1.0
        fields.append(field)
    for i, j in rotations:  # the rotation in the (i, j) plane: u_i = −x_j, u_j = x_i
        field = np.zeros((n_owned, dim))
        field[:, i], field[:, j] = -x[:, j], x[:, i]
        fields.append(field)
    vectors: list[PETSc.Vec] = []
    for field in fields:
        vec = PETSc.Vec().createMPI((n_owned * dim, None), bsize=dim, comm=V.mesh.comm)
        vec.setArray(field.reshape(-1))
        for other in vectors:  # Gram–Schmidt
            vec.axpy(-vec.dot(other), other)
        vec.normalize()
        vectors.append(vec)
    return PETSc.NullSpace().create(vectors=vectors, comm=V.mesh.comm)
