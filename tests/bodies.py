"""Small finite-element links for the tests (collective: safe under the MPI tier)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.sparse
from mpi4py import MPI

import flexcreep.coupling.run as run_module
from flexcreep.fem.body import BodyModel, FlexibleBody
from flexcreep.fem.mesh import LinkGeometry, MeshSpec, link_mesh
from flexcreep.materials.elastic import IsotropicElastic
from flexcreep.multibody.integrators import solve_linear
from flexcreep.multibody.reduced_body import ReducedBody
from flexcreep.multibody.tree import TreeBody

STEEL = dict(E=2.0e11, nu=0.29, density=7850.0)


def make_body(
    length=1.0,
    height=0.1,
    thickness=0.01,
    divisions=(40, 4),
    degree=2,
    tip_mass=0.0,
    kind="rectangle",
    material=None,
    comm=MPI.COMM_WORLD,
) -> FlexibleBody:
    geometry = LinkGeometry(kind, length, height, thickness)
    link = link_mesh(geometry, MeshSpec(divisions=tuple(divisions)), comm)
    model = BodyModel(geometry, material or IsotropicElastic(**STEEL), degree=degree, tip_mass=tip_mass)
    return FlexibleBody(link, model, "link")


def bending_modes(body: FlexibleBody, n_modes: int):
    """(ω, tip-map) of the modes whose tip moves more transversely (y) than axially (x)."""
    reduced = body.reduce(n_modes)
    tip = reduced.probes["tip"]
    keep = abs(tip[1]) > abs(tip[0])
    return reduced.omegas[keep], reduced


class _DenseTangent:
    """An internal force whose tangent is handed on dense (the dense reference of dense_twin)."""

    def __init__(self, force):
        self._force = force

    def __call__(self, eta, t):
        f, K = self._force(eta, t)
        return f, K.toarray() if scipy.sparse.issparse(K) else K

    def __getattr__(self, name):
        return getattr(self._force, name)


def dense_twin(record: TreeBody) -> TreeBody:
    """A nodal body's TreeBody on the dense modal path: the same body with the identity basis as
    a modal ReducedBody (E the 4-index array, K, K_σ, damping and the tangent dense), so the tree
    and the link take their dense n × n arithmetic instead of the sparse nodal one."""
    b = record.body
    if not b.nodal:
        return record
    n = b.n_modes
    body = ReducedBody(
        name=b.name,
        mass=b.mass,
        S=b.S,
        J=b.J,
        C=b.C,
        D=b.D,
        E=b.E.dense(),
        K=b.K.toarray(),
        omegas=np.ones(n),
        probes=b.probes,
        K_sigma={key: value.toarray() for key, value in b.K_sigma.items()},
    )
    damping = record.damping.toarray() if scipy.sparse.issparse(record.damping) else record.damping
    internal = None if record.internal is None else _DenseTangent(record.internal)
    return replace(record, body=body, damping=damping, internal=internal)


def _superlu(A, b):
    return solve_linear(scipy.sparse.csr_matrix(A), b)


def dense_path(monkeypatch) -> None:
    """Make coupling.run integrate every nodal body on its dense twin (dense_twin), its dense
    Newton matrices solved by the same SuperLU as the sparse path's: the two then differ only
    in how their operators are built (dense LAPACK LU alone differs from SuperLU by its
    round-off, measured 3e-8 of the peaks on the spin-up, where K q cancels much)."""
    tree_bodies = run_module.tree_bodies
    monkeypatch.setattr(run_module, "tree_bodies", lambda *a: [dense_twin(r) for r in tree_bodies(*a)])
    monkeypatch.setattr(run_module, "newton_solver", lambda *a: _superlu)
