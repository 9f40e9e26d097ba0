"""A flexible link as a finite-element body: UFL operators, SLEPc modes, invariants.

The body frame has its origin at the joint face (x = 0), which is clamped for the
modes (clamped-interface modes: the floating frame is attached at the joint).
``FlexibleBody.reduce(n)`` returns the plain-array :class:`ReducedBody` that the
multibody layer integrates; the body keeps its mode shapes as dolfinx Functions so
that outputs can rebuild the displacement field u = Φ η on the mesh.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc
from slepc4py import SLEPc

from flexcreep.fem import _compat
from flexcreep.fem.mesh import FACET_NAMES, JOINT_TAG, TIP_TAG, LinkGeometry, LinkMesh
from flexcreep.materials.elastic import IsotropicElastic
from flexcreep.materials.tensors import THREE_D, StressLayout, stress_layout
from flexcreep.materials.thermal import PropertyTable, thermal_strain
from flexcreep.multibody.loads import LoadSite
from flexcreep.multibody.reduced_body import ReducedBody
from flexcreep.multibody.stiffening import TIP_LOADS, UNIT_LOADS


@dataclass(frozen=True)
class BodyModel:
    """What the fem layer needs to know about a body besides its mesh."""

    geometry: LinkGeometry
    material: IsotropicElastic
    degree: int = 2  # Lagrange degree of the displacement space
    stress_state: str = "plane_stress"  # 2-D only: "plane_stress" or "plane_strain"
    tip_mass: float = 0.0  # [kg], smeared uniformly over the tip face
    # E(X) [Pa] at points (N, d) where the modulus varies over the body (e.g. E(T(X)) of an
    # E table); D(X) = E(X)/material.E · material.D. None: material.E everywhere.
    modulus: Callable[[np.ndarray], np.ndarray] | None = field(default=None, compare=False)
    alpha_table: PropertyTable | None = None  # instantaneous α(T); None: material.alpha


class FlexibleBody:
    def __init__(self, link: LinkMesh, model: BodyModel, name: str = "body"):
        self.name = name
        self.model = model
        self.mesh = link.mesh
        self.comm = self.mesh.comm
        self.dim = self.mesh.geometry.dim
        self.V = _compat.vector_space(self.mesh, model.degree)
        _compat.facet_integral_entities(self.mesh)
        facets = self.facet_tags = link.facet_tags
        joint_dofs = fem.locate_dofs_topological(self.V, self.dim - 1, facets.find(JOINT_TAG))
        zero = np.zeros(self.dim, dtype=PETSc.ScalarType)
        self.bcs = [fem.dirichletbc(zero, joint_dofs, self.V)]

        self.ds_tip = ufl.Measure("ds", domain=self.mesh, subdomain_data=facets)(TIP_TAG)
        self.dx = ufl.dx(domain=self.mesh)
        self.tip_area = self._scalar(fem.Constant(self.mesh, 1.0) * self.ds_tip)
        if self.tip_area <= 0:
            raise ValueError(f"body {name!r}: the mesh has no facets tagged 'tip' ({TIP_TAG})")
        # A 2-D body stands for a plate of the link's thickness: volumes carry that factor.
        self.depth = model.geometry.thickness if self.dim == 2 else 1.0
        self.X = ufl.SpatialCoordinate(self.mesh)
        self.modulus = None  # E(X) interpolated in the displacement degree, when it varies
        if model.modulus is not None:
            self.modulus = fem.Function(_compat.scalar_space(self.mesh, model.degree))
            self.modulus.interpolate(lambda x: model.modulus(x[: self.dim].T))
        self._modes: list[fem.Function] = []
        self.n_eigen = 0  # no modes yet: a rigid body (reduce(0) gives its exact inertia)
        self.omegas = np.zeros(0)
        self._energy = np.zeros((0, 0))

    # -- measures and forms ------------------------------------------------------------
    def _scalar(self, form) -> float:
        local = fem.assemble_scalar(fem.form(form))
        return self.comm.allreduce(local, op=MPI.SUM)

    def dm(self, integrand):
        """∫ integrand dm over the body: density × volume plus the smeared tip mass."""
        rho = self.model.material.density * self.depth
        form = rho * integrand * self.dx
        if self.model.tip_mass > 0:
            form = form + (self.model.tip_mass / self.tip_area) * integrand * self.ds_tip
        return form

    def strain(self, u):
        return ufl.sym(ufl.grad(u))

    def small_rotation(self, u):
        """½ curl u, the small rotation vector of a displacement (3 components; about z in 2-D)."""
        if self.dim == 3:
            return 0.5 * ufl.curl(u)
        return ufl.as_vector([0, 0, 0.5 * (u[1].dx(0) - u[0].dx(1))])

    @property
    def element_model(self) -> StressLayout:
        """The StressLayout of the elements: 3-D, or the 2-D stress state of the model."""
        return THREE_D if self.dim == 3 else stress_layout(self.model.stress_state, "stress_state")

    def stress_of_strain(self, eps):
        material = self.model.material
        lam, mu = material.lame_parameters(self.element_model)
        sigma = lam * ufl.tr(eps) * ufl.Identity(self.dim) + 2 * mu * eps
        return sigma if self.modulus is None else (self.modulus / material.E) * sigma

    def stress(self, u):
        return self.stress_of_strain(self.strain(u))

    def normal_eigenstress(self, strain):
        """σ* = D ε* of an isotropic normal eigenstrain ε* = strain·I (UFL scalar), e.g. the
        thermal strain: the stress a full constraint would carry; its load ∫ σ* : ε(v) is the
        paper's f_T (Eq. 12). Plane strain folds the out-of-plane part in: (1 + ν) strain."""
        factor = self.element_model.normal_factor(self.model.material.nu)
        return self.stress_of_strain(factor * strain * ufl.Identity(self.dim))

    def thermal_stress(self, delta_T):
        """σ_th of a temperature rise (UFL scalar) with the constant material.alpha."""
        return self.normal_eigenstress(self.model.material.alpha * delta_T)

    def thermal_strain(self, field, t: float = 0.0) -> fem.Function:
        """ε_th(T(X, t)) of a temperature field (α or the α table of the model, from the
        field's reference), interpolated in the displacement degree."""
        eps = fem.Function(_compat.scalar_space(self.mesh, self.model.degree))
        eps.interpolate(lambda x: thermal_strain(field(x[: self.dim].T, t), field.reference,
                                                 self.model.material.alpha, self.model.alpha_table))
        return eps

    def eigenstrain_load_form(self, sigma_star):
        """∫ σ* : ε(v) dV, the equivalent load of an eigenstress σ* = D ε* (Eq. 12)."""
        v = ufl.TestFunction(self.V)
        return self.depth * ufl.inner(sigma_star, self.strain(v)) * self.dx

    def stiffness_form(self):
        u, v = ufl.TrialFunction(self.V), ufl.TestFunction(self.V)
        return self.depth * ufl.inner(self.stress(u), self.strain(v)) * self.dx

    def mass_form(self):
        u, v = ufl.TrialFunction(self.V), ufl.TestFunction(self.V)
        return self.dm(ufl.inner(u, v))

    def vector(self, linear_form) -> PETSc.Vec:
        """Assembled right-hand side with ghosts summed into owners (ready for dot)."""
        b = fem.petsc.assemble_vector(fem.form(linear_form))
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        return b

    def gravity_form(self, g_body: np.ndarray):
        """Linear form of the body force of a body-frame gravity vector g [m/s^2]."""
        v = ufl.TestFunction(self.V)
        g = fem.Constant(self.mesh, np.asarray(g_body[: self.dim], dtype=PETSc.ScalarType))
        return self.dm(ufl.inner(g, v))

    def tip_average_form(self, component: int):
        """ℓ(v) = mean of v_component over the tip face (the tip probe)."""
        v = ufl.TestFunction(self.V)
        return v[component] / self.tip_area * self.ds_tip

    def solve_static(self, linear_form, bcs=None) -> fem.Function:
        """Full finite-element solution of K u = f for a load form, by LU (clamped joint
        unless other ``bcs`` are given)."""
        problem = fem.petsc.LinearProblem(
            self.stiffness_form(), linear_form, bcs=self.bcs if bcs is None else bcs,
            petsc_options={"ksp_type": "preonly", "pc_type": "lu", "pc_factor_mat_solver_type": "mumps"},
        )
        u = problem.solve()
        reason = problem.solver.getConvergedReason()
        if reason <= 0:
            raise RuntimeError(f"body {self.name!r}: static solve failed (KSP reason {reason})")
        return u

    def solve_static_vector(self, b: PETSc.Vec) -> fem.Function:
        """K u = b for an assembled load vector (clamped joint), by LU."""
        return self.static_responses([b])[0]

    def static_responses(self, loads) -> list[fem.Function]:
        """K u = f (clamped joint) for several loads, UFL linear forms or assembled vectors,
        with one LU factorisation."""
        K = _compat.assemble_matrix(self.stiffness_form(), self.bcs, diagonal=1.0)
        ksp = _compat.lu_solver(self.comm, f"flexcreep_{self.name}_static_")
        ksp.setOperators(K)
        responses = []
        try:
            for load in loads:
                rhs = load.copy() if isinstance(load, PETSc.Vec) else self.vector(load)
                fem.petsc.set_bc(rhs, self.bcs)
                u = fem.Function(self.V)
                ksp.solve(rhs, _compat.petsc_vec(u))
                reason = ksp.getConvergedReason()
                rhs.destroy()
                if reason <= 0:
                    raise RuntimeError(f"body {self.name!r}: static solve failed (KSP reason {reason})")
                u.x.scatter_forward()
                responses.append(u)
        finally:
            ksp.destroy()
            K.destroy()
        return responses

    def unit_load_form(self, state: str):
        """Linear form of a unit load state (multibody.stiffening names).

        Inertial states: the body force −(B X + b) per unit mass (tip mass included). Tip
        states act at the tip-face centre X_P = (L, 0, 0), where children attach: a unit
        force as the uniform traction e_c/A, a unit moment as the linear traction
        (e_c × r)/∫|e_c × r|² dA with r = X − X_P (beam theory's bending and torsion
        distributions; on a face symmetric about X_P it is a pure moment e_c about X_P)."""
        d = self.dim
        v = ufl.TestFunction(self.V)
        if state in UNIT_LOADS:
            B, b = UNIT_LOADS[state]
            if np.any(B[d:]) or np.any(B[:, d:]) or np.any(b[d:]):
                raise ValueError(f"body {self.name!r}: unit state {state!r} needs a 3-D body")
            B_c = fem.Constant(self.mesh, np.ascontiguousarray(B[:d, :d], dtype=PETSc.ScalarType))
            b_c = fem.Constant(self.mesh, np.asarray(b[:d], dtype=PETSc.ScalarType))
            return self.dm(-ufl.inner(ufl.dot(B_c, self.X) + b_c, v))
        if state not in TIP_LOADS:
            raise ValueError(f"unit load state {state!r} is not one of {sorted(UNIT_LOADS) + sorted(TIP_LOADS)}")
        kind, c = TIP_LOADS[state]
        if c >= d and kind == "force" or c < 2 and d == 2 and kind == "moment":
            raise ValueError(f"body {self.name!r}: unit state {state!r} needs a 3-D body")
        if kind == "force":
            return self.tip_average_form(c)
        r = [self.X[a] - (self.model.geometry.length if a == 0 else 0.0) for a in range(d)]
        if d == 2:  # ẑ × r in the plane
            traction = ufl.as_vector([-r[1], r[0]])
        else:
            e = np.eye(3)[c]
            traction = ufl.as_vector([e[(a + 1) % 3] * r[(a + 2) % 3] - e[(a + 2) % 3] * r[(a + 1) % 3]
                                      for a in range(3)])
        inertia = self._scalar(ufl.inner(traction, traction) * self.ds_tip)
        return ufl.inner(traction, v) / inertia * self.ds_tip

    def tip_average(self, u: fem.Function) -> np.ndarray:
        """Mean displacement of the tip face (3 components, zero z in 2-D)."""
        tip = np.zeros(3)
        for a in range(self.dim):
            tip[a] = self._scalar(u[a] / self.tip_area * self.ds_tip)
        return tip

    # -- modes ---------------------------------------------------------------------------
    def compute_modes(self, n: int) -> np.ndarray:
        """Clamped-interface eigenmodes (M-normalised) by SLEPc shift-invert about 0; n = 0
        leaves a rigid body (no eigenproblem)."""
        if n == 0:
            self._modes, self.n_eigen = [], 0
            self._finish_basis()
            return self.omegas
        K = _compat.assemble_matrix(self.stiffness_form(), self.bcs, diagonal=1.0)
        M = _compat.assemble_matrix(self.mass_form(), self.bcs, diagonal=0.0)
        eps = SLEPc.EPS().create(self.comm)
        eps.setOptionsPrefix(f"flexcreep_{self.name}_modes_")
        eps.setOperators(K, M)
        eps.setProblemType(SLEPc.EPS.ProblemType.GHEP)
        eps.setDimensions(nev=n)
        eps.setTarget(0.0)
        eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_REAL)
        eps.setTolerances(tol=1e-12, max_it=500)
        st = eps.getST()
        st.setType(SLEPc.ST.Type.SINVERT)
        ksp = st.getKSP()
        ksp.setType("preonly")
        pc = ksp.getPC()
        pc.setType("lu")
        pc.setFactorSolverType("mumps")
        eps.setFromOptions()
        eps.solve()
        nconv = eps.getConverged()
        if nconv < n:
            raise RuntimeError(
                f"body {self.name!r}: SLEPc converged {nconv} of {n} requested modes "
                f"(reason {eps.getConvergedReason()}); use fewer modes or a finer mesh"
            )
        pairs = []
        for i in range(nconv):
            mode = fem.Function(self.V)
            lam = eps.getEigenpair(i, _compat.petsc_vec(mode)).real
            pairs.append((lam, mode))
        eps.destroy()
        pairs.sort(key=lambda p: p[0])
        pairs = pairs[:n]
        if pairs[0][0] <= 0:
            raise RuntimeError(f"body {self.name!r}: non-positive eigenvalue {pairs[0][0]:.3e}")
        self._modes = []
        for _, mode in pairs:
            mode.x.scatter_forward()
            self._modes.append(self._fix_sign(mode))
        self.n_eigen = n
        self._finish_basis()
        return self.omegas[:n]

    def add_static_corrections(self, load_forms) -> int:
        """Append to the basis the static responses K⁻¹f of the given loads (UFL forms or
        assembled vectors; clamped),
        M-orthonormalised against it (Gram–Schmidt, twice). A modal basis of vibration
        modes misses the deformation of loads such as eigenstrains (e.g. the lateral
        thermal expansion of a link); one correction vector per load makes the quasi-static
        response to it exact. Returns how many were added (a load already spanned adds none)."""
        M = _compat.assemble_matrix(self.mass_form(), self.bcs, diagonal=0.0)
        work = M.createVecLeft()
        added = 0
        for u in self.static_responses(load_forms):
            vec = _compat.petsc_vec(u)
            M.mult(vec, work)
            initial = np.sqrt(vec.dot(work))
            for _ in range(2):
                M.mult(vec, work)
                for phi in [_compat.petsc_vec(m) for m in self._modes]:
                    vec.axpy(-phi.dot(work), phi)
            M.mult(vec, work)
            norm = np.sqrt(vec.dot(work))
            if norm <= 1e-8 * initial:
                continue
            vec.scale(1.0 / norm)
            u.x.scatter_forward()
            self._modes.append(u)
            added += 1
        self._finish_basis()
        return added

    def _finish_basis(self) -> None:
        """Reduced stiffness and Rayleigh quotients of the current basis. Frequencies are
        quotients of the assembled energies: quadratic in the eigenvector error and free of
        the cancellation in K x (which costs eps·cond(K))."""
        self._energy = self.modal_matrix(self.stiffness_form)
        mass = self.modal_matrix(self.mass_form)
        self.omegas = np.sqrt(np.diag(self._energy) / np.diag(mass))

    def modal_matrix(self, bilinear) -> np.ndarray:
        """[a(φ_k, φ_l)] over the modes, each entry assembled as a scalar form (symmetric a).

        Integrating the energy density pointwise keeps full relative accuracy even where
        the matrix K is ill-conditioned (slender links), unlike Φᵀ(K Φ)."""
        f, g = fem.Function(self.V), fem.Function(self.V)
        u, v = ufl.TrialFunction(self.V), ufl.TestFunction(self.V)
        form = fem.form(ufl.replace(bilinear(), {u: f, v: g}))
        n = len(self._modes)
        A = np.zeros((n, n))
        for k in range(n):
            f.x.array[:] = self._modes[k].x.array
            for l in range(k, n):
                g.x.array[:] = self._modes[l].x.array
                A[k, l] = A[l, k] = self.comm.allreduce(fem.assemble_scalar(form), op=MPI.SUM)
        return A

    def _fix_sign(self, mode: fem.Function) -> fem.Function:
        """Deterministic sign: the tip-averaged displacement's largest component is positive."""
        tip = np.array([self.vector(self.tip_average_form(a)).dot(_compat.petsc_vec(mode)) for a in range(self.dim)])
        if tip[np.argmax(np.abs(tip))] < 0:
            _compat.petsc_vec(mode).scale(-1.0)
            mode.x.scatter_forward()
        return mode

    @property
    def modes(self) -> list[fem.Function]:
        return self._modes

    # -- reduction -----------------------------------------------------------------------
    def project(self, b: PETSc.Vec) -> np.ndarray:
        """Φᵀ b for an assembled vector b (global dot products)."""
        return np.array([b.dot(_compat.petsc_vec(phi)) for phi in self._modes])

    def geometric_stiffnesses(self, states) -> dict[str, np.ndarray]:
        """Reduced K_σ of unit load states (see multibody.stiffening): the static stress σ_j
        of each, then K_σj[k,l] = ∫ σ_j : (∇φ_kᵀ ∇φ_l) dV."""
        states = list(states)
        responses = self.static_responses([self.unit_load_form(s) for s in states])
        return {state: self.stress_stiffness(u) for state, u in zip(states, responses)}

    def stress_stiffness(self, u: fem.Function) -> np.ndarray:
        """Reduced geometric stiffness ∫ σ(u) : (∇φ_kᵀ ∇φ_l) dV of the stress of a displacement."""
        sigma = self.stress(u)

        def form():
            trial, test = ufl.TrialFunction(self.V), ufl.TestFunction(self.V)
            return self.depth * ufl.inner(ufl.dot(ufl.grad(trial), sigma), ufl.grad(test)) * self.dx

        return self.modal_matrix(form)

    def reduce(self, n: int, stiffening_states: tuple[str, ...] = ()) -> ReducedBody:
        """Modes plus inertia invariants, reduced stiffness, probe maps and the K_σ of the
        requested unit load states (see ReducedBody)."""
        if self.n_eigen != n:
            self.compute_modes(n)
        n = len(self._modes)  # eigenmodes and any static corrections
        d = self.dim
        X = self.X
        v = ufl.TestFunction(self.V)
        u = ufl.TrialFunction(self.V)
        vecs = [_compat.petsc_vec(phi) for phi in self._modes]

        mass = self._scalar(self.dm(fem.Constant(self.mesh, 1.0)))
        S = np.zeros(3)
        J = np.zeros((3, 3))
        C = np.zeros((3, n))
        D = np.zeros((3, 3, n))
        E = np.zeros((3, 3, n, n))
        for a in range(d):
            S[a] = self._scalar(self.dm(X[a]))
            C[a] = self.project(self.vector(self.dm(v[a])))
            for b in range(d):
                J[a, b] = self._scalar(self.dm(X[a] * X[b]))
                D[a, b] = self.project(self.vector(self.dm(X[a] * v[b])))
                Mab = _compat.assemble_matrix(self.dm(u[b] * v[a]), [], diagonal=0.0)
                work = Mab.createVecLeft()
                for l, phi_l in enumerate(vecs):
                    Mab.mult(phi_l, work)  # (M_ab Φ_l)_i = ∫ φ_i[a] Φ_l[b]
                    E[a, b, :, l] = [phi_k.dot(work) for phi_k in vecs]
        Kr = self._energy

        tip = np.zeros((3, n))
        for a in range(d):
            tip[a] = self.project(self.vector(self.tip_average_form(a)))
        rotation = np.zeros((3, n))  # tip-face mean of the small rotation ½ curl u
        for a in range(3):
            if d == 3 or a == 2:
                rotation[a] = self.project(self.vector(self.small_rotation(v)[a] / self.tip_area * self.ds_tip))
        return ReducedBody(
            name=self.name, mass=mass, S=S, J=J, C=C, D=D, E=E, K=Kr, omegas=self.omegas.copy(),
            n_corrections=len(self._modes) - self.n_eigen,
            probes={"tip": tip, "tip_rotation": rotation},
            K_sigma=self.geometric_stiffnesses(stiffening_states),
        )

    def load_site(self, where, name: str) -> LoadSite:
        """Where a load acts or a child attaches (multibody.loads), for the current basis: ``"body"``
        (the whole volume: centroid, volume means of Φ and ½ curl Φ), a facet group by name
        (``"tip"``, ``"joint"``) or tag number (centroid, facet means), or a point [x, y, z] of
        the body frame (Φ and ½ curl Φ there, averaged over the cells that hold it). ``name``:
        the scene field, for errors."""
        if isinstance(where, list):
            return self._point_site(np.asarray(where, dtype=float), name)
        measure, size, forces, moments = self._region(where, name)
        n = len(self._modes)
        point, displacement, turn = np.zeros(3), np.zeros((3, n)), np.zeros((3, n))
        for a, form in enumerate(forces):
            point[a] = self._scalar(self.X[a] * measure) / size
            displacement[a] = self.project(self.vector(form))
        for a, form in zip([0, 1, 2] if self.dim == 3 else [2], moments):
            turn[a] = self.project(self.vector(form))
        return LoadSite(point, displacement, turn)

    def region_unit_loads(self, where, name: str) -> tuple[list, list]:
        """Linear forms of a unit force per component spread uniformly over ``"body"`` or a
        facet group (∫ v_a dV / V, or over the facets), and of a unit moment per component
        spread as a uniform couple density (∫ (½ curl v)_a / V; about z only in 2-D): their
        projections on the modes are the site's mean maps (load_site), their static responses
        the correction vectors of `modes.corrections = ["loads"]`."""
        return self._region(where, name)[2:]

    def _region(self, where, name: str):
        """(measure, its size, unit force forms, unit moment forms) of region_unit_loads."""
        measure = self.dx if where == "body" else self.facet_measure(where, name)
        size = self._scalar(fem.Constant(self.mesh, 1.0) * measure)
        v = ufl.TestFunction(self.V)
        rotation = self.small_rotation(v)
        forces = [v[a] / size * measure for a in range(self.dim)]
        moments = [rotation[a] / size * measure for a in ([0, 1, 2] if self.dim == 3 else [2])]
        return measure, size, forces, moments

    def facet_measure(self, group, name: str):
        """The ds measure of a facet group (name or tag number); a ValueError naming the field
        ``name`` if the mesh tags no facet with it."""
        tag = FACET_NAMES.get(group, group)
        if not isinstance(tag, int):
            raise ValueError(f"{name} = {group!r} is not allowed: need 'body', a facet group "
                             f"({', '.join(FACET_NAMES)} or a tag number) or a point [x, y, z]")
        ds = ufl.Measure("ds", domain=self.mesh, subdomain_data=self.facet_tags)(tag)
        if not self._scalar(fem.Constant(self.mesh, 1.0) * ds) > 0:
            raise ValueError(f"{name} = {group!r}: body {self.name!r}'s mesh has no facets tagged {tag}")
        return ds

    def _point_site(self, X: np.ndarray, name: str) -> LoadSite:
        """Φ and ½ curl Φ (interpolated exactly into discontinuous Lagrange of one degree
        less) at X, averaged over the owned cells that contain it on every rank (so 2 ranks
        give the serial value where X lies on a cell boundary)."""
        cells = _compat.owned_cells_at(self.mesh, X)
        found = self.comm.allreduce(len(cells), op=MPI.SUM)
        if found == 0:
            raise ValueError(f"{name} = {X.tolist()} is not a point of body {self.name!r} (outside its mesh)")
        n, d = len(self._modes), self.dim
        displacement, turn = np.zeros((3, n)), np.zeros((3, n))
        mode = fem.Function(self.V)
        rows = [0, 1, 2] if d == 3 else [2]
        w = fem.Function(_compat.discontinuous_space(self.mesh, self.model.degree - 1, len(rows)))
        rotation = self.small_rotation(mode)
        expr = rotation if d == 3 else rotation[2]
        points = np.tile(X, (len(cells), 1))
        for k, phi in enumerate(self._modes):
            mode.x.array[:] = phi.x.array
            _compat.interpolate_expression(w, expr)
            if len(cells):
                displacement[:d, k] = mode.eval(points, cells).reshape(len(cells), d).sum(axis=0)
                turn[rows, k] = w.eval(points, cells).reshape(len(cells), len(rows)).sum(axis=0)
        displacement = self.comm.allreduce(displacement, op=MPI.SUM) / found
        turn = self.comm.allreduce(turn, op=MPI.SUM) / found
        return LoadSite(X.copy(), displacement, turn)

    def displacement(self, eta: np.ndarray, out: fem.Function) -> fem.Function:
        """u = Φ η written into ``out`` (a Function on self.V)."""
        vec = _compat.petsc_vec(out)
        vec.set(0.0)
        for coeff, phi in zip(eta, self._modes):
            vec.axpy(float(coeff), _compat.petsc_vec(phi))
        out.x.scatter_forward()
        return out
