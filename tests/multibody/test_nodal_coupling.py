"""A nodal body's E kept as its scalar mass matrix (reduced_body.NodalCoupling), mesh-free."""

from __future__ import annotations

import numpy as np
import scipy.sparse

from flexcreep.multibody.floating_frame import FrameMotion
from flexcreep.multibody.motion import PrescribedAngle
from flexcreep.multibody.reduced_body import NodalCoupling, ReducedBody
from flexcreep.multibody.reduced_body import dense as as_dense
from flexcreep.multibody.tree import Joint, Tree, TreeBody


def nodal_pair(seed: int = 3, nodes: int = 5, dim: int = 2) -> tuple[ReducedBody, ReducedBody]:
    """One random body twice: with E as a NodalCoupling and as its dense 4-index array."""
    rng = np.random.default_rng(seed)
    n = dim * nodes
    A = rng.standard_normal((nodes, nodes))
    coupling = NodalCoupling(dim, A @ A.T + nodes * np.eye(nodes))
    B = rng.standard_normal((n, n))
    fields = dict(
        name="nodal",
        mass=2.0,
        S=np.array([1.0, 0.1, 0.0]),
        J=np.diag([0.7, 0.05, 0.0]),
        C=np.vstack([rng.standard_normal((dim, n)), np.zeros((3 - dim, n))]),
        D=np.concatenate([rng.standard_normal((dim, 3, n)), np.zeros((3 - dim, 3, n))]),
        K=B @ B.T + n * np.eye(n),
        omegas=np.array([3.0]),
        probes={"tip": rng.standard_normal((3, n)), "tip_rotation": rng.standard_normal((3, n))},
    )
    nodal = ReducedBody(E=coupling, **fields)
    dense = ReducedBody(E=coupling.dense(), **{**fields, "omegas": np.ones(n)})
    return nodal, dense


def test_nodal_coupling_is_the_kronecker_product_of_its_definition():
    """E[a,b,k,l] = δ(c_k = a) δ(c_l = b) m[node_k, node_l] (component-major coordinates),
    entry by entry, and ∫ΦᵀΦ dm = I ⊗ m (exact: the same numbers)."""
    nodal, _ = nodal_pair()
    coupling = nodal.E
    m, nodes, d = coupling.scalar_mass.toarray(), coupling.scalar_mass.shape[0], coupling.dim
    E = coupling.dense()
    for k in range(coupling.n):
        for l in range(coupling.n):
            expected = np.zeros((3, 3))
            expected[k // nodes, l // nodes] = m[k % nodes, l % nodes]
            np.testing.assert_array_equal(E[:, :, k, l], expected)
    np.testing.assert_array_equal(nodal.M.toarray(), np.kron(np.eye(d), m))


def test_nodal_body_terms_equal_the_dense_ones_in_a_tree():
    """A tree with the nodal body (E as m alone, its n × n terms and the tree's Jacobians
    sparse) gives the residual and Jacobians of the same tree with E as its dense array, and
    the same energies and joint reactions (reference: the dense 4-index path; 1e-12
    relative, round-off)."""
    nodal, dense = nodal_pair()
    motion = PrescribedAngle.from_scene(angle="0.7*sin(2*t) + 0.3*t**2")
    rng = np.random.default_rng(7)
    trees = [
        Tree(
            [
                TreeBody(body, Joint()),
                TreeBody(
                    body,
                    Joint(prescribed=motion),
                    parent=0,
                    attach=np.array([1.0, 0.0, 0.0]),
                    attach_displacement=body.probes["tip"],
                    attach_rotation=body.probes["tip_rotation"],
                ),
            ],
            np.array([0.0, -9.81]),
        )
        for body in (nodal, dense)
    ]
    q, u, a = (rng.standard_normal(trees[0].n) * 0.1 for _ in range(3))
    for got, want in zip(trees[0].residual(0.3, q, u, a), trees[1].residual(0.3, q, u, a)):
        assert scipy.sparse.issparse(got) or got.ndim == 1  # the nodal tree's Jacobians are sparse
        np.testing.assert_allclose(as_dense(got), want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    e_nodal, e_dense = trees[0].energies(0.3, q, u), trees[1].energies(0.3, q, u)
    for key, value in e_dense.items():
        assert abs(e_nodal[key] - value) <= 1e-12 * max(abs(value), 1.0)
    for (f1, m1), (f2, m2) in zip(trees[0].joint_reactions(0.3, q, u, a), trees[1].joint_reactions(0.3, q, u, a)):
        np.testing.assert_allclose(f1, f2, rtol=1e-12, atol=1e-12 * np.abs(f2).max())
        np.testing.assert_allclose(m1, m2, rtol=1e-12, atol=1e-12 * np.abs(m2).max())
    frame = FrameMotion(np.eye(3), np.array([0.1, -0.2, 0.5]), np.array([0.3, 0.0, -1.0]), np.zeros(3))
    terms = [tree.terms[0] for tree in trees]
    eta, deta = q[trees[0].modal_index[0]], u[trees[0].modal_index[0]]
    assert abs(terms[0].kinetic_energy(frame, eta, deta) - terms[1].kinetic_energy(frame, eta, deta)) <= 1e-12
