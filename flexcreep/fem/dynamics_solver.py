"""The Newton corrections of a time step with nodal bodies, solved by a distributed PETSc KSP.

A system with nodal bodies (fem.nodal_body) has sparse Jacobians (multibody.tree.Jacobian,
multibody.system.SwingingLink): the mesh-pattern blocks of its nodal bodies and the few
dense rows and columns of its free joints, slides and modal bodies. :class:`KSPSolver` is
the multibody layer's LinearSolver (multibody.integrators) for them: the matrix, replicated
on every rank, is handed to PETSc by contiguous blocks of rows (each rank its own), solved
under the options prefix ``flexcreep_dynamics_`` — by default a direct LU by MUMPS (its
fill-reducing ordering takes the dense rows last: a Schur complement on the rigid
coordinates), or with ``-flexcreep_dynamics_ksp_type gmres -flexcreep_dynamics_pc_type
hypre`` (PETSC_OPTIONS) an iterative solve for large 3-D bodies — and the solution gathered
on every rank. A dense matrix (a modal system, Newton's finite-difference fallback) is left
to multibody.integrators.solve_linear. A solve that does not converge raises NewtonDivergence
naming PETSc's KSPConvergedReason: the step is refused and the run keeps its last state.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
from mpi4py import MPI
from petsc4py import PETSc

from flexcreep.fem.nodal import _KSP_REASONS
from flexcreep.multibody.integrators import Matrix, NewtonDivergence, solve_linear

PREFIX = "flexcreep_dynamics_"


class KSPSolver:
    """A⁻¹ b of sparse Newton matrices on PETSc KSP over ``comm`` (module docstring)."""

    def __init__(self, comm: MPI.Comm, prefix: str = PREFIX):
        self.comm = comm
        self.ksp = PETSc.KSP().create(comm)
        self.ksp.setOptionsPrefix(prefix)
        self.ksp.setType("preonly")
        pc = self.ksp.getPC()
        pc.setType("lu")
        if PETSc.Sys.hasExternalPackage("mumps"):
            pc.setFactorSolverType("mumps")
        elif comm.size > 1:
            raise ValueError(
                f"the nodal bodies' time step on {comm.size} ranks needs PETSc with MUMPS for its direct solve, "
                f"which this PETSc lacks: set -{prefix}ksp_type gmres -{prefix}pc_type hypre (PETSC_OPTIONS)"
            )
        self.ksp.setFromOptions()
        if self.ksp.getType() != "preonly":  # an iterative solve: to the accuracy Newton needs
            self.ksp.setTolerances(rtol=1e-12, atol=0.0, max_it=2000)
            self.ksp.setFromOptions()  # the user's tolerances win
        self._layout: tuple[int, int, int] | None = None  # (n, first owned row, end)
        self.solves = 0

    def _rows(self, n: int) -> tuple[int, int]:
        """This rank's contiguous block of the n rows (PETSc's default split)."""
        if self._layout is None or self._layout[0] != n:
            size, rank = self.comm.size, self.comm.rank
            local = n // size + (1 if rank < n % size else 0)
            end = self.comm.scan(local)
            self._layout = (n, end - local, end)
        return self._layout[1], self._layout[2]

    def __call__(self, A: Matrix, b: np.ndarray) -> np.ndarray:
        if not scipy.sparse.issparse(A):
            return solve_linear(A, b)
        n = A.shape[0]
        lo, hi = self._rows(n)
        rows = scipy.sparse.csr_matrix(A)[lo:hi]
        rows.sort_indices()
        local = hi - lo
        mat = PETSc.Mat().createAIJ(
            ((local, n), (local, n)),
            csr=(rows.indptr.astype(PETSc.IntType), rows.indices.astype(PETSc.IntType), rows.data),
            comm=self.comm,
        )
        rhs = PETSc.Vec().createWithArray(np.ascontiguousarray(b[lo:hi], dtype=PETSc.ScalarType), comm=self.comm)
        x = rhs.duplicate()
        try:
            self.ksp.setOperators(mat)
            self.ksp.solve(rhs, x)
            reason = self.ksp.getConvergedReason()
            solution = np.concatenate(self.comm.allgather(x.array.copy()))
        finally:
            for obj in (mat, rhs, x):
                obj.destroy()
        self.solves += 1
        if reason < 0 or not np.all(np.isfinite(solution)):
            name = _KSP_REASONS.get(reason, str(reason))
            raise NewtonDivergence(
                f"the Newton correction's linear solve ({self.ksp.getType()}/{self.ksp.getPC().getType()}, "
                f"{n} unknowns) failed: {name if reason < 0 else 'a non-finite solution'}"
            )
        return solution


def newton_solver(reduced_bodies, comm: MPI.Comm) -> KSPSolver | None:
    """The KSPSolver of a system with nodal bodies (multibody.reduced_body.ReducedBody.nodal),
    None (the dense default) without."""
    return KSPSolver(comm) if any(body.nodal for body in reduced_bodies) else None
