"""A body on its full finite-element coordinates in the floating frame (``coordinates = "nodal"``).

Its elastic coordinates are the displacements of its free nodes (every node off the clamped
joint face, as for the modes), component-major: η = [u_x of every free node, u_y ..., (u_z)].
The multibody layer integrates it as a ReducedBody whose basis is the identity on those
dofs, so its invariants are the full mesh's inertia: C and D are assembled load vectors, K
the stiffness matrix, E the scalar mass matrix m_ij = ∫N_i N_j dm (multibody.reduced_body
.NodalCoupling), probe and site maps the assembled functionals. Its n × n operators (K, m,
K_σ, the tangent of a point material) are sparse (scipy CSR, the mesh's pattern) and its
vectors dense, replicated on every rank as the modal arrays are, so a time step costs
O(nonzeros); the Newton corrections are solved by SuperLU on every rank or by a PETSc KSP
over the ranks (``simulation.linear_solver``, fem.dynamics_solver).

MPI: the free nodes are numbered by their global index (PETSc's ownership order), each rank
contributes the rows it owns and an allreduce (vectors) or an allgather of the owned entries
(matrices) makes the arrays whole on every rank;
a Function is written from η on the local nodes, owned and ghost, with no communication.
The numbering differs between 1 and 2 ranks, so coordinates are not comparable across
rank counts, but everything derived from them (probes, energies, fields) is.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from flexcreep.fem import _compat
from flexcreep.fem.large_deformation import green_lagrange
from flexcreep.fem.nodal import NewtonFailure, on_every_rank
from flexcreep.fem.quadrature import QuadratureBridge, voigt_of_tensor, voigt_strain
from flexcreep.materials import tensors
from flexcreep.multibody.integrators import solve_linear

if TYPE_CHECKING:
    from flexcreep.fem.body import FlexibleBody


class NodalCoordinates:
    """The free displacement dofs of a body as global coordinates, replicated on every rank."""

    def __init__(self, body: FlexibleBody):
        V = body.V
        self.comm = body.comm
        index_map, bs = V.dofmap.index_map, V.dofmap.index_map_bs
        self.bs = bs
        n_owned, n_local = index_map.size_local, index_map.size_local + index_map.num_ghosts
        clamped = np.zeros(n_local, dtype=bool)
        clamped[body.joint_nodes] = True
        start = index_map.local_range[0]
        free = np.concatenate(self.comm.allgather(start + np.flatnonzero(~clamped[:n_owned])))
        self.nodes = free.size  # free nodes (ascending global index)
        self.n = bs * self.nodes
        # free position of every global node (−1: clamped), of the local nodes, and of the owned dofs
        self._position = np.full(index_map.size_global, -1, dtype=np.int64)
        self._position[free] = np.arange(self.nodes)
        local_position = self._position[index_map.local_to_global(np.arange(n_local, dtype=np.int32))]
        self._local_free = np.flatnonzero(local_position >= 0)
        self._local_index = local_position[self._local_free]
        owned = np.arange(n_owned * bs)
        self._owned_rows = self._coordinate(owned // bs + start, owned % bs)  # −1 where clamped

    def _coordinate(self, global_node: np.ndarray, component: np.ndarray) -> np.ndarray:
        """Coordinate index of (global node, component) dofs, −1 where the node is clamped."""
        position = self._position[global_node]
        return np.where(position >= 0, component * self.nodes + position, -1)

    def vector(self, b: PETSc.Vec) -> np.ndarray:
        """The free entries of an assembled vector (ghosts summed into owners), (n,) on every rank."""
        out = np.zeros(self.n)
        rows = self._owned_rows >= 0
        out[self._owned_rows[rows]] = b.array[rows]
        return self.comm.allreduce(out, op=MPI.SUM)

    def matrix(self, A: PETSc.Mat) -> scipy.sparse.csr_matrix:
        """The free block of an assembled matrix, sparse (n, n) on every rank."""
        indptr, columns, values = A.getValuesCSR()
        rows = np.repeat(self._owned_rows, np.diff(indptr))
        cols = self._coordinate(columns // self.bs, columns % self.bs)
        keep = (rows >= 0) & (cols >= 0)
        owned = (rows[keep], cols[keep], values[keep])
        parts = self.comm.allgather(owned) if self.comm.size > 1 else [owned]
        r, c, v = (np.concatenate(x) for x in zip(*parts))
        return scipy.sparse.csr_matrix((v, (r, c)), shape=(self.n, self.n))

    def write(self, eta: np.ndarray, out: fem.Function) -> fem.Function:
        """u = the displacement of coordinates η, written into ``out`` on this rank's nodes
        (owned and ghost; clamped nodes at 0)."""
        u = out.x.array.reshape(-1, self.bs)
        u[:] = 0.0
        u[self._local_free] = eta.reshape(self.bs, self.nodes)[:, self._local_index].T
        return out


def nodal_invariants(body: FlexibleBody, coordinates: NodalCoordinates):
    """The stiffness matrix on the free dofs (n, n) and the scalar mass m_ij = ∫N_i N_j dm
    over the free nodes of a nodal body (its ``coordinates``), sparse: its K and E (NodalCoupling)."""
    u, v = ufl.TrialFunction(body.V), ufl.TestFunction(body.V)
    # ∫ u_x v_x dm couples the x components only: its x block is m
    K, m = (assembled(coordinates, form) for form in (body.stiffness_form(), body.dm(u[0] * v[0])))
    nodes = coordinates.nodes
    return 0.5 * (K + K.T), m[:nodes, :nodes]


def assembled(coordinates: NodalCoordinates, form) -> scipy.sparse.csr_matrix:
    """The free block of a bilinear form's matrix, sparse (n, n) on every rank."""
    A = _compat.assemble_matrix(form, [], diagonal=0.0)
    matrix = coordinates.matrix(A)
    A.destroy()
    return matrix


def initial_stress_terms(body: FlexibleBody, bridge: NodalBridge, sigma0: np.ndarray | None, held: bool):
    """The linear part (K_σ0, f0) that an initial stress σ0 (at the points, element layout)
    adds to a nodal body's internal force from a point material (NodalInternalForce.linear):
    its geometric stiffness K_σ0 = ∫σ0 : (∇uᵀ∇v) dV (as the modal and the linear nodal body
    have it) and, where supports outside the model hold it (``held``), their reaction
    f0 = ∫Bᵀσ0 dV, else f0 = 0. None without σ0."""
    if sigma0 is None:
        return None
    u, v = ufl.TrialFunction(body.V), ufl.TestFunction(body.V)
    stiffness = assembled(bridge.coordinates, body.geometric_stiffness_form(body.initial_stress, u, v))
    reaction = bridge.modal_load(sigma0) if held else np.zeros(bridge.coordinates.n)
    return 0.5 * (stiffness + stiffness.T), reaction


class NodalBridge(QuadratureBridge):
    """The quadrature bridge of a nodal body: the same points, weights and positions, but no
    per-coordinate strain arrays (that would be B itself, dense): the strain of η is
    evaluated from its displacement, and the generalized force of a stress field and the
    reduced stiffness of a tangent are the assembled ∫Bᵀσ dV and ∫Bᵀ D B dV on the free dofs.

    ``kinematics = "large"``: the strain is the Green–Lagrange E(u) (fem.large_deformation,
    Voigt, engineering shear), the stress the second Piola–Kirchhoff S work-conjugate to it,
    so the force is ∫ S·δE dV with δE = ∂E/∂u[v] = sym(Fᵀ∇v) (B + B_L(u) of Eq. 48, over
    the undeformed body), and the tangent adds the stress stiffness ∫ S : ∇duᵀ∇v dV
    (:meth:`tangent_form`). Quadrature degree 4(p − 1) there, exact for the St Venant–
    Kirchhoff energy of P_p elements (E is of degree 2(p − 1))."""

    def __init__(
        self, body: FlexibleBody, coordinates: NodalCoordinates, degree: int | None = None, kinematics: str = "small"
    ):
        large = kinematics == "large"
        if degree is None and large:
            degree = 4 * (_compat.space_degree(body.V) - 1)
        super().__init__(body, degree)
        self.coordinates, self.large, self.depth = coordinates, large, body.depth
        self._u = fem.Function(body.V)
        ncomp = self.ncomp
        self._sigma = fem.Function(_compat.quadrature_space(body.mesh, self.degree, (ncomp,)))
        self._dxq = ufl.dx(
            domain=body.mesh, metadata={"quadrature_degree": self.degree, "quadrature_scheme": "default"}
        )
        v = ufl.TestFunction(body.V)
        self._load_form = body.depth * ufl.inner(self._sigma, self.strain_variation(v)) * self._dxq
        self._load = fem.form(self._load_form)
        strain = voigt_of_tensor(green_lagrange(self._u), body.dim) if large else voigt_strain(self._u, body.dim)
        self._strain = fem.Expression(strain, self.points)
        self._mesh, self._V = body.mesh, body.V
        self._tangent = fem.Function(_compat.quadrature_space(body.mesh, self.degree, (ncomp, ncomp)))
        self._jacobian = self.tangent_form(self._tangent)
        self._J = fem.petsc.create_matrix(self._jacobian)  # reassembled at every call

    def strain_variation(self, v):
        """δε of a test (or trial) function v in Voigt form: Bv, or δE = ∂E/∂u[v] at the
        bridge's displacement for large kinematics."""
        if self.large:
            return voigt_of_tensor(ufl.derivative(green_lagrange(self._u), self._u, v), self.dim)
        return voigt_strain(v, self.dim)

    def tangent_form(self, tangent: fem.Function):
        """The compiled tangent of the force ∫ σ·δε dV of a point tangent dσ/dε (a quadrature
        Function (ncomp, ncomp)): ∫ (D_t δε[du])·δε[v] dV, plus for large kinematics the stress
        stiffness of the bridge's current stress (UFL's derivative of the force at fixed S)."""
        v, du = ufl.TestFunction(self._V), ufl.TrialFunction(self._V)
        material = ufl.inner(ufl.dot(tangent, self.strain_variation(du)), self.strain_variation(v))
        form = self.depth * material * self._dxq
        if self.large:
            form += ufl.derivative(self._load_form, self._u, du)
        return fem.form(form)

    def _modal_strains(self, body, at_points, ncomp):
        return None

    @property
    def n_coordinates(self) -> int:
        return self.coordinates.n

    def modal_load(self, stress: np.ndarray) -> np.ndarray:
        """∫ Bᵀσ dV on the free dofs of a stress at the points (N, ncomp), (n,) on every rank
        (large kinematics: ∫ δEᵀS dV at the displacement of the last :meth:`strain`)."""
        array = self._sigma.x.array
        array[: stress.size] = stress.reshape(-1)  # owned cells first; ghost cells are never integrated
        array[stress.size :] = 0.0
        b = fem.petsc.assemble_vector(self._load)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        load = self.coordinates.vector(b)
        b.destroy()
        return load

    def modal_stiffness(self, D: np.ndarray) -> np.ndarray:
        """∫ Bᵀ D B dV on the free dofs of a tangent at the points (N, ncomp, ncomp), assembled,
        sparse (n, n) on every rank (symmetrised: D is)."""
        array = self._tangent.x.array
        array[: D.size] = D.reshape(-1)
        array[D.size :] = 0.0
        _compat.reassemble_matrix(self._J, self._jacobian, [], diagonal=0.0)
        K = self.coordinates.matrix(self._J)
        return 0.5 * (K + K.T)

    def strain(self, eta: np.ndarray) -> np.ndarray:
        """Total strain ε(u(η)) at the points, (N, ncomp)."""
        self.coordinates.write(eta, self._u)
        values = _compat.eval_expression(self._strain, self._mesh, self.cells)
        return np.asarray(values).reshape(self.n_points, self.ncomp)


def bridge_for(body, kinematics: str = "small") -> QuadratureBridge:
    """The quadrature bridge of a body: NodalBridge (of its ``kinematics``) where it keeps its
    nodal coordinates."""
    coordinates = getattr(body, "nodal", None)
    if coordinates is None:
        return QuadratureBridge(body)
    return NodalBridge(body, coordinates, kinematics=kinematics)


class NodalInternalForce:
    """The internal force of a body from a point material on the constitutive protocol
    (update / commit / revert of materials.material, e.g. materials.plastic_state.PlasticState):
    at coordinates η, f(η) = Φᵀ∫Bᵀσ(ε(Φη)) dV and its tangent Φᵀ∫Bᵀ D_t B dV Φ (what replaces
    K η and K in the body's equations: multibody.body.InternalForce), through its quadrature
    bridge's ``strain``, ``modal_load`` and ``modal_stiffness``: a nodal body's basis Φ is the
    identity on its free dofs (NodalBridge, assembled), a modal body's its modes and
    corrections (QuadratureBridge, sums over the points: the same force projected on the
    basis); on the bridge of large kinematics (NodalBridge), ε is the Green–Lagrange E, σ the
    second Piola–Kirchhoff S, B the B + B_L(η) of δE and the tangent adds the stress
    stiffness K_σ(S). Every call is a
    trial update from the committed state; ``commit(η)`` makes the state at an accepted step's
    η the committed one. ``layout``: the element's stress layout name ("plane_stress",
    "plane_strain", "3d").

    The energies are the point material's own, weighted and summed here: its stored energy
    density ``stored_energy()`` of the last trial [J/m³], and where it dissipates, its
    ``step_work(ε*ₙ)`` of the last trial (materials.plastic_state.PlasticState: the inelastic
    work σ̄·Δε_in, plastic and creep, added to ``dissipated`` [J], and the work the eigenstrain
    and a modulus change did on the stored energy; in plane strain with σ_zz and the thermal
    ε_zz). A material without ``step_work`` (an elastic one, or one that keeps its dissipation
    itself: coupling.creep_bodies) dissipates nothing here.

    ``thermal``: the body's temperature provider (coupling.eigenstrains.Eigenstrains, the one
    the modal path loads with), or None: at time t the point material takes the total strain
    ε(η), the thermal strain ε_th(t) (its ``thermal_strain`` in the layout's point components:
    in plane strain with its zz part) and the temperature T(t) at the points
    (``temperature_at``, e.g. for σ_y(T) and E(T)).

    A trial at time t runs the point material over the creep time window [t_c, t] from the
    committed time t_c (a creeping material: materials.plastic_state.PlasticState with
    ``creep``); of the dissipation, ``crept`` [J] is the creep part (the material's
    ``creep_share`` of each point's inelastic strain increment). ``heated`` [J] is the work that
    a temperature varying in time did on the stored energy (the material's ``step_work``, or
    without it −Σ w ½(σₙ + σₙ₊₁)·Δε_th: at a fixed η the mechanical strain, and with it the
    stored energy, changes by −Δε_th), and with E(T) the energy a change of the modulus stored
    or released.

    ``initial_strain``: ε0 of Eq. 39 at the points (element layout, engineering shear), an
    eigenstrain fixed in time that the material takes with the thermal one (σ0 is the
    material's own committed stress); not in plane strain, whose thermal strain has its zz
    part. ``linear``: (K0, f0), a linear part K0 η − f0 added to the force (its energy
    ½ηᵀK0η − f0ᵀη): the initial stress's geometric stiffness K_σ0 and, where σ0 is held by
    supports outside the model, their reaction f0 = ∫Bᵀσ0 dV. The committed state starts as
    the material's at η = 0 and t = 0 (σ0, and the thermal stress at t = 0)."""

    def __init__(
        self,
        body: FlexibleBody,
        bridge: QuadratureBridge,
        material,
        layout: str,
        thermal=None,
        initial_strain: np.ndarray | None = None,
        linear: tuple[np.ndarray, np.ndarray] | None = None,
    ):
        self.bridge, self.material = bridge, material
        self.initial_strain, self.linear = initial_strain, linear
        self.layout = tensors.stress_layout(layout)
        self.thermal = thermal
        self._point_thermal = layout == "plane_strain"  # the material keeps σ_zz: it takes ε_th,zz
        if self._point_thermal and initial_strain is not None:
            raise ValueError("NodalInternalForce: an initial strain is not available in plane strain")
        self._thermal_at: tuple[float, np.ndarray | None, np.ndarray | None] | None = None  # (t, ε_th, T)
        self.comm = body.comm
        self.dissipated = self.crept = self.heated = 0.0
        self._time = 0.0  # of the committed state
        self._committed_thermal: np.ndarray | None = None  # ε_th of the committed state (None: at _time)
        self._stress, _ = self._update(np.zeros(bridge.n_coordinates), 0.0)  # the committed σ
        self.material.revert()

    def _thermal(self, t: float) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(ε_th, T) at the points at time t (None, None without a temperature), once per time:
        the Newton iterations of a step share them."""
        if self.thermal is None:
            return None, None
        if self._thermal_at is None or self._thermal_at[0] != t:
            eps_th = self.thermal.thermal_strain(t, point=self._point_thermal)
            self._thermal_at = (t, eps_th, self.thermal.temperature_at(t))
        return self._thermal_at[1], self._thermal_at[2]

    def _update(self, eta: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(stress, tangent) of the trial state at η and time t."""
        eps_th, T = self._thermal(t)
        eigen = [e for e in (eps_th, self.initial_strain) if e is not None]
        eigenstrain = sum(eigen[1:], eigen[0]) if eigen else None
        return on_every_rank(self.comm, self.material.update, self.bridge.strain(eta), eigenstrain, self._time, t, T)

    def __call__(self, eta: np.ndarray, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(f(η), ∂f/∂η) of the trial state at η and time t."""
        stress, tangent = self._update(eta, t)
        force = self.bridge.modal_load(stress)  # first: a large body's stress stiffness takes this stress
        f, K = force, self.bridge.modal_stiffness(tangent)
        if self.linear is not None:
            K0, f0 = self.linear
            f, K = f + K0 @ eta - f0, K + K0
        return f, K

    def unloaded(self, eta: np.ndarray, t: float, steps: int = 4, rtol: float = 1e-9, max_iterations: int = 25):
        """η_r with f(η_r) = 0 at time t: the internal force f(η) of the state at ``eta`` taken
        off in ``steps`` equal parts, each by Newton on trials from the committed state (an
        elastic unloading leaves that state as it is). NewtonFailure if a part does not converge."""
        f0, _ = self(eta, t)
        self.material.revert()
        scale = max(np.abs(f0).max(), 1e-300)
        for part in range(steps - 1, -1, -1):
            target = (part / steps) * f0
            for _ in range(max_iterations):
                f, K = self(eta, t)
                self.material.revert()
                residual = f - target
                if np.abs(residual).max() <= rtol * scale:
                    break
                correction = solve_linear(K, residual)
                eta = eta - correction
                if np.abs(correction).max() <= 1e-13 * np.abs(eta).max():
                    break  # the round-off floor of internal forces far larger than their resultant
            else:
                raise NewtonFailure(
                    f"unloading to {part}/{steps} of the internal force did not converge in {max_iterations} "
                    f"iterations (|R|/|f| = {np.abs(residual).max() / scale:.3e})"
                )
        return eta

    def energy(self, eta: np.ndarray, t: float = 0.0) -> float:
        """The stored elastic energy ∫ W dV of the trial state at η and time t [J]."""
        self._update(eta, t)
        density = self.material.stored_energy()
        self.material.revert()
        stored = float(self.comm.allreduce(float(self.bridge.weights @ density), op=MPI.SUM))
        if self.linear is not None:
            K0, f0 = self.linear
            stored += float(0.5 * eta @ K0 @ eta - f0 @ eta)
        return stored

    @property
    def stress(self) -> np.ndarray:
        """The committed stress at the points [Pa], element layout (N, ncomp)."""
        return self._stress

    def commit(self, eta: np.ndarray, t: float = 0.0) -> None:
        """Commit the point state at the accepted η and time t, adding the step's dissipation
        and the work its temperature change did."""
        stress, _ = self._update(eta, t)
        creep_share = getattr(self.material, "creep_share", None)
        share = None if creep_share is None else creep_share()
        eps_th, _ = self._thermal(t)
        eps_th_0 = None
        if eps_th is not None:
            eps_th_0 = self._committed_thermal if self._committed_thermal is not None else self._thermal(self._time)[0]
            self._committed_thermal = eps_th
        w = self.bridge.weights
        if hasattr(self.material, "step_work"):
            inelastic, heat = (w * x for x in self.material.step_work(eps_th_0))
        else:
            inelastic, heat = np.zeros_like(w), np.zeros_like(w)
            if eps_th is not None:
                heat = -0.5 * w * np.einsum("pc,pc->p", stress + self._stress, eps_th - eps_th_0)
        self.material.commit()
        local = np.array([inelastic.sum(), 0.0 if share is None else inelastic @ share, heat.sum()])
        total, crept, heated = self.comm.allreduce(local, op=MPI.SUM)
        self.dissipated += float(total)
        self.crept += float(crept)
        self.heated += float(heated)
        self._stress, self._time = stress, t

    def snapshot(self) -> dict[str, np.ndarray]:
        """The committed point state and the dissipation so far (this rank's points)."""
        return {
            **self.material.snapshot(),
            "force_stress": self._stress,
            "dissipated": np.array(self.dissipated),
            "crept": np.array(self.crept),
            "heated": np.array(self.heated),
            "time": np.array(self._time),
            **({} if self._committed_thermal is None else {"force_thermal": self._committed_thermal}),
        }

    def restore(self, saved: dict[str, np.ndarray]) -> None:
        """Go on from a :meth:`snapshot`."""
        self.material.restore(saved)
        self._stress = np.array(saved["force_stress"])
        self.dissipated, self.crept, self.heated, self._time = (
            float(saved[k]) for k in ("dissipated", "crept", "heated", "time")
        )
        self._committed_thermal = np.array(saved["force_thermal"]) if "force_thermal" in saved else None
