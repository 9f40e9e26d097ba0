"""The 3-D body's eigensolver (SLEPc shift-invert through MUMPS LDLᵀ of K) against a dense
generalized eigensolve of the same K and M.

These run on any number of ranks (the MPI tier reruns them on 2): the matrices are gathered, so
the reference is the same on every rank count.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse
from bodies import make_body
from mpi4py import MPI
from petsc4py import PETSc


def gathered(A) -> np.ndarray:
    """The distributed PETSc matrix as a dense array on every rank."""
    indptr, indices, values = A.getValuesCSR()
    start, end = A.getOwnershipRange()
    local = scipy.sparse.csr_matrix((values, indices, indptr), shape=(end - start, A.getSize()[1]))
    return scipy.sparse.vstack(MPI.COMM_WORLD.allgather(local)).toarray()


def box(name: str):
    body = make_body(1.0, 0.1, 0.04, divisions=(6, 2, 2), degree=2, kind="box")
    body.name = name  # the PETSc options prefix of its solvers: flexcreep_<name>_static_
    return body


@pytest.mark.mpi
def test_box_frequencies_match_a_dense_eigensolve():
    """P2 box (1 × 0.1 × 0.04 m on [6, 2, 2], 975 dofs): the 10 frequencies of compute_modes
    equal scipy.linalg.eigh of the free block of the assembled K, M (the clamped rows, where
    M's diagonal is 0, left out). The dense solve's rounding error in λ_i is about
    ε·λ_max/λ_i (λ_max its largest eigenvalue), half that in ω_i: the tolerance is ten times
    the bound of the first mode (2e-7 here)."""
    body = box("dense")
    K, M = gathered(body.operator("K")), gathered(body.operator("M"))
    free = np.diag(M) > 0
    assert np.count_nonzero(~free) == 3 * 5 * 5  # the clamped face's P2 nodes, 3 components
    lam = scipy.linalg.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True)
    rtol = 10 * np.finfo(float).eps * lam[-1] / lam[0] / 2
    assert rtol < 1e-6  # still a check of six digits
    omegas = body.compute_modes(10)
    assert body.stiffness_solver().getPC().getType() == "cholesky"
    np.testing.assert_allclose(omegas, np.sqrt(lam[:10]), rtol=rtol)


@pytest.mark.mpi
def test_box_frequencies_match_the_lu_shift_invert():
    """The same box: the LDLᵀ shift-invert gives the frequencies of the previous solver (the
    MUMPS LU of K, chosen through the body's PETSc options prefix) to 1e-12 relative, the
    eigensolver's tolerance."""
    options = PETSc.Options()
    options["flexcreep_lu_static_pc_type"] = "lu"
    options["flexcreep_lu_static_pc_factor_mat_solver_type"] = "mumps"
    try:
        lu = box("lu")
        reference = lu.compute_modes(10)
        assert lu.stiffness_solver().getPC().getType() == "lu"
    finally:
        options.delValue("flexcreep_lu_static_pc_type")
        options.delValue("flexcreep_lu_static_pc_factor_mat_solver_type")
    np.testing.assert_allclose(box("ldlt").compute_modes(10), reference, rtol=1e-12)
