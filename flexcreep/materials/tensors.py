"""Voigt-vector helpers for the return-mapping layer (mesh-free, numpy only).

Every function is vectorised over a leading axis of quadrature points: a stress or
strain is an array of shape ``(N, ncomp)`` (a single ``(ncomp,)`` vector is accepted and
treated as ``N = 1`` where noted), a scalar field has shape ``(N,)``.

Layouts
-------
Two *full* layouts carry every component that an isotropic creep/plasticity update
needs:

* ``"3d"`` -- 6 components ``(xx, yy, zz, yz, xz, xy)`` (the order of
  :meth:`flexcreep.materials.elastic.IsotropicElastic.D`);
* ``"plane_strain"`` -- 4 components ``(xx, yy, zz, xy)``.  The out-of-plane normal
  component is *kept*: in plane strain the total strain ``eps_zz`` is zero, but the stress
  ``sigma_zz`` and the creep strain ``eps_c,zz`` are not.  The same 4-component layout is
  used internally for plane stress (there ``sigma_zz = 0`` and ``eps_zz`` is unknown),
  see :mod:`flexcreep.materials.return_mapping`.  Transverse shears ``yz, xz`` vanish
  identically in both 2-D models, so they are not stored.

The in-plane subset ``(xx, yy, xy)`` -- the 3-component layout of the 2-D finite-element
links and of ``IsotropicElastic.D("plane_stress" | "plane_strain")`` -- is obtained with
:data:`INPLANE` (indices ``[0, 1, 3]`` of the 4-component layout).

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

from typing import Literal

import numpy as np

__all__ = [
    "FULL_MODELS",
    "COMPONENTS",
    "INPLANE",
    "ncomp",
    "shear_mask",
    "identity",
    "to_engineering",
    "to_tensor",
    "trace",
    "deviator",
    "von_mises",
    "flow_direction",
    "deviatoric_projector",
    "isotropic_D",
    "to_matrix",
    "from_matrix",
    "condense",
]

FullModel = Literal["3d", "plane_strain"]

FULL_MODELS: tuple[str, ...] = ("3d", "plane_strain")
"""Models with a full Voigt layout (all components that an isotropic update needs)."""

COMPONENTS: dict[str, tuple[str, ...]] = {
    "3d": ("xx", "yy", "zz", "yz", "xz", "xy"),
    "plane_strain": ("xx", "yy", "zz", "xy"),
    "plane_stress": ("xx", "yy", "xy"),
}
"""Component names per model.  ``"plane_stress"`` lists its *external* (in-plane) layout."""

INPLANE = np.array([0, 1, 3])
"""Indices of ``(xx, yy, xy)`` inside the 4-component ``"plane_strain"`` layout."""

_NORMAL = 3  # both full layouts start with the three normal components


def _check_model(model: str) -> str:
    if model not in FULL_MODELS:
        allowed = ", ".join(repr(m) for m in FULL_MODELS)
        raise ValueError(f"model = {model!r} is not allowed: need one of {allowed}")
    return model


def ncomp(model: str) -> int:
    """Number of Voigt components of a full layout: 6 (``"3d"``) or 4 (``"plane_strain"``)."""
    return len(COMPONENTS[_check_model(model)])


def shear_mask(model: str) -> np.ndarray:
    """Boolean mask of the shear components of the layout."""
    n = ncomp(model)
    mask = np.zeros(n, dtype=bool)
    mask[_NORMAL:] = True
    return mask


def identity(model: str) -> np.ndarray:
    """Voigt vector of the second-order identity: ones on the normal components."""
    return (~shear_mask(model)).astype(np.float64)


def _as_points(v: np.ndarray, model: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    n = ncomp(model)
    if a.shape[-1:] != (n,):
        raise ValueError(
            f"Voigt array of shape {a.shape} is not allowed for model {model!r}: "
            f"need shape (N, {n}) with components {COMPONENTS[model]}"
        )
    return a


def to_engineering(v: np.ndarray, model: str) -> np.ndarray:
    """Tensor-convention Voigt vector -> engineering convention (shear entries doubled)."""
    a = _as_points(v, model).copy()
    a[..., _NORMAL:] *= 2.0
    return a


def to_tensor(v: np.ndarray, model: str) -> np.ndarray:
    """Engineering-convention Voigt vector -> tensor convention (shear entries halved)."""
    a = _as_points(v, model).copy()
    a[..., _NORMAL:] *= 0.5
    return a


def trace(v: np.ndarray, model: str) -> np.ndarray:
    """Trace (sum of the normal components) of a Voigt vector, shape ``(N,)``."""
    a = _as_points(v, model)
    return a[..., 0] + a[..., 1] + a[..., 2]


def deviator(stress: np.ndarray, model: str) -> np.ndarray:
    """Deviator ``s = sigma - tr(sigma)/3 I`` (paper Eq. 30) of stress-like Voigt vectors.

    Works equally for strain-like vectors (shear entries are left unchanged).
    """
    a = _as_points(stress, model)
    s = a.copy()
    s[..., :_NORMAL] -= (trace(a, model) / 3.0)[..., None]
    return s


def _ss(s: np.ndarray) -> np.ndarray:
    """``s : s`` for stress-like Voigt vectors (shear components counted twice)."""
    return np.sum(s[..., :_NORMAL] ** 2, axis=-1) + 2.0 * np.sum(s[..., _NORMAL:] ** 2, axis=-1)


def von_mises(stress: np.ndarray, model: str) -> np.ndarray:
    """Von Mises equivalent stress ``sigma_bar = sqrt(3/2 s:s)`` [same unit as stress].

    Identical to the paper's Eq. 29,
    ``sqrt(1/2[(s1-s2)^2 + (s2-s3)^2 + (s3-s1)^2] + 3(s12^2 + s23^2 + s31^2))``.
    Returns shape ``(N,)`` (a scalar array for a single vector).
    """
    return np.sqrt(1.5 * _ss(deviator(stress, model)))


def flow_direction(
    stress: np.ndarray, model: str, *, engineering: bool = True
) -> tuple[np.ndarray, np.ndarray]:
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


def deviatoric_projector(model: str) -> np.ndarray:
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


def isotropic_D(lam: float, mu: float, model: str) -> np.ndarray:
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


_PAIRS = {
    "3d": ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)),
    "plane_strain": ((0, 0), (1, 1), (2, 2), (0, 1)),
}


def to_matrix(v: np.ndarray, model: str, *, engineering: bool = False) -> np.ndarray:
    """Voigt vectors ``(N, ncomp)`` -> symmetric 3x3 tensors ``(N, 3, 3)``.

    ``engineering=True`` for strain-like input (shear entries are halved).
    """
    a = _as_points(v, model)
    out = np.zeros(a.shape[:-1] + (3, 3))
    f = 0.5 if engineering else 1.0
    for c, (i, j) in enumerate(_PAIRS[model]):
        val = a[..., c] if i == j else f * a[..., c]
        out[..., i, j] = val
        out[..., j, i] = val
    return out


def from_matrix(m: np.ndarray, model: str, *, engineering: bool = False) -> np.ndarray:
    """Symmetric tensors ``(N, 3, 3)`` -> Voigt vectors (shears doubled if ``engineering``).

    For ``"plane_strain"`` the transverse shears ``yz, xz`` are dropped.
    """
    m = np.asarray(m, dtype=np.float64)
    f = 2.0 if engineering else 1.0
    cols = [m[..., i, j] if i == j else f * m[..., i, j] for (i, j) in _PAIRS[_check_model(model)]]
    return np.stack(cols, axis=-1)


def condense(C: np.ndarray, keep: np.ndarray, drop: np.ndarray) -> np.ndarray:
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
    return Ckk - Ckd @ np.linalg.solve(Cdd, Cdk)
