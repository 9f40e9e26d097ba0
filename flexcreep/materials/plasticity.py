"""Rate-independent plasticity at quadrature points (paper Sec. II.B, Eqs. 16–35), mesh-free.

Huber–von Mises yield (Eq. 29) with associated flow (Eqs. 18, 31), isotropic hardening (linear,
or a tabulated uniaxial curve σ̄(ε_p) whose slope is the paper's hardening coefficient A, the
remark after Eq. 31), linear kinematic hardening (Prager) and their mix, and an initial yield
stress that may depend on temperature. Vectorised over points, full Voigt layouts ``"3d"``
and ``"plane_strain"`` of :mod:`flexcreep.materials.tensors` (stress-like vectors in tensor
components, strain-like ones with engineering shears).

Return mapping (backward Euler, radial return): from the trial stress σ_tr = σ_n + D Δε and the
relative deviator ξ_tr = dev(σ_tr) − β_n (β the backstress), with q_tr = √(3/2) |ξ_tr|,

    f(Δp) = q_tr − 3 G Δp − H_k Δp − σ_y(p_n + Δp, T) = 0            (scalar Newton)
    n = 3 ξ_tr / (2 q_tr),  Δε_p = Δp n,  σ = σ_tr − 2 G Δp n,  β = β_n + (2/3) H_k Δp n.

H_k is the kinematic modulus in uniaxial terms (the plastic modulus of a uniaxial test is
H_k + dσ_y/dp). The algorithmic (consistent) tangent, exact derivative of the discrete update
(Simo & Taylor 1985), with N = ξ_tr / |ξ_tr|, θ = 1 − 3 G Δp / q_tr and
θ̄ = 1 / (1 + (H_k + H_iso) / (3G)) − (1 − θ), H_iso = dσ_y/dp at p_n + Δp:

    D_alg = K 1⊗1 + 2 G θ P_dev − 2 G θ̄ N⊗N.

``continuum_tangent`` is the paper's Eq. 27, D_ep = D − D a aᵀ D / (A + aᵀ D a) with
a = ∂F/∂σ (Eq. 31) and A the plastic modulus; it equals D_alg as Δp → 0 (tested).
Yield is a point property: every array of parameters may be per point (shape (N,)).

Tresca (Eqs. 32–34), ``tresca_return``: F = σ1 − σ3 − σ_y(p) on the ordered principal
stresses σ1 ≥ σ2 ≥ σ3 of the trial state (isotropic elasticity keeps the principal axes).
Each active face is a plane n·σ = σ_y in principal space with n = (1, 0, −1) (the main face),
and at an edge also (1, −1, 0) (σ2 = σ3) or (0, 1, −1) (σ1 = σ2). With the active normals as
the columns of 𝐍 (3 × m, m = 1 or 2) and x the m multipliers (Δp = Σx, the work-conjugate of
σ_y), the return solves 𝐍ᵀσ_tr − 2G 𝐍ᵀ𝐍 x − σ_y(p_n + Σx) 𝟏 = 0 by Newton and sets
σ = σ_tr − 2G 𝐍 x (the multi-surface return of de Souza Neto, Perić & Owen, ch. 8). The face is
tried first; when it breaks the ordering the matching edge is taken, so faces, edges and
(for σ1 = σ2 = σ3, no plastic flow) the hydrostatic axis all return correctly. The tangent
is exact: in principal space ∂σ/∂σ_tr = I − 2G 𝐍 (2G 𝐍ᵀ𝐍 + H 𝟏𝟏ᵀ)⁻¹ 𝐍ᵀ, and the rotation of
the principal axes adds 2G (σ_i − σ_j)/(σ_tr,i − σ_tr,j) on each shear pair (the derivative of
an isotropic tensor function; its limit where two trial values coincide). Kinematic hardening
is not offered with Tresca (refused). The Tresca return runs as one compiled loop over the
points (numba, :mod:`flexcreep.materials.compiled`: principal axes by Jacobi rotations, the
face/edge Newton, the tangent and the rotation back). ``tresca_lode_form`` is the paper's Eq. 32 form,
2√J2 cos θ with θ of Eq. 33 and J3 of Eq. 34, equal to σ1 − σ3 (tested).

Creep and plasticity at one point (``creep_plastic_return``), in one local solve as
industrial codes do: von Mises with isotropic hardening and a creep law of
:mod:`flexcreep.materials.creep`, both flowing along the deviator (n = 3s/(2σ̄)). With Δc the
creep and Δp the plastic increment, σ̄ = q_tr − 3G(Δc + Δp) and

    r_c = Δc − φ(σ̄, c_n + Δc) = 0,    r_p = σ̄ − σ_y(p_n + Δp) = 0   (r_p only where plastic),

φ the law's implicit increment over [t0, t1]. A point is plastic when the creep-only solution
still lies outside the yield surface; then the 2 × 2 Newton runs from it. The tangent is
D − (6G²Δ/q_tr) P + 6G² (Δ/q_tr − dΔ/dq_tr) N⊗N with Δ = Δc + Δp and dΔ/dq_tr from the
linearised pair. Kinematic hardening would turn the plastic flow away from the creep flow
(ξ = s − β against s), so it is refused here.

Plane stress (``strain_update``): the 4-component layout with the out-of-plane strain
increment Δε_zz as a local unknown, found by Newton on σ_zz = 0 with the zz entry of D_alg;
the in-plane tangent is D_alg condensed on σ_zz = 0, which is the exact derivative of the
plane-stress update because σ_zz = 0 holds at every converged state.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike

from flexcreep._typing import BoolArray, FloatArray
from flexcreep.materials import tensors
from flexcreep.materials.creep import CreepLaw
from flexcreep.materials.radial_return import radial_return
from flexcreep.materials.thermal import PropertyTable

__all__ = [
    "Hardening",
    "ReturnResult",
    "continuum_tangent",
    "creep_plastic_return",
    "strain_update",
    "tresca_lode_form",
    "tresca_return",
    "tresca_yield_function",
    "von_mises_return",
    "yield_function",
]

PerPoint: TypeAlias = float | FloatArray
"""A parameter or state variable: one value for all points, or one per point (N,)."""

_NEWTON_RTOL = 1e-12  # of σ_y: the local residual at convergence
_NEWTON_MAX = 50


@dataclass(frozen=True)
class Hardening:
    """σ_y(p, T) = σ_y0(T) + R(p) [Pa] and the Prager modulus ``kinematic`` [Pa].

    ``sigma_y0``: initial uniaxial yield stress; ``isotropic``: linear modulus dR/dp;
    ``curve``: rows (ε_p, σ̄) of a uniaxial test, ε_p from 0 upwards and σ̄ non-decreasing
    (R(p) = σ̄(p) − σ̄(0), linear between rows, perfectly plastic beyond the last row: a
    curve is not extrapolated); with a curve, ``sigma_y0`` defaults to σ̄(0) and
    ``isotropic`` must be 0. ``sigma_y0_table``: σ_y0(T) [K → Pa], replacing ``sigma_y0``.
    ``kinematic`` and ``isotropic`` together are mixed hardening."""

    sigma_y0: float | None = None
    isotropic: float = 0.0
    kinematic: float = 0.0
    curve: Sequence[Sequence[float]] | None = None
    sigma_y0_table: PropertyTable | None = None
    name: str = "plasticity"

    def __post_init__(self) -> None:
        n = self.name
        if self.curve is not None:
            rows = np.asarray(self.curve, dtype=float)
            if rows.ndim != 2 or rows.shape[1] != 2 or len(rows) < 2 or rows[0, 0] != 0.0:
                raise ValueError(
                    f"{n}.curve = {self.curve!r} is not allowed: need at least 2 rows "
                    "[plastic strain, stress], the first at plastic strain 0"
                )
            if np.any(np.diff(rows[:, 0]) <= 0) or np.any(np.diff(rows[:, 1]) < 0) or rows[0, 1] <= 0:
                raise ValueError(
                    f"{n}.curve = {self.curve!r} is not allowed: need increasing plastic "
                    "strains and positive, non-decreasing stresses"
                )
            if self.isotropic != 0.0:
                raise ValueError(
                    f"{n}.isotropic = {self.isotropic} is not allowed with {n}.curve: the "
                    "curve's slope is the isotropic modulus"
                )
            object.__setattr__(self, "curve", tuple(map(tuple, rows.tolist())))
            if self.sigma_y0 is None:
                object.__setattr__(self, "sigma_y0", float(rows[0, 1]))
        if self.sigma_y0 is None and self.sigma_y0_table is None:
            raise ValueError(f"{n}.sigma_y0: required (initial yield stress, Pa), or give {n}.curve")
        for key in ("sigma_y0",) if self.sigma_y0_table is None else ():
            v = getattr(self, key)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{n}.{key} = {v!r} is not allowed: need a yield stress > 0 Pa")
        for key in ("isotropic", "kinematic"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{n}.{key} = {v!r} is not allowed: need a modulus >= 0 Pa")

    def initial_yield(self, T: ArrayLike | None, size: int) -> FloatArray:
        """σ_y0 at the points [Pa], shape (size,)."""
        if self.sigma_y0_table is None:
            assert self.sigma_y0 is not None  # __post_init__ requires it without a table
            return np.full(size, float(self.sigma_y0))
        if T is None:
            raise ValueError(f"{self.name}.sigma_y0_table needs a temperature field (T = None)")
        return np.broadcast_to(self.sigma_y0_table(np.asarray(T, dtype=float)), (size,)).astype(float)

    def tabulated(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The curve's plastic strains, stresses and the slope from each row on (0 beyond the
        last row); three empty arrays without a curve."""
        if self.curve is None:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        eps, sig = np.asarray(self.curve).T
        return np.ascontiguousarray(eps), np.ascontiguousarray(sig), np.append(np.diff(sig) / np.diff(eps), 0.0)

    def yield_stress(self, p: FloatArray, sigma_y0: FloatArray) -> tuple[FloatArray, FloatArray]:
        """σ_y(p) and its slope dσ_y/dp (isotropic modulus) at equivalent plastic strains p."""
        if self.curve is None:
            return sigma_y0 + self.isotropic * p, np.full_like(p, self.isotropic)
        eps, sig, slopes = self.tabulated()
        R = np.interp(p, eps, sig) - sig[0]
        H = slopes[np.clip(np.searchsorted(eps, p, side="right") - 1, 0, len(slopes) - 1)]
        return sigma_y0 + R, H


@dataclass
class ReturnResult:
    """The state after a return-mapping step, per point."""

    stress: FloatArray  # σ_{n+1} (N, ncomp), tensor components
    p: FloatArray  # equivalent plastic strain (N,)
    backstress: FloatArray  # β_{n+1} (N, ncomp), deviatoric, tensor components
    plastic_strain_increment: FloatArray  # Δε_p (N, ncomp), engineering shears
    tangent: FloatArray  # D_alg (N, ncomp, ncomp)
    yielding: BoolArray  # bool (N,): the step was plastic
    strain_zz_increment: FloatArray | None = None  # plane stress: Δε_zz (N,) that keeps σ_zz = 0
    creep_increment: FloatArray | None = None  # Δc (N,) of a creep–plasticity update


def _per_point(stress: ArrayLike, *values: ArrayLike) -> tuple[FloatArray, list[FloatArray]]:
    """Stresses as (N, ncomp) and each of ``values`` (scalars or per point) as an (N,) array."""
    points: FloatArray = np.atleast_2d(np.asarray(stress, dtype=float))
    return points, [np.broadcast_to(np.asarray(v, dtype=float), (len(points),)) for v in values]


def _relative_norm(xi: FloatArray) -> FloatArray:
    """|ξ| of stress-like Voigt vectors (shear entries counted twice)."""
    norm: FloatArray = np.sqrt(np.sum(xi[:, :3] ** 2, axis=1) + 2.0 * np.sum(xi[:, 3:] ** 2, axis=1))
    return norm


def yield_function(
    stress: ArrayLike, backstress: ArrayLike, p: ArrayLike, hardening: Hardening, model: str, T: ArrayLike | None = None
) -> FloatArray:
    """F = √(3/2)|dev σ − β| − σ_y(p, T) [Pa] (Eq. 29 with a backstress)."""
    stress = np.atleast_2d(stress)
    xi = tensors.deviator(stress, model) - np.atleast_2d(backstress)
    sy, _ = hardening.yield_stress(np.asarray(p, dtype=float), hardening.initial_yield(T, len(stress)))
    return math.sqrt(1.5) * _relative_norm(xi) - sy


def von_mises_return(
    stress_trial: ArrayLike,
    p_n: PerPoint,
    backstress_n: ArrayLike,
    G: PerPoint,
    K: PerPoint,
    hardening: Hardening,
    model: str = "3d",
    T: ArrayLike | None = None,
) -> ReturnResult:
    """Radial return from trial stresses (N, ncomp) with shear modulus G and bulk modulus K
    [Pa] (scalars or per point); see the module docstring for the equations."""
    sigma_tr, (G, K, p_n) = _per_point(stress_trial, G, K, p_n)
    N = len(sigma_tr)
    beta_n: FloatArray = np.broadcast_to(np.asarray(backstress_n, dtype=float), sigma_tr.shape)
    Hk = hardening.kinematic
    sy0 = hardening.initial_yield(T, N)
    xi = tensors.deviator(sigma_tr, model) - beta_n
    norm = _relative_norm(xi)
    q_tr = math.sqrt(1.5) * norm
    sy, H = hardening.yield_stress(p_n, sy0)
    yielding = q_tr - sy > _NEWTON_RTOL * sy
    dp = np.zeros(N)
    on = np.flatnonzero(yielding)
    if on.size:
        g, q, pn = G[on], q_tr[on], p_n[on]
        x: FloatArray = np.zeros(on.size)
        for _ in range(_NEWTON_MAX):
            s_y, h = hardening.yield_stress(pn + x, sy0[on])
            f = q - (3.0 * g + Hk) * x - s_y
            if np.all(np.abs(f) <= _NEWTON_RTOL * np.maximum(s_y, q)):  # round-off of q counts too
                break
            x = np.maximum(x + f / (3.0 * g + Hk + h), 0.0)
        else:
            raise ArithmeticError(
                f"plastic return mapping did not converge in {_NEWTON_MAX} iterations at "
                f"{int(np.sum(np.abs(f) > _NEWTON_RTOL * s_y))} points"
            )
        dp[on] = x
        H[on] = hardening.yield_stress(pn + x, sy0[on])[1]
    unit = _unit(xi, norm)  # N
    n_flow = math.sqrt(1.5) * unit  # 3ξ/(2q): tensor components
    shear = tensors.shear_mask(model)
    stress = sigma_tr - (2.0 * G * dp)[:, None] * n_flow
    beta = beta_n + ((2.0 / 3.0) * Hk * dp)[:, None] * n_flow
    deps_p = dp[:, None] * np.where(shear, 2.0, 1.0) * n_flow
    theta, theta_bar = np.ones(N), np.zeros(N)
    G_on = G[on]
    theta[on] = 1.0 - 3.0 * G_on * dp[on] / q_tr[on]  # q_tr > σ_y > 0 where yielding
    theta_bar[on] = 1.0 / (1.0 + (Hk + H[on]) / (3.0 * G_on)) - (1.0 - theta[on])
    tangent = tensors.isotropic_plus_rank_one(K, 2.0 * G * theta, -2.0 * G * theta_bar, unit, model)
    return ReturnResult(stress, p_n + dp, beta, deps_p, tangent, yielding)


def _unit(xi: FloatArray, norm: FloatArray) -> FloatArray:
    """ξ/|ξ| per point (N, ncomp); 0 where |ξ| = 0."""
    unit: FloatArray = xi / np.where(norm > 0.0, norm, 1.0)[:, None]
    unit[norm == 0.0] = 0.0
    return unit


def continuum_tangent(
    stress: ArrayLike,
    backstress: ArrayLike,
    p: ArrayLike,
    G: PerPoint,
    K: PerPoint,
    hardening: Hardening,
    model: str = "3d",
    T: ArrayLike | None = None,
) -> FloatArray:
    """The paper's D_ep (Eq. 27) at a plastic state: D − D a aᵀ D / (A + aᵀ D a), a = ∂F/∂σ
    (Eq. 31, engineering shears) and A = H_k + dσ_y/dp; D where F < 0. Shape (N, n, n)."""
    sigma: FloatArray = np.atleast_2d(np.asarray(stress, dtype=float))
    N = len(sigma)
    G = np.broadcast_to(np.asarray(G, dtype=float), (N,))
    K = np.broadcast_to(np.asarray(K, dtype=float), (N,))
    one = tensors.identity(model)
    D = K[:, None, None] * np.outer(one, one) + 2.0 * G[:, None, None] * tensors.deviatoric_projector(model)
    a, _ = tensors.flow_direction(sigma - np.atleast_2d(backstress), model)
    _, A_iso = hardening.yield_stress(np.broadcast_to(np.asarray(p, float), (N,)), hardening.initial_yield(T, N))
    A = hardening.kinematic + A_iso
    Da = np.einsum("nij,nj->ni", D, a)
    plastic = yield_function(sigma, backstress, p, hardening, model, T) >= -1e-9 * hardening.initial_yield(T, N)
    denom = A + np.einsum("ni,ni->n", a, Da)
    correction = Da[:, :, None] * Da[:, None, :] / denom[:, None, None]
    D_ep: FloatArray = D - np.where(plastic[:, None, None], correction, 0.0)
    return D_ep


def strain_update(
    stress_n: ArrayLike,
    strain_increment: ArrayLike,
    p_n: PerPoint,
    backstress_n: ArrayLike,
    G: PerPoint,
    K: PerPoint,
    hardening: Hardening,
    model: str = "3d",
    T: ArrayLike | None = None,
    criterion: str = "von_mises",
    creep: tuple[CreepLaw, PerPoint, float, float] | None = None,
) -> ReturnResult:
    """The return from a strain increment (N, ncomp) of the element model: ``"3d"`` (6),
    ``"plane_strain"`` (4, with ε_zz = 0) or ``"plane_stress"`` (3 in-plane components
    xx, yy, xy; the state arrays in the 4-component layout with σ_zz = 0). The plane-stress
    tangent is the condensed (N, 3, 3) one. ``criterion``: "von_mises" or "tresca";
    ``creep``: (law, c_n, t0, t1), creep in the same local solve (von Mises only)."""
    if criterion not in RETURNS:
        raise ValueError(f"criterion = {criterion!r} is not allowed: need one of {', '.join(RETURNS)}")
    ret: PointReturn = RETURNS[criterion]
    if creep is not None:
        if criterion != "von_mises":
            raise ValueError(
                f"criterion = {criterion!r} with creep is not allowed: creep and plasticity share "
                "one local solve with the von Mises criterion"
            )
        law, c_n, t0, t1 = creep

        def creep_return(
            trial: ArrayLike,
            p_n: PerPoint,
            backstress_n: ArrayLike,
            G: PerPoint,
            K: PerPoint,
            hardening: Hardening,
            model: str,
            T: ArrayLike | None,
        ) -> ReturnResult:
            return creep_plastic_return(trial, p_n, c_n, G, K, hardening, law, t0, t1, model, T)

        ret = creep_return

    scale = hardening.initial_yield(T, len(np.atleast_2d(stress_n)))
    return layout_update(
        lambda trial, layout: ret(trial, p_n, backstress_n, G, K, hardening, layout, T),
        stress_n,
        strain_increment,
        G,
        K,
        model,
        scale,
    )


def layout_update(
    ret: Callable[[FloatArray, str], ReturnResult],
    stress_n: ArrayLike,
    strain_increment: ArrayLike,
    G: PerPoint,
    K: PerPoint,
    model: str,
    scale: FloatArray,
) -> ReturnResult:
    """``ret(trial, layout)`` (a return of the full layout "3d" or "plane_strain") driven by a
    strain increment of the element model; for ``"plane_stress"`` Δε_zz is the local unknown
    of Newton on σ_zz = 0 (|σ_zz| ≤ 1e-12 ``scale``) and the tangent is condensed."""
    N = len(np.atleast_2d(stress_n))
    G_ = np.broadcast_to(np.asarray(G, dtype=float), (N,))
    K_ = np.broadcast_to(np.asarray(K, dtype=float), (N,))
    full = "plane_strain" if model == "plane_stress" else model
    deps = np.atleast_2d(np.asarray(strain_increment, dtype=float))
    sigma_n: FloatArray = np.atleast_2d(np.asarray(stress_n, dtype=float))
    if model != "plane_stress":
        return ret(sigma_n + tensors.isotropic_stress(K_, G_, deps, full), model)
    inplane = tensors.INPLANE
    d4 = np.zeros((N, 4))
    d4[:, inplane] = deps
    lam = K_ - 2.0 * G_ / 3.0
    d4[:, 2] = -lam / (lam + 2.0 * G_) * (deps[:, 0] + deps[:, 1])  # the elastic Δε_zz
    for _ in range(_NEWTON_MAX):
        r = ret(sigma_n + tensors.isotropic_stress(K_, G_, d4, full), "plane_strain")
        szz = r.stress[:, 2]
        if np.all(np.abs(szz) <= _NEWTON_RTOL * scale):
            break
        d4[:, 2] -= szz / r.tangent[:, 2, 2]
    else:
        raise ArithmeticError(f"plane-stress point update: σ_zz = 0 not reached in {_NEWTON_MAX} iterations")
    r.tangent = tensors.condense(r.tangent, inplane, np.array([2]))
    r.strain_zz_increment = d4[:, 2]
    return r


def creep_plastic_return(
    stress_trial: ArrayLike,
    p_n: PerPoint,
    c_n: PerPoint,
    G: PerPoint,
    K: PerPoint,
    hardening: Hardening | None,
    law: CreepLaw,
    t0: float,
    t1: float,
    model: str = "3d",
    T: ArrayLike | None = None,
) -> ReturnResult:
    """Creep (``law``, equivalent creep strain c_n, times t0 → t1 [s] since creep began) and von
    Mises plasticity with isotropic hardening in one local solve; see the module docstring.
    The result's ``plastic_strain_increment`` holds the plastic part, ``creep_increment`` Δc;
    the creep strain increment is Δc n. ``hardening = None``: creep alone."""
    if hardening is not None and hardening.kinematic:
        raise ValueError(
            f"{hardening.name}.kinematic = {hardening.kinematic} is not allowed with creep: creep "
            "and plasticity share one local solve with isotropic hardening"
        )
    sigma_tr, (G, K, p_n, c_n) = _per_point(stress_trial, G, K, p_n, c_n)
    N = len(sigma_tr)
    s = tensors.deviator(sigma_tr, model)
    norm = _relative_norm(s)
    q = math.sqrt(1.5) * norm
    # creep alone: the creep engine's scalar return (flexcreep.materials.radial_return)
    strain_e = tensors.isotropic_strain(K, G, sigma_tr, model)
    creep = radial_return(
        strain_e, c_n, t0, t1, G=G, K=K, law=law, model=model, T=T, tangent=False, name="creep–plasticity update"
    )
    dc, dp = creep.dp.copy(), np.zeros(N)
    if hardening is None:
        plastic: BoolArray = np.zeros(N, dtype=bool)
    else:
        sy0 = hardening.initial_yield(T, N)
        sy = hardening.yield_stress(p_n, sy0)[0]
        plastic = q - 3.0 * G * dc - sy > _NEWTON_RTOL * sy
    on = np.flatnonzero(plastic)
    if on.size:  # 2 × 2 Newton from the creep-only state
        assert hardening is not None  # plastic points exist only with a yield surface
        g, qo, x = G[on], q[on], dc[on]
        y: FloatArray = np.zeros(on.size)
        for _ in range(_NEWTON_MAX):
            sbar = qo - 3.0 * g * (x + y)
            phi, phi_s, phi_p = law.increment(sbar, c_n[on] + x, t0, t1, T, c_n[on])
            s_y, h = hardening.yield_stress(p_n[on] + y, sy0[on])
            rc, rp = x - phi, sbar - s_y
            if np.all(
                (np.abs(rc) <= _NEWTON_RTOL * np.maximum(x, 1e-300) + 1e-300)
                & (np.abs(rp) <= _NEWTON_RTOL * np.maximum(s_y, qo))
            ):
                break
            a, b, c, d = 1.0 + 3.0 * g * phi_s - phi_p, 3.0 * g * phi_s, -3.0 * g, -3.0 * g - h
            det = a * d - b * c
            x = np.maximum(x - (d * rc - b * rp) / det, 0.0)
            y = np.maximum(y - (a * rp - c * rc) / det, 0.0)
        else:
            raise ArithmeticError(f"creep–plasticity update did not converge in {_NEWTON_MAX} iterations")
        dc[on], dp[on] = x, y
    # tangent: d(Δc + Δp)/dq_tr from the linearised residuals at the solution
    sbar = q - 3.0 * G * (dc + dp)
    phi, phi_s, phi_p = law.increment(sbar, c_n + dc, t0, t1, T, c_n)
    H = np.zeros(N) if hardening is None else hardening.yield_stress(p_n + dp, sy0)[1]
    a, b = 1.0 + 3.0 * G * phi_s - phi_p, 3.0 * G * phi_s
    with np.errstate(invalid="ignore", divide="ignore"):
        det = np.asarray(a * (-3.0 * G - H) + 3.0 * G * b, dtype=np.float64)  # float64: numpy 1.24 types it bool
        dx = np.where(plastic, (phi_s * (-3.0 * G - H) + b) / det, phi_s / a)  # ∂Δc/∂q_tr
        dy = np.where(plastic, (3.0 * G * phi_s - a) / det, 0.0)  # ∂Δp/∂q_tr
        unit = np.where(norm[:, None] > 0.0, s / np.where(norm > 0.0, norm, 1.0)[:, None], 0.0)
        total = dc + dp
        ratio = np.where(q > 0.0, total / np.where(q > 0.0, q, 1.0), 0.0)
    n_flow = math.sqrt(1.5) * unit
    stress = sigma_tr - (2.0 * G * total)[:, None] * n_flow
    shear = np.where(tensors.shear_mask(model), 2.0, 1.0)
    tangent = tensors.isotropic_plus_rank_one(
        K, 2.0 * G - 6.0 * G**2 * ratio, 6.0 * G**2 * (ratio - dx - dy), unit, model
    )
    result = ReturnResult(stress, p_n + dp, np.zeros_like(sigma_tr), dp[:, None] * shear * n_flow, tangent, plastic)
    result.creep_increment = dc
    return result


# ------------------------------------------------------------------------------------ Tresca
# the active normals of the face (1, 0, −1), the σ2 = σ3 edge (faces 1−3 and 1−2) and the σ1 = σ2
# edge (faces 1−3 and 2−3), 3 × 2 each (the face's second column unused)
_NORMALS = np.array(
    [
        [[1.0, 0.0], [0.0, 0.0], [-1.0, 0.0]],
        [[1.0, 1.0], [0.0, -1.0], [-1.0, 0.0]],
        [[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]],
    ]
)


def _principal(stress: FloatArray, model: str) -> tuple[FloatArray, FloatArray]:
    """Principal values, descending (N, 3), and axes as columns (N, 3, 3)."""
    values, axes = np.linalg.eigh(tensors.to_matrix(stress, model))
    return values[:, ::-1], axes[:, :, ::-1]


def tresca_yield_function(
    stress: ArrayLike, p: ArrayLike, hardening: Hardening, model: str = "3d", T: ArrayLike | None = None
) -> FloatArray:
    """F = σ1 − σ3 − σ_y(p, T) [Pa] (Eq. 32 in principal stresses)."""
    stress = np.atleast_2d(stress)
    values, _ = _principal(stress, model)
    sy, _ = hardening.yield_stress(
        np.broadcast_to(np.asarray(p, float), (len(stress),)), hardening.initial_yield(T, len(stress))
    )
    return values[:, 0] - values[:, 2] - sy


def tresca_lode_form(stress: ArrayLike, model: str = "3d") -> FloatArray:
    """2√J2 cos θ with θ = (1/3) asin(−3√3 J3 / (2 J2^{3/2})) (Eqs. 32–34; the paper's σ̄ is √J2)."""
    s = tensors.to_matrix(tensors.deviator(np.atleast_2d(stress), model), model)
    J2 = 0.5 * np.einsum("nij,nij->n", s, s)
    J3 = np.linalg.det(s)  # Eq. 34 is the determinant of the deviator
    with np.errstate(invalid="ignore", divide="ignore"):
        arg = np.clip(-1.5 * math.sqrt(3.0) * J3 / np.where(J2 > 0, J2, 1.0) ** 1.5, -1.0, 1.0)
    return np.where(J2 > 0, 2.0 * np.sqrt(J2) * np.cos(np.arcsin(arg) / 3.0), 0.0)


def tresca_return(
    stress_trial: ArrayLike,
    p_n: PerPoint,
    backstress_n: ArrayLike,
    G: PerPoint,
    K: PerPoint,
    hardening: Hardening,
    model: str = "3d",
    T: ArrayLike | None = None,
) -> ReturnResult:
    """Multi-surface Tresca return from trial stresses (N, ncomp); see the module docstring.
    ``backstress_n`` must be zero (no kinematic hardening with Tresca)."""
    if hardening.kinematic:
        raise ValueError(
            f"{hardening.name}.kinematic = {hardening.kinematic} is not allowed with the Tresca "
            "criterion: only isotropic hardening"
        )
    from flexcreep.materials.compiled import tresca_points  # numba: imported where a Tresca return runs

    sigma_tr, (G, K, p_n) = _per_point(stress_trial, G, K, p_n)
    sigma_tr = np.ascontiguousarray(sigma_tr)
    N, nc = sigma_tr.shape
    sy0 = hardening.initial_yield(T, N)
    stress, p, deps_p = np.empty((N, nc)), np.empty(N), np.empty((N, nc))
    tangent, yielding = np.empty((N, nc, nc)), np.empty(N, dtype=bool)
    pairs = np.array(tensors.stress_layout(model).full_layout.pairs, dtype=np.int64)
    contiguous = [np.array(v, dtype=np.float64) for v in (p_n, G, K, sy0)]  # writeable: numba types them so
    failed = tresca_points(
        sigma_tr,
        *contiguous,
        hardening.isotropic,
        *hardening.tabulated(),
        pairs,
        _NORMALS,
        stress,
        p,
        deps_p,
        tangent,
        yielding,
    )
    if failed >= 0:
        raise ArithmeticError(
            f"Tresca return mapping did not converge in {_NEWTON_MAX} iterations at point {failed} "
            f"(trial stress {sigma_tr[failed].tolist()} Pa)"
        )
    return ReturnResult(stress, p, np.zeros_like(sigma_tr), deps_p, tangent, yielding)


def _elastic_D(G: FloatArray, K: FloatArray, model: tensors.Model) -> FloatArray:
    one = tensors.identity(model)
    D: FloatArray = K[:, None, None] * np.outer(one, one) + 2.0 * G[:, None, None] * tensors.deviatoric_projector(model)
    return D


PointReturn: TypeAlias = Callable[
    [ArrayLike, PerPoint, ArrayLike, PerPoint, PerPoint, Hardening, str, ArrayLike | None], ReturnResult
]
"""A return of the full layout: (trial stress, p_n, backstress_n, G, K, hardening, model, T)."""

RETURNS: dict[str, PointReturn] = {"von_mises": von_mises_return, "tresca": tresca_return}
