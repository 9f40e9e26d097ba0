"""The Newton corrections of a time step with nodal bodies, solved by a distributed PETSc KSP.

A system with nodal bodies (fem.nodal_body) has sparse Jacobians (multibody.tree.Jacobian,
multibody.system.SwingingLink): the mesh-pattern blocks of its nodal bodies and the few
dense rows and columns of its free joints, slides and modal bodies. By default
(``simulation.linear_solver = "superlu"``) every rank factorises its copy by SuperLU
(multibody.integrators.solve_linear): measured the fastest on 1 and 2 ranks of the 2-core
machine up to 1e4 dofs (benchmarks/README.md, nodal bodies). :class:`KSPSolver` is the
distributed LinearSolver (multibody.integrators) for larger bodies: the matrix, replicated on
every rank, is handed to PETSc by contiguous blocks of rows (each rank its own), solved under
the options prefix ``flexcreep_dynamics_`` by MUMPS LU (``mumps``; its fill-reducing ordering
takes the dense rows last: a Schur complement on the rigid coordinates) or GMRES with
BoomerAMG (``iterative``, for large 3-D bodies), and the solution gathered on every rank. A
dense matrix (a modal system, Newton's finite-difference fallback) is left to solve_linear. A
solve that does not converge raises NewtonDivergence naming PETSc's KSPConvergedReason: the
step is refused and the run keeps its last state.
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
    """A⁻¹ b of sparse Newton matrices on PETSc KSP over ``comm`` (module docstring):
    ``kind`` "mumps" (LU) or "iterative" (GMRES, BoomerAMG or GAMG)."""

    def __init__(self, comm: MPI.Comm, kind: str = "mumps", prefix: str = PREFIX):
        self.comm = comm
        self.ksp = PETSc.KSP().create(comm)
        self.ksp.setOptionsPrefix(prefix)
        pc = self.ksp.getPC()
        if kind == "mumps":
            if not PETSc.Sys.hasExternalPackage("mumps"):
                raise ValueError(
                    "simulation.linear_solver = 'mumps': this PETSc has no MUMPS; use 'superlu' or 'iterative'"
                )
            self.ksp.setType("preonly")
            pc.setType("lu")
            pc.setFactorSolverType("mumps")
        else:
            # GMRES: the iteration matrix M + γh C + βh² K is not symmetric (Coriolis, a tangent)
            self.ksp.setType("gmres")
            self.ksp.setPCSide(PETSc.PC.Side.RIGHT)  # the true residual's norm
            pc.setType("hypre" if PETSc.Sys.hasExternalPackage("hypre") else "gamg")
            self.ksp.setTolerances(rtol=1e-12, atol=0.0, max_it=2000)  # to the accuracy Newton needs
        self.ksp.setFromOptions()  # the user's options under the prefix win
        self._layout: tuple[int, int, int] | None = None  # (n, first owned row, end)
        self.solves = 0

    def _rows(self, n: int) -> tuple[int, int]:
        """This rank's contiguous block of the n rows (PETSc's default split)."""
        if self._layout is None or self._layout[0] != n:
            size, rank = self.comm.size, self.comm.rank
            ends = np.cumsum([n // size + (1 if r < n % size else 0) for r in range(size)])
            self._layout = (n, int(ends[rank - 1]) if rank else 0, int(ends[rank]))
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


#: simulation.linear_solver
LINEAR_SOLVERS = ("superlu", "mumps", "iterative")


def newton_solver(kind: str, reduced_bodies, comm: MPI.Comm) -> KSPSolver | None:
    """The KSPSolver of ``kind`` (simulation.linear_solver) for a system with nodal bodies
    (multibody.reduced_body.ReducedBody.nodal); None (solve_linear: SuperLU or dense LU) for
    "superlu" or without nodal bodies."""
    if kind not in LINEAR_SOLVERS:
        raise ValueError(f"simulation.linear_solver = {kind!r} is not allowed: need one of {', '.join(LINEAR_SOLVERS)}")
    if kind == "superlu" or not any(body.nodal for body in reduced_bodies):
        return None
    return KSPSolver(comm, kind)
