"""Stress layouts and Voigt-vector helpers at quadrature points (mesh-free, numpy only).

Every function is vectorised over a leading axis of quadrature points: a stress or
strain is an array of shape ``(N, ncomp)`` (a single ``(ncomp,)`` vector is accepted and
treated as ``N = 1`` where noted), a scalar field has shape ``(N,)``.

Stress layouts
--------------
A kinematic model is one :class:`StressLayout` object -- :data:`THREE_D`,
:data:`PLANE_STRAIN`, :data:`PLANE_STRESS` -- found by name with :func:`stress_layout`
(the one place where the names ``"3d"``, ``"plane_strain"``, ``"plane_stress"`` are read).
It says which components the finite elements carry (:attr:`StressLayout.components`),
which ones a point update carries (:attr:`StressLayout.full`: every component an isotropic
creep/plasticity update needs), and how the out-of-plane normal is treated:

* ``"3d"`` -- 6 components ``(xx, yy, zz, yz, xz, xy)`` everywhere (the order of
  :meth:`flexcreep.materials.elastic.IsotropicElastic.D`); nothing is out of plane.
* ``"plane_strain"`` -- the elements carry ``(xx, yy, xy)``, a point ``(xx, yy, zz, xy)``:
  the total strain ``eps_zz`` is prescribed (zero; a non-zero value is generalised plane
  strain) and the stress ``sigma_zz`` and the creep strain ``eps_c,zz`` are not zero.
* ``"plane_stress"`` -- elements and the point update's input and output carry
  ``(xx, yy, xy)``; ``sigma_zz = 0`` and the strain ``eps_zz`` is an unknown of the
  update, which works internally on the full ``(xx, yy, zz, xy)`` layout.

Transverse shears ``yz, xz`` vanish identically in both 2-D models, so they are not
stored.  The in-plane subset ``(xx, yy, xy)`` is :data:`INPLANE` (indices ``[0, 1, 3]`` of
the 4-component layout).  The functions below that work on full layouts take a layout or
its name and accept ``"3d"`` and ``"plane_strain"`` (the 4-component layout of both 2-D
models).

Conventions
-----------
* *Stress-like* Voigt vectors hold tensor components: ``(s_xx, ..., s_xy)``.
* *Strain-like* Voigt vectors hold **engineering shear strains**
  ``gamma_ij = 2 eps_ij``, so that ``sigma = D @ eps`` and the double contraction
  ``sigma : eps`` is the plain dot product of a stress-like and a strain-like vector.
* :func:`to_engineering` doubles the shear components of a stress-like vector (tensor
  convention -> engineering convention), :func:`to_tensor` halves them.

The von Mises equivalent stress (paper Eq. 29) is
``sigma_bar = sqrt(3/2 s:s)``, ``s`` the deviator (Eq. 30), and the Prandtl--Reuss flow
direction (Eq. 31) is ``n = d sigma_bar / d sigma = 3 s / (2 sigma_bar)``.  Written as the
gradient with respect to the stress-like Voigt vector, in which a shear stress appears
once, the shear entries are ``3 sigma_ij / sigma_bar`` -- exactly Eq. 31 -- so the
gradient is a *strain-like* (engineering) vector: ``d eps_c = dp * n`` with ``n`` from
:func:`flow_direction`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike

from flexcreep._typing import BoolArray, FloatArray, IndexArray

__all__ = [
    "INPLANE",
    "LAYOUTS",
    "PLANE_STRAIN",
    "PLANE_STRESS",
    "THREE_D",
    "Model",
    "StressLayout",
    "condense",
    "deviator",
    "deviatoric_projector",
    "flow_direction",
    "from_matrix",
    "identity",
    "isotropic_D",
    "ncomp",
    "shear_mask",
    "stress_layout",
    "to_engineering",
    "to_matrix",
    "to_tensor",
    "trace",
    "von_mises",
]

_NORMAL = 3  # both full layouts start with the three normal components
_OUT_OF_PLANE = ("none", "strain", "stress")
_INDEX = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "yz": (1, 2), "xz": (0, 2), "xy": (0, 1)}


@dataclass(frozen=True, eq=False)
class StressLayout:
    """The stress state of a kinematic model (module docstring); use the three instances.

    Parameters
    ----------
    name:
        ``"3d"``, ``"plane_strain"`` or ``"plane_stress"``.
    components:
        Voigt components of the finite elements (6 in 3-D, ``(xx, yy, xy)`` in 2-D).
    full:
        Voigt components of a point update (6 in 3-D, ``(xx, yy, zz, xy)`` in 2-D).
    out_of_plane:
        ``"none"`` (3-D), ``"strain"`` (``eps_zz`` prescribed, ``sigma_zz`` follows) or
        ``"stress"`` (``sigma_zz = 0``, ``eps_zz`` follows).
    """

    name: str
    components: tuple[str, ...]
    full: tuple[str, ...]
    out_of_plane: str
    inplane: IndexArray = field(init=False, repr=False)
    """Indices of the element components in the full layout (read-only)."""

    def __post_init__(self) -> None:
        if self.out_of_plane not in _OUT_OF_PLANE:
            raise ValueError(f"out_of_plane = {self.out_of_plane!r} is not allowed: need one of {_OUT_OF_PLANE}")
        inplane = np.array([self.full.index(c) for c in self.components], dtype=np.intp)
        inplane.flags.writeable = False
        object.__setattr__(self, "inplane", inplane)

    def __repr__(self) -> str:
        return f"StressLayout({self.name!r})"

    def __str__(self) -> str:
        return self.name

    @property
    def dim(self) -> int:
        """Spatial dimension of the elements (3 or 2)."""
        return 3 if self.out_of_plane == "none" else 2

    @property
    def n(self) -> int:
        """Number of element components (6 or 3)."""
        return len(self.components)

    @property
    def n_full(self) -> int:
        """Number of full (point-update) components (6 or 4)."""
        return len(self.full)

    @property
    def point(self) -> tuple[str, ...]:
        """Components of the strain a point update takes and of the stress it returns: the
        full layout, but the in-plane ones in plane stress (where ``eps_zz`` is unknown)."""
        return self.components if self.out_of_plane == "stress" else self.full

    @property
    def full_layout(self) -> StressLayout:
        """The layout whose point components are this one's full components (3-D itself,
        :data:`PLANE_STRAIN` for both 2-D models): what the full-layout functions take."""
        return THREE_D if self.out_of_plane == "none" else PLANE_STRAIN

    @property
    def pairs(self) -> tuple[tuple[int, int], ...]:
        """Tensor indices ``(i, j)`` of the full components."""
        return tuple(_INDEX[c] for c in self.full)

    def complete(self, stress: ArrayLike, zz: ArrayLike | None = None) -> FloatArray:
        """A stress in the full layout: full stresses are returned as they are; element
        (in-plane) stresses get ``sigma_zz = zz``, which is 0 in plane stress and must be
        given in plane strain (where it is not zero)."""
        a = np.asarray(stress, dtype=np.float64)
        if a.shape[-1] == self.n_full:
            return a
        if a.shape[-1] != self.n:
            raise ValueError(
                f"stress of shape {a.shape} is not allowed for {self.name}: need "
                f"components {self.components} or {self.full}"
            )
        if zz is None and self.out_of_plane == "strain":
            raise ValueError("plane_strain: the in-plane stress needs sigma_zz (zz) to be completed")
        out = np.zeros((*a.shape[:-1], self.n_full))
        out[..., self.inplane] = a
        if zz is not None:
            out[..., 2] = zz
        return out

    def von_mises(self, stress: ArrayLike, zz: ArrayLike | None = None) -> FloatArray:
        """Von Mises stress (Eq. 29) of stresses in the full or the element layout (the
        latter completed by :meth:`complete`), shape ``(N,)``."""
        return von_mises(self.complete(stress, zz), self.full_layout)

    def normal_factor(self, nu: float) -> float:
        """Element-layout eigenstrain of a unit isotropic normal strain, per normal component:
        1, or ``1 + nu`` in plane strain (the blocked ``eps_zz`` stresses the plane like an
        in-plane strain ``nu``)."""
        return 1.0 + nu if self.out_of_plane == "strain" else 1.0

    def normal_eigenstrain(self, nu: float, value: ArrayLike) -> FloatArray:
        """Element-layout eigenstrain ``(N, n)`` of isotropic normal strains ``value`` ``(N,)``
        (e.g. the thermal strain ``alpha dT``): ``3d`` ``(1, 1, 1, 0, 0, 0)``,
        ``plane_stress`` ``(1, 1, 0)``, ``plane_strain`` ``(1 + nu)(1, 1, 0)``."""
        unit = self.normal_factor(nu) * np.array([c in ("xx", "yy", "zz") for c in self.components], dtype=float)
        eigenstrain: FloatArray = np.asarray(value, dtype=float)[:, None] * unit
        return eigenstrain

    def fe_eigenstrain(self, strain: ArrayLike, nu: float) -> FloatArray:
        """A full-layout eigenstrain (e.g. the creep strain of a point update) as the element
        layout's eigenstrain: its in-plane part, and in plane strain the out-of-plane part
        folded in (with ``eps_zz = 0`` it stresses the plane like ``nu eps_zz (1, 1, 0)``)."""
        full = np.asarray(strain, dtype=np.float64)
        eps = full[:, self.inplane]
        if self.out_of_plane == "strain":
            eps[:, :2] += nu * full[:, [2]]
        return eps


THREE_D = StressLayout("3d", ("xx", "yy", "zz", "yz", "xz", "xy"), ("xx", "yy", "zz", "yz", "xz", "xy"), "none")
PLANE_STRAIN = StressLayout("plane_strain", ("xx", "yy", "xy"), ("xx", "yy", "zz", "xy"), "strain")
PLANE_STRESS = StressLayout("plane_stress", ("xx", "yy", "xy"), ("xx", "yy", "zz", "xy"), "stress")

Model: TypeAlias = StressLayout | str
"""A layout or its name, as the functions below take it."""

LAYOUTS: dict[str, StressLayout] = {la.name: la for la in (THREE_D, PLANE_STRAIN, PLANE_STRESS)}
"""The three layouts by name."""

INPLANE = PLANE_STRAIN.inplane
"""Indices of ``(xx, yy, xy)`` inside the 4-component ``"plane_strain"`` layout."""


def stress_layout(model: Model, field: str = "model") -> StressLayout:
    """The :class:`StressLayout` of a name (or the layout itself); an unknown name raises
    ``ValueError`` naming ``field``, the value and the allowed names."""
    if isinstance(model, StressLayout):
        return model
    layout = LAYOUTS.get(model) if isinstance(model, str) else None
    if layout is None:
        allowed = ", ".join(repr(m) for m in LAYOUTS)
        raise ValueError(f"{field} = {model!r} is not allowed: need one of {allowed}")
    return layout


def _full(model: Model) -> StressLayout:
    """The layout of a full-layout function: ``"3d"`` or ``"plane_strain"`` (or the object)."""
    layout = LAYOUTS.get(model) if isinstance(model, str) else model
    if not (isinstance(layout, StressLayout) and layout.point == layout.full):
        raise ValueError(f"model = {model!r} is not allowed: need one of '3d', 'plane_strain' (a full layout)")
    return layout


def ncomp(model: Model) -> int:
    """Number of Voigt components of a full layout: 6 (``"3d"``) or 4 (``"plane_strain"``)."""
    return _full(model).n_full


def shear_mask(model: Model) -> BoolArray:
    """Boolean mask of the shear components of the layout."""
    n = ncomp(model)
    mask = np.zeros(n, dtype=bool)
    mask[_NORMAL:] = True
    return mask


def identity(model: Model) -> FloatArray:
    """Voigt vector of the second-order identity: ones on the normal components."""
    return (~shear_mask(model)).astype(np.float64)


def _as_points(v: ArrayLike, model: Model) -> FloatArray:
    a = np.asarray(v, dtype=np.float64)
    layout = _full(model)
    if a.shape[-1:] != (layout.n_full,):
        raise ValueError(
            f"Voigt array of shape {a.shape} is not allowed for model {layout.name!r}: "
            f"need shape (N, {layout.n_full}) with components {layout.full}"
        )
    return a


def to_engineering(v: ArrayLike, model: Model) -> FloatArray:
    """Tensor-convention Voigt vector -> engineering convention (shear entries doubled)."""
    a = _as_points(v, model).copy()
    a[..., _NORMAL:] *= 2.0
    return a


def to_tensor(v: ArrayLike, model: Model) -> FloatArray:
    """Engineering-convention Voigt vector -> tensor convention (shear entries halved)."""
    a = _as_points(v, model).copy()
    a[..., _NORMAL:] *= 0.5
    return a


def trace(v: ArrayLike, model: Model) -> FloatArray:
    """Trace (sum of the normal components) of a Voigt vector, shape ``(N,)``."""
    a = _as_points(v, model)
    tr: FloatArray = a[..., 0] + a[..., 1] + a[..., 2]
    return tr


def deviator(stress: ArrayLike, model: Model) -> FloatArray:
    """Deviator ``s = sigma - tr(sigma)/3 I`` (paper Eq. 30) of stress-like Voigt vectors.

    Works equally for strain-like vectors (shear entries are left unchanged).
    """
    a = _as_points(stress, model)
    s = a.copy()
    s[..., :_NORMAL] -= (trace(a, model) / 3.0)[..., None]
    return s


def _ss(s: FloatArray) -> FloatArray:
    """``s : s`` for stress-like Voigt vectors (shear components counted twice)."""
    ss: FloatArray = np.sum(s[..., :_NORMAL] ** 2, axis=-1) + 2.0 * np.sum(s[..., _NORMAL:] ** 2, axis=-1)
    return ss


def von_mises(stress: ArrayLike, model: Model) -> FloatArray:
    """Von Mises equivalent stress ``sigma_bar = sqrt(3/2 s:s)`` [same unit as stress].

    Identical to the paper's Eq. 29,
    ``sqrt(1/2[(s1-s2)^2 + (s2-s3)^2 + (s3-s1)^2] + 3(s12^2 + s23^2 + s31^2))``.
    Returns shape ``(N,)`` (a scalar array for a single vector).
    """
    sbar: FloatArray = np.sqrt(1.5 * _ss(deviator(stress, model)))
    return sbar


def flow_direction(stress: ArrayLike, model: Model, *, engineering: bool = True) -> tuple[FloatArray, FloatArray]:
    """Prandtl--Reuss direction ``n = 3 s / (2 sigma_bar)`` (paper Eq. 31) and ``sigma_bar``.

    Parameters
    ----------
    stress:
        Stress-like Voigt vectors, shape ``(N, ncomp)``.
    model:
        ``"3d"`` or ``"plane_strain"``.
    engineering:
        ``True`` (default): return the gradient ``d sigma_bar / d sigma`` with respect to
        the Voigt stress vector -- shear entries ``3 sigma_ij / sigma_bar`` as in Eq. 31 --
        i.e. a strain-like vector (engineering shear), so that ``d eps_c = dp * n``.
        ``False``: tensor components ``3 s_ij / (2 sigma_bar)``.

    Returns
    -------
    (n, sigma_bar)
        ``n`` of the same shape as ``stress`` and ``sigma_bar`` of shape ``(N,)``.  Where
        ``sigma_bar == 0`` the direction is undefined and ``n`` is returned as zero.
    """
    s = deviator(stress, model)
    sbar = np.sqrt(1.5 * _ss(s))
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(sbar > 0.0, 1.5 / np.where(sbar > 0.0, sbar, 1.0), 0.0)
    n = s * scale[..., None]
    if engineering:
        n[..., _NORMAL:] *= 2.0
    return n, sbar


def deviatoric_projector(model: Model) -> FloatArray:
    """Matrix ``P`` with ``P @ eps = dev(eps)`` in tensor components, ``eps`` engineering.

    So ``2 G P`` maps an engineering strain to the deviatoric stress; normal block
    ``delta_ij - 1/3``, shear diagonal ``1/2``.  Shape ``(ncomp, ncomp)``.
    """
    n = ncomp(model)
    P = np.zeros((n, n))
    P[:_NORMAL, :_NORMAL] = -1.0 / 3.0
    P[np.arange(_NORMAL), np.arange(_NORMAL)] = 2.0 / 3.0
    P[np.arange(_NORMAL, n), np.arange(_NORMAL, n)] = 0.5
    return P


def isotropic_D(lam: float, mu: float, model: Model) -> FloatArray:
    """Isotropic elasticity matrix of a full layout (engineering shear strains) [Pa].

    ``sigma = lam tr(eps) I + 2 mu eps``; for ``"3d"`` identical to
    ``IsotropicElastic.D("3d")``; for ``"plane_strain"`` the 4x4 matrix on
    ``(xx, yy, zz, xy)`` (its ``INPLANE`` block is ``IsotropicElastic.D("plane_strain")``).
    """
    n = ncomp(model)
    D = np.zeros((n, n))
    D[:_NORMAL, :_NORMAL] = lam
    D[np.arange(_NORMAL), np.arange(_NORMAL)] = lam + 2.0 * mu
    D[np.arange(_NORMAL, n), np.arange(_NORMAL, n)] = mu
    return D


def isotropic_stress(K: ArrayLike, G: ArrayLike, strain: ArrayLike, model: Model) -> FloatArray:
    """``D eps = K tr(eps) I + 2 G dev(eps)`` of engineering-shear strains ``(..., ncomp)``, with
    ``K``, ``G`` [Pa] scalars or of the leading shape: the isotropic ``D`` without its matrices."""
    K_, G_ = np.asarray(K, dtype=np.float64), np.asarray(G, dtype=np.float64)
    stress: FloatArray = deviator(to_tensor(strain, model), model) * (2.0 * G_)[..., None]
    stress[..., :_NORMAL] += (K_ * trace(strain, model))[..., None]
    return stress


def isotropic_strain(K: ArrayLike, G: ArrayLike, stress: ArrayLike, model: Model) -> FloatArray:
    """``D⁻¹ sigma = dev(sigma) / (2 G) + tr(sigma) / (9 K) I`` (engineering shears), arguments as
    :func:`isotropic_stress`: the isotropic compliance in closed form."""
    K_, G_ = np.asarray(K, dtype=np.float64), np.asarray(G, dtype=np.float64)
    strain: FloatArray = to_engineering(deviator(stress, model), model) / (2.0 * G_)[..., None]
    strain[..., :_NORMAL] += (trace(stress, model) / (9.0 * K_))[..., None]
    return strain


def isotropic_plus_rank_one(
    bulk: FloatArray, two_mu: FloatArray, c: FloatArray, unit: FloatArray, model: Model
) -> FloatArray:
    """``bulk 1⊗1 + two_mu P + c unit⊗unit`` per point ``(N, ncomp, ncomp)``, ``P`` the deviatoric
    projector (the consistent tangents of the von Mises returns): the rank-one part is the one
    array of that size, the isotropic part is added where it is nonzero, on the normal block and
    the shear diagonal."""
    N, n = unit.shape
    tangent: FloatArray = (c[:, None] * unit)[:, :, None] * unit[:, None, :]
    P = deviatoric_projector(model)
    tangent[:, :_NORMAL, :_NORMAL] += bulk[:, None, None] + two_mu[:, None, None] * P[:_NORMAL, :_NORMAL]
    shear_diagonal = tangent.reshape(N, n * n)[:, _NORMAL * (n + 1) :: n + 1]  # a view
    shear_diagonal += two_mu[:, None] * P.diagonal()[_NORMAL:]
    return tangent


def to_matrix(v: ArrayLike, model: Model, *, engineering: bool = False) -> FloatArray:
    """Voigt vectors ``(N, ncomp)`` -> symmetric 3x3 tensors ``(N, 3, 3)``.

    ``engineering=True`` for strain-like input (shear entries are halved).
    """
    a = _as_points(v, model)
    out = np.zeros((*a.shape[:-1], 3, 3))
    f = 0.5 if engineering else 1.0
    for c, (i, j) in enumerate(_full(model).pairs):
        val = a[..., c] if i == j else f * a[..., c]
        out[..., i, j] = val
        out[..., j, i] = val
    return out


def from_matrix(m: ArrayLike, model: Model, *, engineering: bool = False) -> FloatArray:
    """Symmetric tensors ``(N, 3, 3)`` -> Voigt vectors (shears doubled if ``engineering``).

    For ``"plane_strain"`` the transverse shears ``yz, xz`` are dropped.
    """
    m = np.asarray(m, dtype=np.float64)
    f = 2.0 if engineering else 1.0
    cols = [m[..., i, j] if i == j else f * m[..., i, j] for (i, j) in _full(model).pairs]
    return np.stack(cols, axis=-1)


def condense(C: ArrayLike, keep: ArrayLike, drop: ArrayLike) -> FloatArray:
    """Static condensation ``C_kk - C_kd C_dd^-1 C_dk`` of tangents ``(N, n, n)``.

    The tangent of ``sigma_keep`` with respect to ``eps_keep`` when ``sigma_drop = 0`` is
    enforced (e.g. plane stress: ``keep = INPLANE``, ``drop = [2]``).
    """
    C = np.asarray(C, dtype=np.float64)
    keep = np.asarray(keep)
    drop = np.asarray(drop)
    Ckk = C[..., keep[:, None], keep[None, :]]
    Ckd = C[..., keep[:, None], drop[None, :]]
    Cdk = C[..., drop[:, None], keep[None, :]]
    Cdd = C[..., drop[:, None], drop[None, :]]
    condensed: FloatArray = Ckk - Ckd @ np.linalg.solve(Cdd, Cdk)
    return condensed
