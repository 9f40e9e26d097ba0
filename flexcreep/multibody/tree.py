"""Tree-like systems of modal bodies in space: Kane's equations by recursion (paper Sec. III).

Each body j has a frame at its inboard joint, a revolute joint about a unit ``axis`` a_j
(fixed in the parent's frame at the attachment point; inertial for ground). A child is
attached at a point P of its parent (reference position X_P, modal displacement map Φ_P
and modal rotation map Ψ_P there, both (3, n_p)), so it moves with its parent's deflection
*and slope* at P (the paper's [Ψ], Eq. 66):

    R_j = R_p + A_p (X_P + Φ_P η_p + ζ_j s_j),      A_j = A_p exp(φ̃) R(a_j, θ_j),  φ = Ψ_P η_p.

The elastic rotation exp(φ̃) of the slope is the exponential map, whose angular velocity
(parent components) is exactly T(φ) φ̇ with the tangent operator T = I + a(|φ|) φ̃ + b(|φ|) φ̃²;
its bias (T' φ̇) φ̇ enters the angular acceleration, so the kinematics are exact time
derivatives and a conservative tree conserves energy to integrator accuracy. Every joint is
one-axis and the integrated coordinates are joint angles and modal coordinates, so there is
no gimbal lock. A planar scene (all axes z, slopes about z) reproduces the planar angles
φ_j = φ_p + Ψ_z η_p + θ_j exactly: T φ̇ = φ̇ and the bias vanishes.

The generalized speeds u are the rates of the free joint angles and of every body's modal
coordinates; prescribed joints enter through θ(t). A joint may also slide along an axis s_j
of the parent frame (the paper's ζ): prescribed, ζ(t), or free, with one more generalized
speed ζ̇ whose partial velocity is A_p s_j. The
recursion gives for each body the partial velocities of its origin and its partial angular
velocities, Jv_j and Jω_j (3 × n, inertial; Eqs. 62–66), and the velocity-product (bias)
accelerations, so that a_Rj = Jv_j u̇ + b_j and α_j = Jω_j u̇ + β_j. With T_j mapping u̇ to
the body's (a_O, α, η̈_j) in body components, Kane's equations are

    Σ_j T_jᵀ (F_j, M_j, Q_j) − τ_applied = 0,

where F_j = ∫(a − g) dm, M_j = ∫w × (a − g) dm and Q_j = ∫Φᵀ(a − g) dm + K η (+ K_σ, f_T)
are the closed-form body terms of ModalBodyTerms; a joint's generalized force is the axis
component of the moment on the bodies it carries. The mass matrix Σ T_jᵀ M_j^body T_j is
assembled from the bodies' inertia blocks. Cost per step: O(bodies × modes²), no mesh.

A body may carry structural damping, C_d η̇ on its modal equations (the paper's [C_s],
Eq. 78), and applied loads: forces and moments at sites of the body (multibody.loads), whose
generalized forces (Eqs. 80–83) are subtracted from the body's (F, M, Q) before T_jᵀ acts, so
they also enter the joint reactions. Bodies without either cost nothing more.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import NotRequired, Protocol, TypedDict, cast

import numpy as np
import scipy.sparse
from numpy.typing import ArrayLike

from flexcreep._typing import ComplexArray, FloatArray, IndexArray
from flexcreep.multibody.body import EigenstrainLoad, InternalForce, Moments
from flexcreep.multibody.floating_frame import FrameMotion, JointLoads, ModalBodyTerms, skew
from flexcreep.multibody.integrators import Matrix, Residual
from flexcreep.multibody.loads import AppliedLoad, LoadState
from flexcreep.multibody.motion import PrescribedAngle
from flexcreep.multibody.reduced_body import ReducedBody, finite
from flexcreep.multibody.system import ProbeState, quadratic_eigenvalues
from flexcreep.multibody.tree_jacobian import exact_jacobian_applies, tree_jacobians

_Z = np.array([0.0, 0.0, 1.0])
_I3 = np.eye(3)


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a × b of two 3-vectors (np.cross costs ~40× more for one pair)."""
    a0, a1, a2 = cast("list[float]", a.tolist())  # the casts: numpy's stubs cannot know a 3-vector is 1-D
    b0, b1, b2 = cast("list[float]", b.tolist())
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def unit_vector(v: ArrayLike, name: str) -> FloatArray:
    """v / |v|, or a ValueError naming ``name`` for a zero or non-finite 3-vector."""
    vector: FloatArray = np.asarray(v, dtype=float)
    norm = float(np.linalg.norm(vector)) if vector.shape == (3,) else 0.0
    if not (math.isfinite(norm) and norm > 0):
        raise ValueError(f"{name} = {vector.tolist()} is not allowed: need 3 finite components, not all zero")
    return np.asarray(vector / norm, dtype=np.float64)  # typed float64 (a no-op)


def axis_rotation(
    axis: FloatArray, angle: float, axis_squares: tuple[FloatArray, FloatArray] | None = None
) -> FloatArray:
    """R(a, θ) = I + sin θ ã + (1 − cos θ) ã² for a unit axis a (Rodrigues); ``axis_squares``:
    (ã, ã²) when the caller has them."""
    K, K2 = axis_squares or (skew(axis), np.outer(axis, axis) - _I3)
    R: FloatArray = _I3 + math.sin(angle) * K + (1.0 - math.cos(angle)) * K2
    return R


def elastic_rotation(phi: FloatArray, dphi: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """exp(φ̃), its tangent T(φ) (angular velocity T φ̇, in the frame φ is given in) and the
    bias (d/dt T) φ̇. With x = |φ|: exp(φ̃) = I + (sin x/x) φ̃ + a φ̃², T = I + a φ̃ + b φ̃²,
    a = (1 − cos x)/x², b = (x − sin x)/x³, and (d/dt T) φ̇ = (φ·φ̇)(a'/x φ × φ̇ + b'/x φ × (φ × φ̇))
    + b φ̇ × (φ × φ̇); Taylor series below x = 0.1 (truncation < 1e-15). Scalar arithmetic:
    this runs once per attachment and residual, where numpy's per-call cost dominates."""
    x, y, z = cast("list[float]", phi.tolist())
    dx, dy, dz = cast("list[float]", dphi.tolist())
    c, a, b, da, db = elastic_coefficients(x * x + y * y + z * z)
    P = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    PP = np.array([[-y * y - z * z, x * y, x * z], [x * y, -x * x - z * z, y * z], [x * z, y * z, -x * x - y * y]])
    tx, ty, tz = y * dz - z * dy, z * dx - x * dz, x * dy - y * dx  # φ × φ̇
    ux, uy, uz = y * tz - z * ty, z * tx - x * tz, x * ty - y * tx  # φ × (φ × φ̇)
    vx, vy, vz = dy * tz - dz * ty, dz * tx - dx * tz, dx * ty - dy * tx  # φ̇ × (φ × φ̇)
    s = x * dx + y * dy + z * dz
    bias = np.array(
        [s * (da * tx + db * ux) + b * vx, s * (da * ty + db * uy) + b * vy, s * (da * tz + db * uz) + b * vz]
    )
    return _I3 + c * P + a * PP, _I3 + a * P + b * PP, bias


def elastic_coefficients(x2: float) -> tuple[float, float, float, float, float]:
    """sin x/x, a, b, a'(x)/x and b'(x)/x of the exponential map at x² = |φ|² (elastic_rotation)."""
    if x2 < 1e-2:
        c = 1.0 - x2 / 6 * (1.0 - x2 / 20 * (1.0 - x2 / 42))
        a = 0.5 - x2 / 24 * (1.0 - x2 / 30 * (1.0 - x2 / 56))
        b = 1.0 / 6 - x2 / 120 * (1.0 - x2 / 42 * (1.0 - x2 / 72))
        da = -1.0 / 12 + x2 / 180 * (1.0 - x2 * 180 / 6720 * (1.0 - x2 * 6720 / 453600))
        db = -1.0 / 60 + x2 / 1260 * (1.0 - x2 * 1260 / 60480 * (1.0 - x2 * 60480 / 4989600))
    else:
        r = math.sqrt(x2)
        sr, cr = math.sin(r), math.cos(r)
        c, a, b = sr / r, (1.0 - cr) / x2, (r - sr) / (x2 * r)
        da = (r * sr - 2.0 * (1.0 - cr)) / (x2 * x2)  # a'(x) / x
        db = (1.0 - cr) / (x2 * x2) - 3.0 * (r - sr) / (x2 * x2 * r)  # b'(x) / x
    return c, a, b, da, db


def spring_damper(
    t: float,
    x: float,
    rate: float,
    stiffness: float,
    damping: float,
    rest: float,
    applied: Callable[[float], float] | None,
) -> float:
    """applied(t) − stiffness (x − rest) − damping ẋ: the load on a free joint coordinate."""
    value = -stiffness * (x - rest) - damping * rate
    return value + (applied(t) if applied is not None else 0.0)


class JointMotion(Protocol):
    """A prescribed joint coordinate θ(t) with θ̇(t), θ̈(t): a PrescribedAngle, or one held
    constant (multibody.held_pose)."""

    def angle(self, t: float) -> float: ...

    def rate(self, t: float) -> float: ...

    def acceleration(self, t: float) -> float: ...


@dataclass
class FreeSlide:
    """A free translation ζ along the joint's ``slide_axis``, loaded by the force
    F = applied(t) − stiffness (ζ − rest) − damping ζ̇ [N, N/m, N s/m]."""

    stiffness: float = 0.0
    damping: float = 0.0
    rest: float = 0.0
    applied: Callable[[float], float] | None = None

    def force(self, t: float, zeta: float, rate: float) -> float:
        return spring_damper(t, zeta, rate, self.stiffness, self.damping, self.rest, self.applied)


@dataclass
class Joint:
    """A revolute joint about ``axis`` (parent frame at the attachment point, or inertial for
    ground; normalised): ``prescribed`` (θ(t) given; a locked joint is a constant θ) or free,
    with the torque τ = applied(t) − stiffness (θ − rest) − damping θ̇ [N m, N m/rad, N m s/rad]."""

    prescribed: JointMotion | None = None
    stiffness: float = 0.0
    damping: float = 0.0
    rest: float = 0.0
    applied: Callable[[float], float] | None = None
    # a translation ζ [m] of the joint along ``slide_axis`` (parent frame, or inertial for
    # ground), the paper's ζ: prescribed (its θ, θ̇, θ̈ fields are read as ζ, ζ̇, ζ̈) or free
    slide: JointMotion | FreeSlide | None = None
    slide_axis: FloatArray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    axis: FloatArray = field(default_factory=lambda: _Z.copy())

    def __post_init__(self) -> None:
        self.axis = unit_vector(self.axis, "joint axis")
        self.slide_axis = unit_vector(self.slide_axis, "joint slide_axis")

    @property
    def free(self) -> bool:
        return self.prescribed is None

    def torque(self, t: float, theta: float, rate: float) -> float:
        return spring_damper(t, theta, rate, self.stiffness, self.damping, self.rest, self.applied)


@dataclass
class TreeBody:
    body: ReducedBody
    joint: Joint
    parent: int = -1  # index of the parent body, −1 for ground
    attach: FloatArray = field(default_factory=lambda: np.zeros(3))  # X_P on the parent (or inertial)
    attach_displacement: FloatArray | None = None  # (3, n_parent) Φ_P
    # (3, n_parent) Ψ_P, the small rotation vector per mode; a 1-D (n_parent,) array is the
    # z row of a planar parent
    attach_rotation: FloatArray | None = None
    # (n, n) structural damping C_d of the modal rates (multibody.loads; a nodal body's Rayleigh one sparse)
    damping: FloatArray | None = None
    loads: list[AppliedLoad] = field(default_factory=list)  # forces and moments at sites of the body
    eigenstrain: EigenstrainLoad | None = None  # Φᵀ f_T(t) of its thermal and creep strains
    internal: InternalForce | None = None  # a nonlinear internal force in place of K η (nodal plasticity)


class Jacobian:
    """One of a tree's N × N Jacobians, assembled from blocks (rows, columns: index arrays or
    slices): dense, or for a tree with nodal bodies sparse, from the blocks' entries (the
    nodal blocks keep the mesh's pattern; the rows and columns of free joints, slides and
    modal coordinates are dense blocks among them), so its cost is that of its nonzeros."""

    def __init__(self, n: int, sparse: bool) -> None:
        self.n = n
        self._dense = None if sparse else np.zeros((n, n))
        self._blocks: list[tuple[IndexArray, IndexArray, Matrix]] = []

    def add(
        self, rows: IndexArray | slice, cols: IndexArray | slice, block: FloatArray | scipy.sparse.spmatrix
    ) -> None:
        """self[rows, cols] += block (dense or sparse)."""
        if self._dense is not None and isinstance(rows, slice) and isinstance(cols, slice):
            self._dense[rows, cols] += block
            return
        r, c = (np.arange(self.n)[x] if isinstance(x, slice) else x for x in (rows, cols))
        if self._dense is not None:
            self._dense[np.ix_(r, c)] += block
        else:
            self._blocks.append((r, c, block))

    def matrix(self) -> Matrix:
        if self._dense is not None:
            return self._dense
        rows, cols, values = [], [], []
        for r, c, block in self._blocks:
            coo = scipy.sparse.coo_matrix(block)
            rows.append(r[coo.row])
            cols.append(c[coo.col])
            values.append(coo.data)
        if not rows:
            return scipy.sparse.csr_matrix((self.n, self.n))
        shape = (self.n, self.n)
        return scipy.sparse.csr_matrix((np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))), shape)


class Kinematics(TypedDict):
    """One body's kinematics at an instant (inertial components; Tree.kinematics)."""

    A: FloatArray  # rotation, body -> inertial
    omega: FloatArray  # angular velocity ω
    Jw: FloatArray  # (3, n) partial angular velocities
    beta: FloatArray  # bias angular acceleration
    R: FloatArray  # origin
    vR: FloatArray  # its velocity
    Jv: FloatArray  # (3, n) its partial velocities
    bias: FloatArray  # its bias acceleration
    theta: NotRequired[float]  # joint angle (set after the joint frame)


class Tree:
    """Kane's equations R(t, q, u, u̇) = 0 of a tree of modal bodies (the module docstring);
    q, u: free joint angles, free slides, then each body's modal coordinates."""

    def __init__(self, bodies: list[TreeBody], gravity: FloatArray) -> None:
        self.attach_maps: list[tuple[FloatArray, FloatArray]] = []  # (Φ_P, Ψ_P) of each body, (3, 0) for ground
        for j, b in enumerate(bodies):
            if not -1 <= b.parent < j:
                raise ValueError(
                    f"bodies[{j}].parent = {b.parent} is not allowed: need −1 (ground) or an "
                    f"earlier body (0..{j - 1}), so that the tree is ordered root first"
                )
            if b.parent < 0:
                self.attach_maps.append((np.zeros((3, 0)), np.zeros((3, 0))))
                continue
            n_p = bodies[b.parent].body.n_modes
            Psi: FloatArray = np.asarray(b.attach_rotation, dtype=float)
            if Psi.ndim == 1:
                Psi = np.outer(_Z, Psi)
            Phi: FloatArray = np.asarray(b.attach_displacement, dtype=float)
            if Phi.shape != (3, n_p) or Psi.shape != (3, n_p):
                raise ValueError(
                    f"bodies[{j}]: attach_displacement {Phi.shape} and attach_rotation {Psi.shape} "
                    f"must be (3, {n_p}), one column per mode of the parent"
                )
            self.attach_maps.append((Phi, Psi))
        self.bodies = bodies
        self.terms = [ModalBodyTerms(b.body, b.eigenstrain, b.internal) for b in bodies]
        self.damping: dict[int, FloatArray] = {}  # only where given
        self.loaded = [j for j, b in enumerate(bodies) if b.loads]
        for j, b in enumerate(bodies):
            n = b.body.n_modes
            if b.damping is not None:
                C = b.damping if scipy.sparse.issparse(b.damping) else np.asarray(b.damping, dtype=float)
                if C.shape != (n, n) or not finite(C):
                    raise ValueError(f"bodies[{j}].damping: need a finite ({n}, {n}) matrix, got shape {C.shape}")
                self.damping[j] = C
            for load in b.loads:
                s = load.site
                if s.point.shape != (3,) or s.displacement.shape != (3, n) or s.rotation.shape != (3, n):
                    raise ValueError(
                        f"bodies[{j}] {load.name}: the site needs a (3,) point and (3, {n}) maps, got "
                        f"{s.point.shape}, {s.displacement.shape}, {s.rotation.shape}"
                    )
        self.gravity = np.zeros(3)
        self.gravity[: len(gravity)] = gravity
        # index map of the generalized speeds: free joint angles, free slides, modal coordinates
        self.joint_index: dict[int, int] = {}
        self.slide_index: dict[int, int] = {}
        self.modal_index: dict[int, IndexArray] = {}
        k = 0
        for j, b in enumerate(bodies):
            if b.joint.free:
                self.joint_index[j] = k
                k += 1
        for j, b in enumerate(bodies):
            if isinstance(b.joint.slide, FreeSlide):
                self.slide_index[j] = k
                k += 1
        for j, b in enumerate(bodies):
            self.modal_index[j] = np.arange(k, k + b.body.n_modes)
            k += b.body.n_modes
        self.n = k
        self._modal_slice = {
            j: slice(idx[0], idx[-1] + 1) if idx.size else slice(0, 0) for j, idx in self.modal_index.items()
        }
        self._zeros3 = (np.zeros(3),) * 3
        self._axis_squares = [(skew(b.joint.axis), np.outer(b.joint.axis, b.joint.axis) - _I3) for b in bodies]
        self._stiffening = any(terms.stiffens for terms in self.terms)
        # whether residual() gives the exact ∂R/∂q, ∂R/∂u (multibody.tree_jacobian) on every
        # call, where they cover the tree (exact_jacobian_applies): Newton then converges
        # quadratically, but in Python the Jacobian costs ~4.5 residuals, more than the
        # iterations it saves; off, Newton takes it only where it contracts slowly
        # (exact_linearisation)
        self.exact_jacobian = False
        self._exact_applies = exact_jacobian_applies(self)
        self._sparse = any(b.body.nodal for b in bodies)  # Jacobians sparse (Jacobian)

    # -- kinematics -----------------------------------------------------------------------
    def kinematics(self, t: float, q: FloatArray, u: FloatArray) -> list[Kinematics]:
        """Per body (inertial components): joint angle θ, rotation A (body -> inertial),
        angular velocity ω, Jω (3, n), bias angular acceleration β, origin R, its velocity
        vR, Jv (3, n) and bias acceleration."""
        out: list[Kinematics] = []
        for j, b in enumerate(self.bodies):
            joint = b.joint
            if joint.free:
                i = self.joint_index[j]
                theta, rate, accel = q[i], u[i], 0.0
            else:
                m = joint.prescribed
                assert m is not None  # not free
                theta, rate, accel = m.angle(t), m.rate(t), m.acceleration(t)
            k = self._ground_joint(j, t, q, u) if b.parent < 0 else self._child_joint(j, t, q, u, out[b.parent])
            # the revolute joint: A = A_joint R(a, θ), ω = ω_joint + θ̇ A_joint a
            axis = k["A"] @ joint.axis
            if joint.free:
                k["Jw"][:, self.joint_index[j]] += axis
            k["beta"] = k["beta"] + rate * cross(k["omega"], axis) + accel * axis
            k["omega"] = k["omega"] + rate * axis
            k["A"] = k["A"] @ axis_rotation(joint.axis, theta, self._axis_squares[j])
            k["theta"] = theta
            out.append(k)
        return out

    def _slide(self, j: int, t: float, q: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """ζ s, ζ̇ s and ζ̈ s of body j's joint translation in the parent frame (zeros without one;
        a free slide's ζ̈ s is in its partial velocity, see _slide_column)."""
        joint = self.bodies[j].joint
        if joint.slide is None:
            return self._zeros3
        s = joint.slide_axis
        if j in self.slide_index:
            i = self.slide_index[j]
            return q[i] * s, u[i] * s, self._zeros3[0]
        m = joint.slide
        assert not isinstance(m, FreeSlide)  # a free slide has an index
        return m.angle(t) * s, m.rate(t) * s, m.acceleration(t) * s

    def _slide_column(self, j: int, Jv: FloatArray, A_parent: FloatArray) -> None:
        """Add the partial velocity A_p s of a free slide to Jv."""
        if j in self.slide_index:
            Jv[:, self.slide_index[j]] += A_parent @ self.bodies[j].joint.slide_axis

    def _ground_joint(self, j: int, t: float, q: FloatArray, u: FloatArray) -> Kinematics:
        """Joint frame and point of a body on the ground (inertial, at rest but for a slide)."""
        zeta, zeta_rate, zeta_accel = self._slide(j, t, q, u)
        Jv = np.zeros((3, self.n))
        self._slide_column(j, Jv, _I3)
        return {
            "A": _I3,
            "omega": np.zeros(3),
            "Jw": np.zeros((3, self.n)),
            "beta": np.zeros(3),
            "R": self.bodies[j].attach + zeta,
            "vR": zeta_rate.copy(),
            "Jv": Jv,
            "bias": zeta_accel.copy(),
        }

    def _child_joint(self, j: int, t: float, q: FloatArray, u: FloatArray, p: Kinematics) -> Kinematics:
        """Joint frame and point of body j at its parent's point P (parent kinematics ``p``):
        it moves with the parent's deflection Φ_P η_p and turns with its slope exp(φ̃), φ = Ψ_P η_p."""
        b = self.bodies[j]
        idx = self._modal_slice[b.parent]
        Phi_P, Psi_P = self.attach_maps[j]
        eta_p, deta_p = q[idx], u[idx]
        Ap, omega_p = p["A"], p["omega"]
        zeta, zeta_rate, zeta_accel = self._slide(j, t, q, u)
        r = Ap @ (b.attach + Phi_P @ eta_p + zeta)  # parent origin -> joint point
        r_rate = Ap @ (Phi_P @ deta_p + zeta_rate)  # its rate relative to the parent frame
        Jv = p["Jv"] - skew(r) @ p["Jw"]
        Jv[:, idx] += Ap @ Phi_P
        self._slide_column(j, Jv, Ap)
        w_r = cross(omega_p, r)
        bias = p["bias"] + cross(p["beta"], r) + cross(omega_p, w_r) + 2.0 * cross(omega_p, r_rate) + Ap @ zeta_accel
        dphi = Psi_P @ deta_p
        R_el, T_el, bias_el = elastic_rotation(Psi_P @ eta_p, dphi)
        w_el = Ap @ (T_el @ dphi)
        Jw = p["Jw"].copy()
        Jw[:, idx] += Ap @ (T_el @ Psi_P)
        return {
            "A": Ap @ R_el,
            "omega": omega_p + w_el,
            "Jw": Jw,
            "beta": p["beta"] + cross(omega_p, w_el) + Ap @ bias_el,
            "R": p["R"] + r,
            "vR": p["vR"] + w_r + r_rate,
            "Jv": Jv,
            "bias": bias,
        }

    # -- Kane's equations ---------------------------------------------------------------------
    def residual(self, t: float, q: FloatArray, u: FloatArray, udot: FloatArray) -> Residual:
        kin = self.kinematics(t, q, u)
        R = np.zeros(self.n)
        M, Cu, Kq = (Jacobian(self.n, self._sparse) for _ in range(3))
        # ∂R/∂u and ∂R/∂q: exact (multibody.tree_jacobian) where self.exact_jacobian asks for
        # them. Otherwise the blocks below: the inertia terms' dependence on q and u left out,
        # the Coriolis block 2∫Φᵀω̃Φ dm of ∂R/∂u kept where every joint is prescribed (with
        # free coordinates the iteration matrix lacks their larger couplings anyway, and the
        # block alone was measured to cost iterations: branching_tree 3.9 -> 4.3 per step).
        gyroscopic = not self.joint_index and not self.slide_index
        frames: list[tuple[FrameMotion, FloatArray]] = []
        own_loads: list[JointLoads] = []
        for j, (k, terms) in enumerate(zip(kin, self.terms)):
            idx = self._modal_slice[j]
            eta, deta, ddeta = q[idx], u[idx], udot[idx]
            frame = self._frame(k, udot)
            At = k["A"].T
            g_body = At @ self.gravity
            moments = terms.deformed_moments(eta)
            loads = terms.joint_loads(frame, g_body, eta, deta, ddeta, moments)
            Q, _, gyro, stiff = terms.elastic_equation(frame, g_body, eta, deta, ddeta, t)
            applied = terms.generalized_load(t)
            if applied is not None:
                Q = Q - applied
            if b_loads := self.bodies[j].loads:
                loads, Q = self._minus_applied(b_loads, t, k["A"], eta, loads, Q)
            # T maps u̇ to (a_O, α) (body frame; rows T6) and η̈_j (the identity on idx): the
            # products with T in blocks, over the columns T6 has (``moving``: the free joints and
            # the ancestors' coordinates that move the frame), cost O(|moving| (6 + n_j)), not
            # O(n² (6 + n_j)) (nodal bodies)
            T6 = np.concatenate([At @ k["Jv"], At @ k["Jw"]])
            R += T6.T @ np.concatenate([loads.force, loads.moment])
            R[idx] += Q
            moving = np.flatnonzero(np.any(T6 != 0.0, axis=0))
            T6m = T6[:, moving]
            rows = self.body_inertia_rows(j, moments)
            M.add(moving, moving, T6m.T @ rows[:, :6] @ T6m)
            coupling = T6m.T @ rows[:, 6:]
            M.add(moving, idx, coupling)
            M.add(idx, moving, coupling.T)
            M.add(idx, idx, terms.M)
            if gyroscopic:
                Cu.add(idx, idx, gyro)
            Kq.add(idx, idx, stiff)
            frames.append((frame, g_body))
            own_loads.append(loads)
        if self._stiffening:
            self._add_geometric_stiffness(t, q, u, kin, frames, own_loads, R, Kq)
        for j, i in self.joint_index.items():
            joint = self.bodies[j].joint
            R[i] -= joint.torque(t, q[i], u[i])
            Kq.add(slice(i, i + 1), slice(i, i + 1), np.array([[joint.stiffness]]))
        for j, i in self.slide_index.items():
            slide = self.bodies[j].joint.slide
            assert isinstance(slide, FreeSlide)  # the slides with an index
            R[i] -= slide.force(t, q[i], u[i])
            Kq.add(slice(i, i + 1), slice(i, i + 1), np.array([[slide.stiffness]]))
        for j, C in self.damping.items():
            idx = self._modal_slice[j]
            R[idx] += C @ u[idx]
            Cu.add(idx, idx, C)
        if self.exact_jacobian and self._exact_applies:
            return (R, M.matrix(), *tree_jacobians(self, t, q, u, udot))
        return R, M.matrix(), Cu.matrix(), Kq.matrix()

    def exact_linearisation(
        self, t: float, q: FloatArray, u: FloatArray, udot: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        """The exact (∂R/∂u̇, ∂R/∂u, ∂R/∂q) at (t, q, u, u̇) (multibody.tree_jacobian), or None
        where it does not cover the tree (nodal bodies, K_σ, applied loads): what Newton
        takes where it contracts slowly (GeneralizedAlpha._newton) in place of n residual
        evaluations of finite differences."""
        if not self._exact_applies:
            return None
        M = self.residual(t, q, u, udot)[1]
        C, K = tree_jacobians(self, t, q, u, udot)
        return M, C, K

    @staticmethod
    def _minus_applied(
        applied: list[AppliedLoad], t: float, A: FloatArray, eta: FloatArray, loads: JointLoads, Q: FloatArray
    ) -> tuple[JointLoads, FloatArray]:
        """A body's (F, M, Q) less the generalized forces of its applied loads (multibody.loads):
        (f, (X_P + Φ_P η) × f + m, Φ_Pᵀ f + Ψ_Pᵀ m) per load, body frame."""
        force, moment, Q = loads.force.copy(), loads.moment.copy(), Q.copy()
        for load in applied:
            f, m = load.resultants(t, A)
            s = load.site
            force -= f
            moment -= cross(s.point + s.displacement @ eta, f) + m
            Q -= s.displacement.T @ f + s.rotation.T @ m
        return JointLoads(force, moment), Q

    def _add_geometric_stiffness(
        self,
        t: float,
        q: FloatArray,
        u: FloatArray,
        kin: list[Kinematics],
        frames: list[tuple[FrameMotion, FloatArray]],
        own_loads: list[JointLoads],
        R: FloatArray,
        Kq: Jacobian,
    ) -> None:
        """K_G η on the modal equations of the bodies reduced with unit states (Eqs. 49–51),
        each from its frame motion and the reaction of its children on its tip face (see
        subtree_loads). The iteration matrix gets K_G but not its dependence on the
        accelerations (lagged)."""
        _, tip_force, tip_moment = self.subtree_loads(t, q, u, kin, own_loads)
        for j, terms in enumerate(self.terms):
            if terms.stiffens:
                idx = self._modal_slice[j]
                K_G = terms.geometric_stiffness(*frames[j], tip_force[j], tip_moment[j])
                R[idx] += K_G @ q[idx]
                Kq.add(idx, idx, K_G)

    def subtree_loads(
        self, t: float, q: FloatArray, u: FloatArray, kin: list[Kinematics], own_loads: list[JointLoads]
    ) -> tuple[list[list[FloatArray]], FloatArray, FloatArray]:
        """Leaves to root: the load each joint carries, ∫(a − g) dm of its whole subtree and
        that load's moment about the joint (the body's frame) — the joint's reaction on the
        subtree — and the reaction of each body's children on its tip face (force, and
        moment about the tip-face centre, body frame). ``own_loads``: each body's JointLoads."""
        n_bodies = len(self.bodies)
        carried = [[loads.force.copy(), loads.moment.copy()] for loads in own_loads]
        tip_force, tip_moment = np.zeros((n_bodies, 3)), np.zeros((n_bodies, 3))
        for j in range(n_bodies - 1, -1, -1):
            b, p = self.bodies[j], self.bodies[j].parent
            if p < 0:
                continue
            to_parent = kin[p]["A"].T @ kin[j]["A"]
            force, moment = to_parent @ carried[j][0], to_parent @ carried[j][1]
            offset = self._slide(j, t, q, u)[0]  # a slide moves the joint point off the tip-face centre
            arm = b.attach + self.attach_maps[j][0] @ q[self._modal_slice[p]] + offset  # parent origin -> joint
            tip_force[p] -= force
            tip_moment[p] -= moment + skew(offset) @ force
            carried[p][0] += force
            carried[p][1] += moment + skew(arm) @ force
        return carried, tip_force, tip_moment

    def joint_reactions(
        self, t: float, q: FloatArray, u: FloatArray, udot: FloatArray, kin: list[Kinematics] | None = None
    ) -> list[list[FloatArray]]:
        """Per body, the force and moment its joint exerts on it and everything it carries
        (body frame, moment about the joint) [N, N m]; the axis component of the moment is
        the joint torque (the drive's for a prescribed joint)."""
        kin = self.kinematics(t, q, u) if kin is None else kin
        own: list[JointLoads] = []
        for j, (k, terms) in enumerate(zip(kin, self.terms)):
            idx = self._modal_slice[j]
            loads = terms.joint_loads(self._frame(k, udot), k["A"].T @ self.gravity, q[idx], u[idx], udot[idx])
            if b_loads := self.bodies[j].loads:
                loads = self._minus_applied(b_loads, t, k["A"], q[idx], loads, np.zeros(terms.n))[0]
            own.append(loads)
        return self.subtree_loads(t, q, u, kin, own)[0]

    def damping_forces(self, u: FloatArray) -> dict[int, FloatArray]:
        """Per damped body, the generalized force C_d η̇ of its structural damping on u (n,): its
        power uᵀ(C_d η̇) is what the damping dissipates [W]."""
        forces: dict[int, FloatArray] = {}
        for j, C in self.damping.items():
            idx = self._modal_slice[j]
            forces[j] = np.zeros(self.n)
            forces[j][idx] = C @ u[idx]
        return forces

    def load_states(
        self, t: float, q: FloatArray, u: FloatArray, kin: list[Kinematics] | None = None
    ) -> dict[int, list[LoadState]]:
        """Per loaded body, each load's force, moment and site motion at (t, q) (inertial, see
        multibody.loads.load_work)."""
        kin = self.kinematics(t, q, u) if kin is None else kin
        states: dict[int, list[LoadState]] = {}
        for j in self.loaded:
            k, eta = kin[j], q[self._modal_slice[j]]
            A = k["A"]
            states[j] = []
            for load in self.bodies[j].loads:
                f, m = load.resultants(t, A)
                s = load.site
                states[j].append(
                    LoadState(A @ f, A @ m, k["R"] + A @ (s.point + s.displacement @ eta), A, s.rotation @ eta)
                )
        return states

    @staticmethod
    def _frame(k: Kinematics, udot: FloatArray) -> FrameMotion:
        """A body's frame motion (body components) from its kinematics ``k`` and u̇."""
        At = k["A"].T
        return FrameMotion(
            k["A"], At @ k["omega"], At @ (k["Jw"] @ udot + k["beta"]), At @ (k["Jv"] @ udot + k["bias"])
        )

    def body_inertia_rows(self, j: int, moments: Moments) -> FloatArray:
        """The (F, M) rows of body j's inertia block on (a_O, α, η̈) (body frame), from its
        deformed moments (∫w dm, ∫w_a Φ_bk dm, ∫w⊗w dm): [[m I, −(∫w)~, C], [(∫w)~,
        ∫(|w|² I − w⊗w) dm, ∫w × Φ dm]]; the block is symmetric, its Q rows are these
        transposed and M_ηη = ∫ΦᵀΦ dm (the body terms' M, sparse for a nodal body)."""
        b = self.bodies[j].body
        first, Wd, Jw = moments
        S = skew(first)
        rows = np.zeros((6, 6 + b.n_modes))
        rows[:3, :3] = b.mass * _I3
        rows[:3, 3:6] = -S  # ∫ α × w dm
        rows[:3, 6:] = b.C
        rows[3:6, :3] = S  # ∫ w dm × a_O
        rows[3:6, 3:6] = (Jw[0, 0] + Jw[1, 1] + Jw[2, 2]) * _I3 - Jw  # ∫ w × (α × w) dm
        rows[3:6, 6:] = self._cross_modes(Wd)
        return rows

    @staticmethod
    def _cross_modes(Wd: FloatArray) -> FloatArray:
        """∫ w × Φ_k dm (3, n) from Wd[a, b, k] = ∫ w_a Φ_bk dm."""
        crossed: FloatArray = np.array([Wd[1, 2] - Wd[2, 1], Wd[2, 0] - Wd[0, 2], Wd[0, 1] - Wd[1, 0]])
        return crossed

    # -- diagnostics ---------------------------------------------------------------------------
    def energy(self, t: float, q: FloatArray, u: FloatArray, kin: list[Kinematics] | None = None) -> float:
        """Kinetic + strain + gravity + joint-spring energy of the whole tree [J] (``kin``:
        the kinematics at (t, q, u), when the caller has them already)."""
        return sum(self.energies(t, q, u, kin).values())

    def energies(self, t: float, q: FloatArray, u: FloatArray, kin: list[Kinematics] | None = None) -> dict[str, float]:
        """The tree's kinetic, strain, gravity and joint-spring energies [J]."""
        kin = self.kinematics(t, q, u) if kin is None else kin
        kinetic = strain = gravity = springs = 0.0
        for j, (k, terms) in enumerate(zip(kin, self.terms)):
            idx = self.modal_index[j]
            eta, deta = q[idx], u[idx]
            A = k["A"]
            v_body, omega = A.T @ k["vR"], A.T @ k["omega"]
            moments = terms.deformed_moments(eta)
            frame = FrameMotion(A, omega, np.zeros(3), np.zeros(3))
            # ½∫|v_O + ω × w + Φη̇|² dm = ½ m v_O² + v_O·(ω × ∫w + C η̇) + (rotating, elastic parts)
            rotating = terms.kinetic_energy(frame, eta, deta, moments)
            mixed = v_body @ (cross(omega, moments[0]) + terms.body.C @ deta)
            kinetic += float(0.5 * terms.body.mass * v_body @ v_body + mixed + rotating)
            strain += terms.strain_energy(eta, t)
            gravity += float(-self.gravity @ (terms.body.mass * k["R"] + A @ moments[0]))
        for j, i in self.joint_index.items():  # hinge springs
            joint = self.bodies[j].joint
            springs += 0.5 * joint.stiffness * (q[i] - joint.rest) ** 2
        for j, i in self.slide_index.items():  # slide springs
            slide = self.bodies[j].joint.slide
            assert isinstance(slide, FreeSlide)  # the slides with an index
            springs += 0.5 * slide.stiffness * (q[i] - slide.rest) ** 2
        return {
            "kinetic": float(kinetic),
            "strain": float(strain),
            "gravity": float(gravity),
            "springs": float(springs),
        }

    def angular_momentum(self, t: float, q: FloatArray, u: FloatArray) -> FloatArray:
        """Σ ∫ r × v dm about the inertial origin, inertial components [kg m²/s]."""
        total = np.zeros(3)
        for j, (k, terms) in enumerate(zip(self.kinematics(t, q, u), self.terms)):
            idx = self.modal_index[j]
            eta, deta = q[idx], u[idx]
            A, b = k["A"], terms.body
            first, Wd, Jw = terms.deformed_moments(eta)
            omega = A.T @ k["omega"]
            w_rate = cross(omega, first) + b.C @ deta  # ∫ (ω × w + Φη̇) dm, body frame
            spin = (np.trace(Jw) * _I3 - Jw) @ omega + self._cross_modes(Wd) @ deta  # ∫ w × (…) dm
            R, vR = k["R"], k["vR"]
            total += b.mass * cross(R, vR) + cross(R, A @ w_rate) + cross(A @ first, vR) + A @ spin
        return total

    # -- what a run records and starts from ------------------------------------------------------
    def frames(self, t: float, q: FloatArray, u: FloatArray) -> list[tuple[float, FloatArray, FloatArray]]:
        """Per body: joint angle θ, rotation A (body -> inertial) and origin R (inertial)."""
        return [(k["theta"], k["A"], k["R"]) for k in self.kinematics(t, q, u)]

    def probe_state(self, t: float, q: FloatArray, u: FloatArray, udot: FloatArray) -> ProbeState:
        """(per body its joint angle, per body the joint's force on it (body frame) and torque
        about its axis, energies) at one instant: what the probes record."""
        kin = self.kinematics(t, q, u)
        reactions = self.joint_reactions(t, q, u, udot, kin)
        loads = [(force, float(b.joint.axis @ moment)) for b, (force, moment) in zip(self.bodies, reactions)]
        return [k["theta"] for k in kin], loads, self.energies(t, q, u, kin)

    def held(self, t: float, q: FloatArray) -> Tree:
        """This tree with every joint and slide locked where it is at (t, q): its only
        coordinates are the modal ones (in the same order)."""

        def locked(value: float, field: str) -> PrescribedAngle:
            return PrescribedAngle.from_scene(angle=repr(float(value)), field=field)

        bodies = []
        for j, b in enumerate(self.bodies):
            joint = b.joint
            theta = q[self.joint_index[j]] if joint.prescribed is None else joint.prescribed.angle(t)
            slide = joint.slide
            if isinstance(slide, FreeSlide):  # the slides with an index
                slide = locked(q[self.slide_index[j]], "held slide")
            elif slide is not None:
                slide = locked(slide.angle(t), "held slide")
            bodies.append(replace(b, joint=replace(joint, prescribed=locked(theta, "held joint"), slide=slide)))
        return Tree(bodies, self.gravity)

    def initial_coordinates(self, kind: str, t: float, q: FloatArray, u: FloatArray) -> FloatArray:
        """q(t0) for a scene's ``simulation.initial``, the joints at q: ``rest`` (undeformed),
        ``static_gravity`` (every body in static equilibrium with gravity and its eigenstrain
        loads, the whole tree held at its pose) or ``quasi_static`` (equilibrium with every
        load at t for η̇ = η̈ = 0: gravity, eigenstrains and the inertia of the prescribed
        motion and of the free joints' rates u, their accelerations taken as zero)."""
        if kind == "rest":
            return q
        if kind not in ("static_gravity", "quasi_static"):
            raise ValueError(f"simulation.initial = {kind!r}: need rest, static_gravity or quasi_static")
        modal = np.concatenate([self.modal_index[j] for j in range(len(self.bodies))]).astype(int)
        zero = np.zeros(self.n)
        if kind == "static_gravity":
            held, still = self.held(t, q), np.zeros(modal.size)

            def residual(eta: FloatArray) -> FloatArray:
                return held.residual(t, eta, still, still)[0]
        else:
            rates = u.copy()
            rates[modal] = 0.0

            def residual(eta: FloatArray) -> FloatArray:
                x = q.copy()
                x[modal] = eta
                R: FloatArray = self.residual(t, x, rates, zero)[0][modal]
                return R

        out = q.copy()
        out[modal] = newton_root(
            residual, q[modal], f"simulation.initial = {kind!r}: the tree's static equilibrium at its initial pose"
        )
        return out


def spinning_eigenvalues(bodies: list[TreeBody], spin: float) -> ComplexArray:
    """Eigenvalues s of a tree linearised about a steady spin Ω of its first joint (no
    gravity): the first joint is prescribed at θ̇ = Ω, the other free coordinates settle in
    their relative equilibrium q* (R(q*, 0, 0) = 0, by Newton; free joints start at their
    spring's rest angle), and M ÿ + C ẏ + K y = 0 with M, C, K the central-difference
    Jacobians of the residual there (Coriolis, spin softening and, for bodies reduced with
    unit states, K_G included; structural damping left out). Returned as
    SwingingLink.spinning_eigenvalues returns them:
    Im s ≥ 0, sorted by |s|; a real s > 0 is a divergence."""
    first = bodies[0]
    drive = PrescribedAngle.from_scene(rate=repr(float(spin)), field="spin")
    undamped = [replace(b, damping=None) for b in bodies]  # natural frequencies: a damped mode is not divergent
    tree = Tree(
        [
            replace(
                undamped[0],
                joint=Joint(
                    prescribed=drive, axis=first.joint.axis, slide=first.joint.slide, slide_axis=first.joint.slide_axis
                ),
            ),
            *undamped[1:],
        ],
        np.zeros(3),
    )
    n = tree.n
    q: FloatArray = np.zeros(n)
    zero = np.zeros(n)
    for j, i in tree.joint_index.items():
        q[i] = tree.bodies[j].joint.rest
    for j, i in tree.slide_index.items():
        slide = tree.bodies[j].joint.slide
        assert isinstance(slide, FreeSlide)  # the slides with an index
        q[i] = slide.rest

    def residual(x: FloatArray, v: FloatArray, a: FloatArray) -> FloatArray:
        return tree.residual(0.0, x, v, a)[0]

    q = newton_root(
        lambda x: residual(x, zero, zero),
        q,
        f"spin {spin} rad/s: the steady relative equilibrium (the spin may exceed what the tree can carry)",
    )
    K = central_jacobian(lambda x: residual(x, zero, zero), q, 1e-6)
    C = central_jacobian(lambda v: residual(q, v, zero), zero, 1e-6)
    M = central_jacobian(lambda a: residual(q, zero, a), zero, 1e-3)  # linear in the accelerations
    return quadratic_eigenvalues(M, C, K)


def central_jacobian(f: Callable[[FloatArray], FloatArray], x: FloatArray, h: float) -> FloatArray:
    """df/dx by central differences, steps h max(1, |x_i|)."""
    J = np.empty((x.size, x.size))
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = h * max(1.0, abs(x[i]))
        J[:, i] = (f(x + e) - f(x - e)) / (2.0 * e[i])
    return J


def newton_root(
    f: Callable[[FloatArray], FloatArray], x: FloatArray, what: str, max_iterations: int = 50
) -> FloatArray:
    """x with f(x) = 0 by Newton on the central-difference Jacobian, until a correction no
    longer changes x (1e-13 of max(1, |x|)); a RuntimeError naming ``what`` otherwise."""
    x = np.array(x, dtype=float)
    for _ in range(max_iterations):
        dx = np.linalg.solve(central_jacobian(f, x, 1e-6), f(x))
        if not np.all(np.isfinite(dx)):
            break
        x = x - dx
        if np.max(np.abs(dx), initial=0.0) <= 1e-13 * max(1.0, np.max(np.abs(x), initial=0.0)):
            return x
    raise RuntimeError(f"{what}: Newton did not converge in {max_iterations} iterations")
