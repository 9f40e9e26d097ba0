"""The distributed Newton solve of nodal scenes (fem.dynamics_solver.KSPSolver): PETSc KSP over
the ranks, MUMPS LU or GMRES with BoomerAMG, failures named."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse
from mpi4py import MPI
from petsc4py import PETSc

from flexcreep.fem.dynamics_solver import KSPSolver, newton_solver
from flexcreep.multibody.integrators import NewtonDivergence, solve_linear


def bordered(n: int = 400, border: int = 3, seed: int = 0) -> scipy.sparse.csr_matrix:
    """A Newton matrix as a nodal scene has it: a sparse, diagonally dominant elastic block
    (1-D stiffness plus mass) and a few dense rows and columns of rigid coordinates,
    unsymmetric (Coriolis-like), nonsingular."""
    rng = np.random.default_rng(seed)
    elastic = scipy.sparse.diags([-1.0, 2.2, -1.0], [-1, 0, 1], (n, n)) + 0.1 * scipy.sparse.diags(
        [0.3, -0.3], [-2, 2], (n, n)
    )
    C = 0.01 * rng.standard_normal((n, border))
    B = 0.01 * rng.standard_normal((border, n))
    corner = np.eye(border) * 5.0
    return scipy.sparse.csr_matrix(scipy.sparse.bmat([[elastic, C], [B, corner]]))


@pytest.mark.mpi
@pytest.mark.parametrize("kind", ["mumps", "iterative"])
def test_ksp_solve_is_the_superlu_one(kind):
    """A bordered sparse Newton matrix, replicated on every rank, solved over the ranks. Reference:
    SuperLU of the same matrix (multibody.integrators.solve_linear). Tolerance: 1e-10 of the
    solution's largest entry (the LU's round-off; GMRES to 1e-12 of the residual)."""
    A = bordered()
    b = np.sin(np.arange(A.shape[0]))
    reference = solve_linear(A, b)
    x = KSPSolver(MPI.COMM_WORLD, kind)(A, b)
    assert np.abs(x - reference).max() <= 1e-10 * np.abs(reference).max()
    dense = A.toarray()[:3, :3]
    np.testing.assert_array_equal(KSPSolver(MPI.COMM_WORLD, kind)(dense, b[:3]), np.linalg.solve(dense, b[:3]))


@pytest.mark.mpi
def test_a_failed_ksp_solve_raises_with_its_reason():
    """GMRES limited to 1 iteration (through the options prefix) cannot solve the bordered
    matrix: NewtonDivergence naming PETSc's KSPConvergedReason (DIVERGED_MAX_IT), never a
    silently wrong correction."""
    prefix = "flexcreep_test_failure_"
    options = PETSc.Options()
    options[prefix + "ksp_max_it"] = 1
    try:
        solver = KSPSolver(MPI.COMM_WORLD, "iterative", prefix=prefix)
    finally:
        options.delValue(prefix + "ksp_max_it")
    A = bordered()
    with pytest.raises(NewtonDivergence, match="DIVERGED_MAX_IT"):
        solver(A, np.ones(A.shape[0]))


def test_the_solver_of_a_scene_and_its_bad_name():
    """SuperLU (None) for "superlu" and for scenes without nodal bodies; a KSPSolver otherwise;
    a ValueError naming simulation.linear_solver and the choices for another name."""

    class Body:
        def __init__(self, nodal):
            self.nodal = nodal

    assert newton_solver("superlu", [Body(True)], MPI.COMM_SELF) is None
    assert newton_solver("mumps", [Body(False)], MPI.COMM_SELF) is None
    assert isinstance(newton_solver("iterative", [Body(False), Body(True)], MPI.COMM_SELF), KSPSolver)
    with pytest.raises(ValueError, match=r"simulation.linear_solver = 'cholesky'.*superlu, mumps, iterative"):
        newton_solver("cholesky", [Body(True)], MPI.COMM_SELF)
