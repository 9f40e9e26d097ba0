"""A flexible link as a finite-element body: UFL operators, SLEPc modes, invariants.

The body frame has its origin at the joint face (x = 0), which is clamped for the
modes (clamped-interface modes: the floating frame is attached at the joint).
``FlexibleBody.reduce(n)`` returns the plain-array :class:`ReducedBody` that the
multibody layer integrates; the body keeps its mode shapes as dolfinx Functions so
that outputs can rebuild the displacement field u = Φ η on the mesh. A body that keeps its
nodal coordinates (``keep_nodal_coordinates``, fem.nodal_body) reduces to the identity basis
on its free dofs instead: the same record, with the full mesh's inertia and stiffness.
"""

from __future__ import annotations

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc
from slepc4py import SLEPc

from flexcreep.fem import _compat
from flexcreep.fem.mesh import FACET_NAMES, JOINT_TAG, TIP_TAG, BodyModel, LinkMesh
from flexcreep.fem.nodal_body import NodalCoordinates, assembled, nodal_invariants
from flexcreep.fem.quadrature import tensor_of_voigt, voigt_stress
from flexcreep.materials.elastic import IsotropicElastic
from flexcreep.materials.tensors import THREE_D, StressLayout, stress_layout
from flexcreep.materials.thermal import thermal_strain
from flexcreep.multibody.loads import LoadSite
from flexcreep.multibody.reduced_body import NodalCoupling, ReducedBody
from flexcreep.multibody.stiffening import TIP_LOADS, UNIT_LOADS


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
        self.joint_nodes = fem.locate_dofs_topological(
            self.V, self.dim - 1, facets.find(JOINT_TAG)
        )  # local, ghosts too
        zero = np.zeros(self.dim, dtype=PETSc.ScalarType)
        self.bcs = [fem.dirichletbc(zero, self.joint_nodes, self.V)]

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
        # The Voigt stiffness of an anisotropic material (orthotropic ply, laminate); None: isotropic (Lamé form)
        self.voigt_D = None
        if not isinstance(model.material, IsotropicElastic):
            self.voigt_D = fem.Constant(
                self.mesh, np.asarray(model.material.D(self.element_model), dtype=PETSc.ScalarType)
            )
        # σ0 of the initial state (Eq. 39) on the mesh: the stress of K's geometric part K_σ0
        self.initial_stress = None
        state = model.initial_state
        if state is not None and state.stress is not None:
            self.initial_stress = tensor_of_voigt(
                self.point_field(lambda X: state.initial_stress(self.element_model, X)), self.dim
            )
        self.integrity = None  # 1 − ω at the quadrature points of dx_elastic, once damaged (degrade)
        self.dx_elastic = self.dx  # the measure of the forms that hold the elastic stiffness
        self._modes: list[fem.Function] = []
        self._operators: dict[str, PETSc.Mat] = {}  # assembled K and M, kept until reduce() ends
        self._stiffness_solver = None  # one LDLᵀ factorisation of K for the modes and every static response
        self.n_eigen = 0  # no modes yet: a rigid body (reduce(0) gives its exact inertia)
        self.omegas = np.zeros(0)
        self._energy = np.zeros((0, 0))  # modal stiffness and (diagonal) mass of the basis
        self._modal_mass = np.zeros((0, 0))
        self.nodal: NodalCoordinates | None = None  # a body on its full coordinates (keep_nodal_coordinates)

    def keep_nodal_coordinates(self) -> None:
        """Reduce to the free nodal displacements instead of the modes (fem.nodal_body); any
        modes computed stay for the record (their frequencies)."""
        self.nodal = NodalCoordinates(self)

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
        """σ = D ε, the body's linear elastic law (UFL): Lamé's form of an isotropic material
        (scaled by E(X)/E where the modulus varies), else the constant Voigt D of its
        orthotropic ply or laminate. The one law of K, f_T, K_σ and the static responses."""
        if self.voigt_D is not None:
            return voigt_stress(self.voigt_D, eps, self.dim)
        material = self.model.material
        lam, mu = material.lame_parameters(self.element_model)
        sigma = lam * ufl.tr(eps) * ufl.Identity(self.dim) + 2 * mu * eps
        if self.integrity is not None:
            sigma = self.integrity * sigma
        return sigma if self.modulus is None else (self.modulus / material.E) * sigma

    def degrade(self, integrity: np.ndarray, degree: int) -> None:
        """Make the elastic stiffness (1 − ω) D: ``integrity`` holds 1 − ω at this rank's points
        of the quadrature rule of ``degree`` (the QuadratureBridge order: owned cells, then their
        points). From then on the forms of the stiffness, the eigenstrain loads and the geometric
        stiffness integrate with that rule; K, M and the factorisation are freed, so the next
        modes and static responses are those of the degraded body."""
        if self.integrity is None:
            self.integrity = fem.Function(_compat.quadrature_space(self.mesh, degree, ()))
            self.integrity_degree = degree
            metadata = {"quadrature_degree": degree, "quadrature_scheme": "default"}
            self.dx_elastic = ufl.dx(domain=self.mesh, metadata=metadata)
        elif degree != self.integrity_degree:
            raise ValueError(f"body {self.name!r}: degrade(degree = {degree}) after degree {self.integrity_degree}")
        values = self.integrity.x.array
        values[: integrity.size] = integrity
        values[integrity.size :] = 1.0  # ghost cells: never integrated
        self.release_operators()

    def stress(self, u):
        return self.stress_of_strain(self.strain(u))

    def normal_eigenstress(self, strain):
        """σ* = D ε* of an isotropic normal eigenstrain ε* = strain·I (UFL scalar), e.g. the
        thermal strain: the stress a full constraint would carry; its load ∫ σ* : ε(v) is the
        paper's f_T (Eq. 12). Plane strain folds the out-of-plane part in: (1 + ν) strain."""
        factor = self.element_model.normal_factor(self.model.material.nu)
        return self.stress_of_strain(factor * strain * ufl.Identity(self.dim))

    def thermal_stress(self, delta_T):
        """σ_th of a temperature rise (UFL scalar) with the constant material.alpha, or the
        expansion vector of an anisotropic material (α₁, α₂, α₃ turned as a strain)."""
        if self.voigt_D is not None:
            expansion = fem.Constant(self.mesh, self.model.material.expansion(self.element_model))
            return tensor_of_voigt(ufl.dot(self.voigt_D, delta_T * expansion), self.dim)
        return self.normal_eigenstress(self.model.material.alpha * delta_T)

    def thermal_eigenstress(self, field, t: float = 0.0):
        """σ_th of a temperature field at time t: of its ε_th (α or the α table) for an
        isotropic material, of its rise T − T_ref for an anisotropic one."""
        if self.voigt_D is None:
            return self.normal_eigenstress(self.thermal_strain(field, t))
        rise = fem.Function(_compat.scalar_space(self.mesh, self.model.degree))
        rise.interpolate(lambda x: field(x[: self.dim].T, t) - field.reference)
        return self.thermal_stress(rise)

    def thermal_strain(self, field, t: float = 0.0) -> fem.Function:
        """ε_th(T(X, t)) of a temperature field (α or the α table of the model, from the
        field's reference), interpolated in the displacement degree."""
        eps = fem.Function(_compat.scalar_space(self.mesh, self.model.degree))
        eps.interpolate(
            lambda x: thermal_strain(
                field(x[: self.dim].T, t), field.reference, self.model.material.alpha, self.model.alpha_table
            )
        )
        return eps

    def point_field(self, values) -> fem.Function:
        """A field of the element layout's components, (N, d) points → (N, n) values,
        interpolated into discontinuous Lagrange of the displacement degree."""
        n = self.element_model.n
        f = fem.Function(_compat.discontinuous_space(self.mesh, self.model.degree, n))
        f.interpolate(lambda x: np.ascontiguousarray(values(x[: self.dim].T).T))
        return f

    def initial_state_stress(self):
        """D ε0 − σ0 (UFL; σ0 only where it loads the body): the eigenstress of the initial
        state, whose load ∫ (D ε0 − σ0) : ε(v) dV is the linearised Eq. 39's (None: no load)."""
        state = self.model.initial_state
        terms = []
        if state.strain is not None:
            layout = self.element_model
            eps = self.point_field(lambda X: state.eigenstrain(layout, self.model.material.nu, X))
            half = [0.5 if c[0] != c[1] else 1.0 for c in layout.components]  # engineering shear to tensor
            terms.append(
                self.stress_of_strain(
                    tensor_of_voigt(ufl.as_vector([h * eps[i] for i, h in enumerate(half)]), self.dim)
                )
            )
        if self.initial_stress is not None and state.stress_load:
            terms.append(-self.initial_stress)
        return sum(terms[1:], terms[0]) if terms else None

    def eigenstrain_load_form(self, sigma_star):
        """∫ σ* : ε(v) dV, the equivalent load of an eigenstress σ* = D ε* (Eq. 12)."""
        v = ufl.TestFunction(self.V)
        return self.depth * ufl.inner(sigma_star, self.strain(v)) * self.dx_elastic

    def stiffness_form(self):
        """K, and K_σ0 of the initial stress where there is one (linearised about it)."""
        u, v = ufl.TrialFunction(self.V), ufl.TestFunction(self.V)
        form = self.depth * ufl.inner(self.stress(u), self.strain(v)) * self.dx_elastic
        if self.initial_stress is not None:
            form = form + self.geometric_stiffness_form(self.initial_stress, u, v)
        return form

    def geometric_stiffness_form(self, sigma, u, v):
        """∫ σ : (∇uᵀ ∇v) dV, the stress stiffness of a stress state σ (Eqs. 49–51)."""
        return self.depth * ufl.inner(ufl.dot(ufl.grad(u), sigma), ufl.grad(v)) * self.dx_elastic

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
            self.stiffness_form(),
            linear_form,
            bcs=self.bcs if bcs is None else bcs,
            petsc_options={"ksp_type": "preonly", "pc_type": "lu", "pc_factor_mat_solver_type": "mumps"},
        )
        u = problem.solve()
        reason = problem.solver.getConvergedReason()
        if reason <= 0:
            raise RuntimeError(f"body {self.name!r}: static solve failed (KSP reason {reason})")
        return u

    def solve_static_vector(self, b: PETSc.Vec) -> fem.Function:
        """K u = b for an assembled load vector (clamped joint), by the body's LDLᵀ of K."""
        return self.static_responses([b])[0]

    def static_responses(self, loads) -> list[fem.Function]:
        """K u = f (clamped joint) for several loads, UFL linear forms or assembled vectors,
        with the body's one LDLᵀ factorisation of K (that of the modes)."""
        ksp = self.stiffness_solver()
        responses = []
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
        return responses

    def operator(self, name: str) -> PETSc.Mat:
        """The assembled stiffness ("K", 1 on the clamped diagonal) or mass ("M", 0 there),
        assembled once and kept until reduce() ends."""
        if name not in self._operators:
            form, diagonal = {"K": (self.stiffness_form, 1.0), "M": (self.mass_form, 0.0)}[name]
            self._operators[name] = _compat.assemble_matrix(form(), self.bcs, diagonal=diagonal)
        return self._operators[name]

    def stiffness_solver(self) -> PETSc.KSP:
        """The LDLᵀ factorisation of the symmetric K (MUMPS), made once: the shift-invert of
        the modes and every static response use it; freed with the operators when reduce() ends."""
        if self._stiffness_solver is None:
            ksp = _compat.lu_solver(self.comm, f"flexcreep_{self.name}_static_", symmetric=True)
            ksp.setOperators(self.operator("K"))
            ksp.setUp()
            self._stiffness_solver = ksp
        return self._stiffness_solver

    def release_operators(self) -> None:
        """Free K, M and the factorisation (the memory of a 3-D body's set-up); they are
        made again if a later call needs them."""
        if self._stiffness_solver is not None:
            self._stiffness_solver.destroy()
            self._stiffness_solver = None
        for A in self._operators.values():
            A.destroy()
        self._operators = {}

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
        if (c >= d and kind == "force") or (c < 2 and d == 2 and kind == "moment"):
            raise ValueError(f"body {self.name!r}: unit state {state!r} needs a 3-D body")
        if kind == "force":
            return self.tip_average_form(c)
        r = [self.X[a] - (self.model.geometry.length if a == 0 else 0.0) for a in range(d)]
        if d == 2:  # ẑ × r in the plane
            traction = ufl.as_vector([-r[1], r[0]])
        else:
            e = np.eye(3)[c]
            traction = ufl.as_vector(
                [e[(a + 1) % 3] * r[(a + 2) % 3] - e[(a + 2) % 3] * r[(a + 1) % 3] for a in range(3)]
            )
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
        eps = SLEPc.EPS().create(self.comm)
        eps.setOptionsPrefix(f"flexcreep_{self.name}_modes_")
        eps.setOperators(self.operator("K"), self.operator("M"))
        eps.setProblemType(SLEPc.EPS.ProblemType.GHEP)
        eps.setDimensions(nev=n)
        eps.setTarget(0.0)
        eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_REAL)
        eps.setTolerances(tol=1e-12, max_it=500)
        st = eps.getST()
        st.setType(SLEPc.ST.Type.SINVERT)  # about 0: the operator K⁻¹ M, through the body's LDLᵀ of K
        st.setKSP(self.stiffness_solver())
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
        st.setKSP(PETSc.KSP().create(self.comm))  # destroying the EPS resets its KSP: keep the LDLᵀ of K
        eps.destroy()
        pairs.sort(key=lambda p: p[0])
        pairs = pairs[:n]
        if pairs[0][0] <= 0:
            buckled = (
                " (the initial stress buckles it: K + K_σ0 is not positive definite)"
                if self.initial_stress is not None
                else ""
            )
            raise RuntimeError(f"body {self.name!r}: non-positive eigenvalue {pairs[0][0]:.3e}{buckled}")
        self._modes = []
        tip_maps = [self.vector(self.tip_average_form(a)) for a in range(self.dim)]
        for _, mode in pairs:
            mode.x.scatter_forward()
            self._modes.append(self._fix_sign(mode, tip_maps))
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
        M = self.operator("M")
        work = M.createVecLeft()
        kept = len(self._modes)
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
        self._finish_basis(kept)
        return added

    def _finish_basis(self, kept: int = 0) -> None:
        """Reduced stiffness and Rayleigh quotients of the current basis, whose first ``kept``
        vectors are those of the last call (their entries are kept). Frequencies are
        quotients of the assembled energies: quadratic in the eigenvector error and free of
        the cancellation in K x (which costs eps·cond(K))."""
        self._energy = self.modal_matrix(self.stiffness_form, self._energy[:kept, :kept])
        self._modal_mass = self.modal_matrix(self.mass_form, self._modal_mass[:kept, :kept], diagonal=True)
        self.omegas = np.sqrt(np.diag(self._energy) / np.diag(self._modal_mass))

    def modal_matrix(self, bilinear, known: np.ndarray | None = None, diagonal: bool = False) -> np.ndarray:
        """[a(φ_k, φ_l)] over the modes, each entry assembled as a scalar form (symmetric a);
        ``known``: the matrix of the leading modes, taken as it is; ``diagonal``: the diagonal
        entries only (zeros elsewhere).

        Integrating the energy density pointwise keeps full relative accuracy even where
        the matrix K is ill-conditioned (slender links), unlike Φᵀ(K Φ)."""
        f, g = fem.Function(self.V), fem.Function(self.V)
        u, v = ufl.TrialFunction(self.V), ufl.TestFunction(self.V)
        form = fem.form(ufl.replace(bilinear(), {u: f, v: g}))
        n = len(self._modes)
        m = 0 if known is None else len(known)
        A = np.zeros((n, n))
        A[:m, :m] = known
        for k in range(n):
            f.x.array[:] = self._modes[k].x.array
            for l in range(max(k, m), k + 1 if diagonal else n):
                g.x.array[:] = self._modes[l].x.array
                A[k, l] = A[l, k] = self.comm.allreduce(fem.assemble_scalar(form), op=MPI.SUM)
        return A

    def _fix_sign(self, mode: fem.Function, tip_maps: list[PETSc.Vec]) -> fem.Function:
        """Deterministic sign: the tip-averaged displacement (assembled tip_average_form per
        component in ``tip_maps``) has its largest component positive."""
        tip = np.array([b.dot(_compat.petsc_vec(mode)) for b in tip_maps])
        if tip[np.argmax(np.abs(tip))] < 0:
            _compat.petsc_vec(mode).scale(-1.0)
            mode.x.scatter_forward()
        return mode

    @property
    def basis_stiffness(self) -> np.ndarray:
        """ΦᵀKΦ of the current basis (eigenmodes and corrections)."""
        return self._energy

    @property
    def modes(self) -> list[fem.Function]:
        return self._modes

    @property
    def n_coordinates(self) -> int:
        """Elastic coordinates of reduce(): the eigenmodes and corrections, or the free dofs."""
        return len(self._modes) if self.nodal is None else self.nodal.n

    # -- reduction -----------------------------------------------------------------------
    def project(self, b: PETSc.Vec) -> np.ndarray:
        """Φᵀ b for an assembled vector b (global dot products); a nodal body's free entries of b."""
        if self.nodal is not None:
            return self.nodal.vector(b)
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
            return self.geometric_stiffness_form(sigma, ufl.TrialFunction(self.V), ufl.TestFunction(self.V))

        if self.nodal is not None:
            return assembled(self.nodal, form())
        return self.modal_matrix(form)

    def rigid_moments(self) -> tuple[float, np.ndarray, np.ndarray]:
        """Mass m [kg], first moment S = ∫ρX [kg m] and second moments J = ∫ρX⊗X [kg m²] of the
        undeformed body (tip mass included): what its rigid motion needs (also before reduction)."""
        X, d = self.X, self.dim
        mass = self._scalar(self.dm(fem.Constant(self.mesh, 1.0)))
        S, J = np.zeros(3), np.zeros((3, 3))
        for a in range(d):
            S[a] = self._scalar(self.dm(X[a]))
            for b in range(d):
                J[a, b] = self._scalar(self.dm(X[a] * X[b]))
        return mass, S, J

    def reduce(self, n: int, stiffening_states: tuple[str, ...] = ()) -> ReducedBody:
        """Modes plus inertia invariants, reduced stiffness, probe maps and the K_σ of the
        requested unit load states (see ReducedBody)."""
        if self.n_eigen != n:
            self.compute_modes(n)
        n = self.n_coordinates
        d = self.dim
        X = self.X
        v = ufl.TestFunction(self.V)
        mass, S, J = self.rigid_moments()
        C = np.zeros((3, n))
        D = np.zeros((3, 3, n))
        for a in range(d):
            C[a] = self.project(self.vector(self.dm(v[a])))
            for b in range(d):
                D[a, b] = self.project(self.vector(self.dm(X[a] * v[b])))
        if self.nodal is not None:
            Kr, m = nodal_invariants(self, self.nodal)
            E = NodalCoupling(d, m)
        else:
            E, Kr = self._modal_coupling([_compat.petsc_vec(phi) for phi in self._modes]), self._energy
        tip = np.zeros((3, n))
        for a in range(d):
            tip[a] = self.project(self.vector(self.tip_average_form(a)))
        rotation = np.zeros((3, n))  # tip-face mean of the small rotation ½ curl u
        for a in range(3):
            if d == 3 or a == 2:
                rotation[a] = self.project(self.vector(self.small_rotation(v)[a] / self.tip_area * self.ds_tip))
        K_sigma = self.geometric_stiffnesses(stiffening_states)
        self.release_operators()
        return ReducedBody(
            name=self.name,
            mass=mass,
            S=S,
            J=J,
            C=C,
            D=D,
            E=E,
            K=Kr,
            omegas=self.omegas.copy(),
            n_corrections=len(self._modes) - self.n_eigen,
            probes={"tip": tip, "tip_rotation": rotation},
            K_sigma=K_sigma,
        )

    def _modal_coupling(self, vecs) -> np.ndarray:
        """E[a, b, k, l] = ∫ Φ_k[a] Φ_l[b] dm of the modes (PETSc vectors ``vecs``)."""
        d, n = self.dim, len(vecs)
        u, v = ufl.TrialFunction(self.V), ufl.TestFunction(self.V)
        E = np.zeros((3, 3, n, n))
        # E[a, b, k, l] = ∫ Φ_k[a] Φ_l[b] dm from one matrix coupling every component pair,
        # M_all[(i, a), (j, b)] = ∫ N_i N_j dm: M_all applied to component b of Φ_l holds
        # ∫ N_i Φ_l[b] dm in every component a. Owned entries interleave the d components.
        M_all = _compat.assemble_matrix(
            self.dm(sum(u[b] for b in range(d)) * sum(v[a] for a in range(d))), [], diagonal=0.0
        )
        component, work = M_all.createVecRight(), M_all.createVecLeft()
        Phi = np.array([phi.array for phi in vecs])  # (n, owned entries)
        for l, phi_l in enumerate(vecs):
            for b in range(d):
                component.set(0.0)
                component.array[b::d] = phi_l.array[b::d]
                M_all.mult(component, work)
                for a in range(d):
                    E[a, b, :, l] = Phi[:, a::d] @ work.array[a::d]
        for A in (M_all, component, work):
            A.destroy()
        return self.comm.allreduce(E, op=MPI.SUM)

    def load_site(self, where, name: str) -> LoadSite:
        """Where a load acts or a child attaches (multibody.loads), for the current basis: ``"body"``
        (the whole volume: centroid, volume means of Φ and ½ curl Φ), a facet group by name
        (``"tip"``, ``"joint"``) or tag number (centroid, facet means), or a point [x, y, z] of
        the body frame (Φ and ½ curl Φ there, averaged over the cells that hold it). ``name``:
        the scene field, for errors."""
        if isinstance(where, list):
            return self._point_site(np.asarray(where, dtype=float), name)
        measure, size, forces, moments = self._region(where, name)
        n = self.n_coordinates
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
            raise ValueError(
                f"{name} = {group!r} is not allowed: need 'body', a facet group "
                f"({', '.join(FACET_NAMES)} or a tag number) or a point [x, y, z]"
            )
        ds = ufl.Measure("ds", domain=self.mesh, subdomain_data=self.facet_tags)(tag)
        if not self._scalar(fem.Constant(self.mesh, 1.0) * ds) > 0:
            raise ValueError(f"{name} = {group!r}: body {self.name!r}'s mesh has no facets tagged {tag}")
        return ds

    def _point_site(self, X: np.ndarray, name: str) -> LoadSite:
        """Φ and ½ curl Φ (interpolated exactly into discontinuous Lagrange of one degree
        less) at X, averaged over the owned cells that contain it on every rank (so 2 ranks
        give the serial value where X lies on a cell boundary)."""
        if self.nodal is not None:
            raise ValueError(
                f"{name} = {X.tolist()}: a point site is not available on the nodal body {self.name!r} "
                "in this version; use a facet group ('tip', 'joint', a tag) or 'body'"
            )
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
        """u = Φ η written into ``out`` (a Function on self.V); a nodal body's η is u."""
        if self.nodal is not None:
            return self.nodal.write(eta, out)
        vec = _compat.petsc_vec(out)
        vec.set(0.0)
        for coeff, phi in zip(eta, self._modes):
            vec.axpy(float(coeff), _compat.petsc_vec(phi))
        out.x.scatter_forward()
        return out
