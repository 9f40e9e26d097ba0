"""The plain-array record a flexible body hands to the multibody layer.

All vectors are 3-D (a planar body has zero z components), expressed in the body
frame, whose origin is the inboard joint. With modal displacement u(X) = Φ(X) η and
the mass measure dm (density × volume, plus the tip mass smeared over the tip face),
the inertia invariants are

    m = ∫dm,  S = ∫X dm,  J = ∫X⊗X dm,
    C[a,k] = ∫Φ_ak dm,  D[a,b,k] = ∫X_a Φ_bk dm,  E[a,b,k,l] = ∫Φ_ak Φ_bl dm.

``∫ΦᵀΦ dm`` is the trace of E over (a, b); the skew couplings ``∫Φᵀ S̃ Φ dm`` are
contractions of E with a skew matrix. They are computed once by the fem layer, so the
time loop's cost depends on the number of modes, not on the mesh. A rigid body is the
case n = 0: m, S, J alone, and C, D, E, K, omegas and the probe maps have no columns.

A nodal body (:class:`NodalCoupling`) is the same record with the identity basis on its free
nodal displacements: its coordinates are those displacements, component-major
(η = [u_x of every free node, u_y of every free node, ...]), so with N_i the scalar shape
functions and m_ij = ∫N_i N_j dm, C[a] and D[a, b] are assembled load vectors and
E[a, b] = e_a e_bᵀ ⊗ m (a Kronecker product), which it keeps as m alone: the 4-index array
would need 9 n² numbers. Its m, K, K_σ and the contractions the time loop asks for are sparse
(scipy.sparse CSR, the mesh's pattern), so a step costs O(nonzeros), not O(n²); only the
vectors that couple it to the rigid motion (C, D, the probe maps) are dense.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, TypeAlias

import numpy as np
import scipy.sparse
from numpy.typing import NDArray

from flexcreep._typing import FloatArray

#: a nodal body's n × n operators: sparse (CSR)
Sparse: TypeAlias = scipy.sparse.spmatrix


def finite(value: FloatArray | Sparse) -> bool:
    """Whether every (stored) entry of a dense or sparse array is finite."""
    data = value if isinstance(value, np.ndarray) else np.asarray(value.data)
    return bool(np.all(np.isfinite(data)))


def dense(value: FloatArray | Sparse) -> FloatArray:
    """A dense or sparse array as a dense one (for the rare dense algebra: eigenvalues)."""
    if isinstance(value, np.ndarray):
        return value
    return np.asarray(value.toarray(), dtype=np.float64)


@dataclass(frozen=True)
class NodalCoupling:
    """E[a, b, k, l] = ∫Φ_ak Φ_bl dm of a nodal body: e_a e_bᵀ ⊗ m for a, b < ``dim`` (zero for
    the z components of a 2-D body), m (nodes × nodes) = ∫N_i N_j dm over its free nodes,
    kept sparse (a dense m is converted)."""

    dim: int  # displacement components per node (2 or 3)
    scalar_mass: Sparse  # (free nodes, free nodes) [kg]

    def __post_init__(self) -> None:
        object.__setattr__(self, "scalar_mass", scipy.sparse.csr_matrix(self.scalar_mass, dtype=float))

    @property
    def n(self) -> int:
        return self.dim * int(self.scalar_mass.shape[0])

    def contract(self, Omega: FloatArray) -> Sparse:
        """Σ_ab Ω_ab E[a,b] (n × n, sparse): Ω[:d, :d] ⊗ m."""
        d = self.dim
        return scipy.sparse.csr_matrix(scipy.sparse.kron(Omega[:d, :d], self.scalar_mass, format="csr"))

    def mass(self) -> Sparse:
        """∫ΦᵀΦ dm = I ⊗ m."""
        return self.contract(np.eye(3))

    def transposed_product(self, eta: FloatArray) -> FloatArray:
        """Σ_l E[a,b,l,k] η_l (3, 3, n): e_b ⊗ (m η_a), η_a the component-a block of η."""
        d, nodes = self.dim, self.scalar_mass.shape[0]
        out = np.zeros((3, 3, d, nodes))
        m_eta = (self.scalar_mass @ eta.reshape(d, nodes).T).T  # row a: (m η_a)ᵀ (m symmetric)
        for b in range(d):
            out[:d, b, b] = m_eta
        return out.reshape(3, 3, self.n)

    def dense(self) -> FloatArray:
        """The (3, 3, n, n) array this stands for."""
        E = np.zeros((3, 3, self.n, self.n))
        for a in range(self.dim):
            for b in range(self.dim):
                E[a, b] = self.contract(np.outer(np.eye(3)[a], np.eye(3)[b])).toarray()
        return E


@dataclass
class ReducedBody:
    name: str
    mass: float  # [kg]
    S: FloatArray  # (3,) first moment [kg m]
    J: FloatArray  # (3, 3) second moment ∫X⊗X dm [kg m^2]
    C: FloatArray  # (3, n)
    D: FloatArray  # (3, 3, n)
    E: FloatArray | NodalCoupling  # (3, 3, n, n), or a nodal body's coupling
    K: FloatArray | Sparse  # (n, n) reduced stiffness [N/m per modal unit]; a nodal body's sparse
    # (n,) clamped-interface natural circular frequencies [rad/s] of the basis; a nodal body's:
    # its lowest few (from its eigenproblem, for the record)
    omegas: FloatArray
    probes: dict[str, FloatArray] = field(default_factory=dict)  # name -> (3, n) modal map
    # unit load state -> (n, n) (a nodal body's sparse)
    K_sigma: dict[str, FloatArray | Sparse] = field(default_factory=dict)
    n_corrections: int = 0  # trailing basis vectors that are static corrections, not eigenmodes

    def __post_init__(self) -> None:
        n = self.n_modes
        shapes = {"S": (3,), "J": (3, 3), "C": (3, n), "D": (3, 3, n), "E": (3, 3, n, n), "K": (n, n)}
        if isinstance(self.E, NodalCoupling):
            shapes.pop("E")
            m = self.E.scalar_mass
            if not (m.shape == (n // self.E.dim,) * 2 and finite(m)):
                raise ValueError(f"ReducedBody.E of body {self.name!r}: need a finite square scalar mass")
            if self.omegas.size > n or self.n_corrections:
                raise ValueError(f"nodal body {self.name!r}: at most {n} frequencies and no correction vectors")
        for key, shape in shapes.items():
            value = getattr(self, key)
            if value.shape != shape:
                raise ValueError(f"ReducedBody.{key} has shape {value.shape}, expected {shape}")
            if not finite(value):
                raise FloatingPointError(f"ReducedBody.{key} of body {self.name!r} is not finite")
        for key, value in self.K_sigma.items():
            if value.shape != (n, n) or not finite(value):
                raise ValueError(f"ReducedBody.K_sigma[{key!r}] must be a finite ({n}, {n}) array")
        if isinstance(self.E, NodalCoupling):  # sparse n × n operators (a dense one is converted)
            self.K = scipy.sparse.csr_matrix(self.K)
            self.K_sigma = {key: scipy.sparse.csr_matrix(value) for key, value in self.K_sigma.items()}
        self.M = self.E.mass() if isinstance(self.E, NodalCoupling) else np.einsum("aakl->kl", self.E)  # ∫ΦᵀΦ dm

    @property
    def nodal(self) -> bool:
        """Whether the coordinates are the free nodal displacements (NodalCoupling)."""
        return isinstance(self.E, NodalCoupling)

    @property
    def n_modes(self) -> int:
        """Elastic coordinates: modes and corrections, or a nodal body's free displacements."""
        return self.E.n if isinstance(self.E, NodalCoupling) else self.omegas.size

    @property
    def rigid(self) -> bool:
        """No modal coordinates (n = 0): the exact inertia of the undeformed body only."""
        return self.n_modes == 0

    @property
    def frequencies_hz(self) -> NDArray[np.floating[Any]]:
        """Natural frequencies of the eigenmodes (correction vectors have none)."""
        return self.omegas[: self.omegas.size - self.n_corrections] / (2 * np.pi)
