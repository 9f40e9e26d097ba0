"""Von Mises radial return at quadrature points: the scalar-Newton engine (mesh-free, numpy only).

The one local solver of the inelastic models (paper Sec. II.A, Eqs. 1--8:
``eps = eps_e + eps_c + alpha T``, ``sigma = D eps_e``): today the creep laws of
:mod:`flexcreep.materials.creep` through :class:`CreepReturn`, next a yield model (section
"Extending the engine").  Vectorised over ``N`` points, with the consistent tangent,
error-controlled sub-steps and the plane-stress condition.  The trial/committed state
lives in the material that calls it (:class:`flexcreep.materials.material.CreepState`,
the :class:`~flexcreep.materials.material.Material` protocol).

Algorithm (one step ``[t0, t1]``, isotropic elasticity ``G``, ``K``, scalars or per point)
-----------------------------------------------------------------
1. Elastic trial from the *committed* creep strain:
   ``sigma_tr = D (eps - eps_c,n - eps_th)``, deviator ``s_tr``, von Mises
   ``sbar_tr = sqrt(3/2 s_tr:s_tr)``, direction ``n = 3 s_tr / (2 sbar_tr)`` (Eq. 31).
2. With the flow direction fixed at ``n`` (radial return: the end-of-step deviator is
   parallel to ``s_tr``), the end-of-step equivalent stress is ``sbar = sbar_tr - 3 G dp``
   and only the scalar equation

       ``r(dp) = dp - phi(sbar_tr - 3 G dp, p_n + dp) = 0``,  ``0 <= dp <= sbar_tr / (3 G)``

   remains, ``phi`` the law's implicit increment (:meth:`CreepLaw.increment`).  It is
   solved per point by Newton's method safeguarded with the bracket ``[0, sbar_tr/(3G)]``
   (``r(0) = -phi <= 0``, ``r(sbar_tr/3G) = dp_max > 0`` when the rate vanishes at zero
   stress): a Newton iterate leaving the bracket, or one not halving the step of two
   iterations before, is replaced by bisection (the classic ``rtsafe`` rule).
   Convergence: ``|r| <= rtol * dp`` **and** ``3G |r| <= rtol * sbar`` (up to the floating
   resolution of ``sbar_tr``), default ``rtol = 1e-12``; a final Newton correction polishes
   the converged value.  A point that does not converge in ``max_iter`` iterations, or a
   NaN anywhere, raises :class:`FloatingPointError` naming the point index and values.
3. ``eps_c = eps_c,n + dp n`` (engineering shear), ``sigma = sigma_tr - 2 G dp n``
   (the deviator scaled by ``sbar / sbar_tr``, the pressure unchanged), ``p = p_n + dp``.

Consistent tangent
------------------
Differentiating step 3 with ``d sbar_tr = 2 G n : d eps`` and, from ``r = 0``,
``d dp / d sbar_tr = k h``, ``h = phi_s / (1 + 3 G k phi_s - phi_p)``
(``phi_s = d phi/d sigma``, ``phi_p = d phi/d p``, derivatives at the solution):

    ``D_alg = D - (6 G^2 dp / sbar_tr) P + 4 G^2 (dp / sbar_tr - k h) n (x) n``

with ``P`` the deviatoric projector (:func:`tensors.deviatoric_projector`, ``2 G P eps`` =
deviatoric stress of an engineering strain) and ``n`` in *tensor* components
(``3 s / (2 sbar)``).  The first correction is the radial scaling of the deviator, the
second the change of ``dp`` with the trial stress.  ``D_alg`` is symmetric.  Points with
``sbar_tr = 0`` or ``dp = 0`` return ``D`` exactly.  (Perfect plasticity, ``k h = 1/(3G)``,
recovers the classical radial-return tangent.)

Sub-steps (``CreepState(substep_tol=...)``; default off)
-------------------------------------------------------
One step holds ``sbar`` at its end value over ``[t0, t1]``: exact where the stress is
constant (every time-hardening law then follows its creep curve for any step), first
order where creep relaxes the stress within the step (fixed-strain relaxation to 20 % of
``s0`` in 10 uniform steps: 7.4 % off).  With ``substep_tol`` set, a step is split per
point into sub-steps, each the backward-Euler return above over its own times
``[t_a, t_b]`` (time-hardening laws see them), along the mechanical strain
``eps - eps_th`` interpolated linearly between the start of the step (from the
committed state, ``D^-1 sigma_n + eps_c,n``) and its end.

* Error estimate: holding ``sbar`` at its end value over a (sub-)step over which it
  changes by ``d sbar`` over-estimates the increment by ``phi_s |d sbar| / 2`` (leading
  term), a stress error ``3 G k phi_s |d sbar| / 2``; a (sub-)step is accepted when that
  error is at most ``substep_tol * max(sbar_a, sbar_b)``.  It vanishes without creep and
  where the stress does not change, so the whole step is tried first and only points
  that relax are sub-stepped (the others keep the single-step result bit for bit).
* Sizes are dyadic fractions ``2^-m`` of the step: a rejected sub-step is halved as
  often as the (quadratic) estimate asks, one with an estimate below ``substep_tol / 4``
  lets the next double.  The grid is chosen by the first update of a step and kept by
  the step's later updates (:class:`CreepState`), so that within a Newton iteration the
  update is smooth in the strain and the tangent below is its exact derivative (a grid
  re-chosen at every update would switch where an estimate crosses a threshold, and the
  result jump by about ``substep_tol``: enough to stall a tight Newton).  More than
  10^4 sub-steps, or one below ``2^-40`` of the step, raise :class:`FloatingPointError`
  naming the point.
* Accuracy: the relaxation damps the local errors; the error of a fixed-strain Norton
  relaxation is about ``sqrt(substep_tol / 2n)`` (0.27 % at ``1e-4``, n = 5, 10 steps).
* The path: linear in the strain is exact for a held strain or a steady creep rate.  It is
  not where the strain follows a curved creep curve within a step at constant stress --
  primary creep (``t^n``, ``n < 1``) under a constant load, worst in a first step from
  ``t = 0`` -- and there the single step, exact, is better (Bailey--Norton, 50 geometric
  steps from 100 s: 25 % too little creep in the first step, 2.5 % at 1e6 s; the paper
  arm's creep phase under gravity: end sag 2.9 % off for Andrade instead of 4e-5).
  Where the global solver finds some strains only at the step ends (free lateral faces), their
  linear path costs a first-order error too (uniaxial relaxation, 10 steps: 0.73 %).
  A load applied at once is an elastic step ``t1 = t0`` (as the creep phase does at
  ``t = 0``); a step that also creeps ramps it over the step.

Tangent through the sub-steps: with ``D_alg`` of each sub-step at fixed start state and
the sensitivity ``x_q = (phi_p + phi_p0) / (1 + 3 G k phi_s - phi_p)`` of its increment to
the start value ``q`` (``phi_p0`` from :meth:`CreepLaw.dphi_dp0`, nonzero for
strain-hardening Bailey--Norton), the derivatives ``E = d eps_c / d eps_1`` and
``Q = d q / d eps_1`` are carried from sub-step to sub-step (``f_b`` its end fraction):

    ``d e_tr = f_b I - E``,  ``d sigma = D_alg d e_tr - 2 G k n (x) (x_q Q)``,
    ``E <- f_b I - D^-1 d sigma``,  ``Q <- Q + x_sbar 2 G n . d e_tr + x_q Q``

(``eps_c = eps_mech - D^-1 sigma``; ``x_sbar = h`` of the single step).  The
last sub-step's ``d sigma`` is the tangent; it is not symmetric in general (the nodal
solver's LU does not need it to be).

Layouts (:class:`~flexcreep.materials.tensors.StressLayout`)
-----------------------------------------------------------
The engine works on the full layouts (:attr:`StressLayout.full`); a material passes its
layout's point components (:attr:`StressLayout.point`):

* ``"3d"``: 6 components ``(xx, yy, zz, yz, xz, xy)``.
* ``"plane_strain"``: 4 components ``(xx, yy, zz, xy)`` for the total strain, thermal
  strain, stress, creep strain and the 4x4 tangent.  The caller passes ``eps_zz = 0``
  (a non-zero value gives generalised plane strain); ``sigma_zz`` and ``eps_c,zz`` are
  computed.  The finite-element in-plane blocks are ``[:, INPLANE]`` /
  ``[:, INPLANE][:, :, INPLANE]`` (:data:`tensors.INPLANE` = ``[0, 1, 3]``).
* ``"plane_stress"``: ``sigma_zz = 0`` (what the 2-D finite-element links use).  Input and
  output are in-plane: total strain ``(xx, yy, gamma_xy)``, stress ``(xx, yy, xy)``, 3x3
  tangent.  Per point, a local Newton iteration on the out-of-plane total strain
  ``eps_zz`` drives ``sigma_zz`` of the 4-component update to zero (its derivative is the
  ``zz`` entry of the exact 4x4 tangent, so it converges quadratically from the elastic
  predictor); the returned tangent is the static condensation
  ``C_ab - C_a,zz C_zz,b / C_zz,zz``.  With sub-steps, ``eps_zz`` is interpolated like
  the other strains and ``sigma_zz = 0`` holds at the end of the step; the sub-steps are
  chosen in the first local iteration and kept for the others (no switching of the grid
  inside the local Newton iteration, which would stall it).  The creep strain is stored
  with 4 components ``(xx, yy, zz, xy)`` (it has a ``zz`` part) and ``eps_zz`` is stored
  too.  The thermal
  strain may be given in-plane (3 components; then ``eps_th,zz = 0`` is assumed, which
  changes only the reported ``eps_zz``, never the in-plane stresses) or with 4 components.

Dynamic creep coefficient ``k``
-------------------------------
The paper (p. after Eq. 12) treats creep in a multibody system as *dynamic creep* and
premultiplies the steady-state creep strain by an experimental coefficient ``k``,
``0.5 < k < 1``.  The engine implements this as a scaling of the creep strain increment:
the material creeps by ``k dp_law`` where ``dp_law`` is the law's increment with the
law's own hardening variable ``q = p / k`` (the unscaled creep strain).  Under constant
stress the creep strain is therefore exactly ``k`` times the law's creep curve, for time-
and strain-hardening laws alike, and stress relaxation is computed consistently with the
scaled strain (``sbar = sbar_tr - 3 G k dp_law`` enters the law).  Default ``k = 1``.

Extending the engine: a new inelastic model
-------------------------------------------
Everything above but step 2's scalar equation is the same for every isotropic von Mises
mechanism: trial state, flow direction, bracket and safeguarded Newton, stress and strain
update, the tangent ``D_alg = D - a P + b n (x) n``, sub-steps, plane stress.  A model
is therefore one object with the :class:`ReturnModel` interface: its scale ``k``, whether
it is ``rate_dependent`` (only then is a step ``t1 = t0`` elastic), a ``label`` and the
residual ``r(x) = R(x, sbar_tr, p1 = q_n + x, q0 = q_n)`` of its own
increment ``x`` with three partials (``dR/dsbar_tr``, ``dR/dp1``, and ``dR/dq0`` at the
solution); the engine takes ``d x / d sbar_tr = -R_sbar / r'`` and
``d x / d q_n = -(R_p1 + R_q0) / r'`` for the tangent and the sub-step chain.  A creep
law is ``R = x - phi(sbar_tr - c x, p1)`` (:class:`CreepReturn`).  A von Mises yield
model with hardening ``sigma_y(p)`` (``k = 1``, ``c = 3 G``) is

    ``R = x - (sbar_tr - sigma_y(q_n + x)) / (3 G)``,  ``r' = 1 + H / (3 G)``,
    ``R_sbar = -1 / (3 G)``,  ``R_p1 = H / (3 G)``,  ``R_q0 = 0``  (``H = sigma_y'``):

negative at ``x = 0`` exactly where the trial stress is outside the yield surface, it
gives ``d x / d sbar_tr = 1 / (3 G + H)`` and so the classical consistent tangent of
radial return (Simo & Taylor).  Creep and plasticity at one point share the direction
``n``, so one local solve has the total equivalent increment as its scalar, the creep
increment following from ``phi`` at the end-of-step stress (a law hardening with its own
``p`` adds a second unknown).  A criterion that is not von Mises (Tresca's corners) does
not return radially and needs its own return on the same material protocol.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike

from flexcreep._typing import BoolArray, FloatArray, IndexArray

from . import tensors
from .creep import CreepLaw, Times
from .tensors import StressLayout

__all__ = [
    "CreepReturn",
    "ReturnModel",
    "ReturnResult",
    "plane_stress_return",
    "radial_return",
    "substepped_return",
]

_EPS = np.finfo(np.float64).eps


class ReturnResult(NamedTuple):
    """Output of :func:`radial_return` / :func:`plane_stress_return` (arrays over points).

    ``stress`` [Pa] and ``tangent`` [Pa] in the model's stress layout, ``creep_increment``
    (engineering shear, internal layout: 6 comps for ``"3d"``, 4 otherwise) [-], ``dp``
    the equivalent creep-strain increment [-], ``sbar`` the end-of-step von Mises stress
    [Pa], ``iterations`` the largest number of Newton iterations used, ``eps_zz`` the
    out-of-plane total strain (plane stress only, else ``None``).
    """

    stress: FloatArray
    tangent: FloatArray | None
    creep_increment: FloatArray
    dp: FloatArray
    sbar: FloatArray
    iterations: int
    eps_zz: FloatArray | None = None


def _fmt(v: ArrayLike) -> str:
    return np.array2string(np.asarray(v, dtype=float), precision=17, separator=", ")


def _first_bad(mask: BoolArray) -> int:
    return int(np.flatnonzero(mask)[0])


class _TangentParts(NamedTuple):
    """Pieces of ``D_alg = D - a P + b n (x) n`` (``K``, ``G``, ``a``, ``b`` over points, ``D``
    isotropic of ``K``, ``G``)."""

    K: FloatArray
    G: FloatArray
    a: FloatArray
    b: FloatArray
    n_t: FloatArray
    layout: StressLayout

    def assemble(self, sel: slice | BoolArray = slice(None)) -> FloatArray:
        return tensors.isotropic_plus_rank_one(
            self.K[sel], 2.0 * self.G[sel] - self.a[sel], self.b[sel], self.n_t[sel], self.layout
        )


class _Step(NamedTuple):
    """One backward-Euler step (internal): its result, the tangent pieces, the sensitivity
    ``phi_s = -d r / d sbar_tr`` of the model's increment to the stress at the solution (a
    creep law's ``d phi / d sigma``), and the sensitivities of the model's increment
    ``x = dp / k``: ``x_sbar = d x / d sbar_tr`` and ``x_q = d x / d q_n`` (the
    start-of-step hardening variable ``q_n = p_n / k``).  All zero where ``dp = 0``."""

    result: ReturnResult
    parts: _TangentParts
    phi_s: FloatArray
    x_sbar: FloatArray
    x_q: FloatArray


class ReturnModel(Protocol):
    """An inelastic mechanism on the engine: the scalar equation of its own increment ``x``.

    The extension point of the engine (module docstring, "Extending the engine").  With the
    trial von Mises stress ``sbar_tr``, ``c = 3 G k`` and the start-of-step hardening
    variable ``q_n = p_n / k`` (arrays over the active points), the engine finds the root
    of ``r(x) = R(x, sbar_tr, p1 = q_n + x, q0 = q_n)`` in ``[0, sbar_tr / c]``; ``r`` must
    increase with ``x``, be negative at ``x = 0`` where the mechanism is active and
    positive at ``x = sbar_tr / c`` (the end-of-step stress ``sbar_tr - c x`` is then zero).
    The material's equivalent increment is ``dp = k x``.
    """

    @property
    def k(self) -> float:
        """Scale of the material's increment ``dp = k x`` (1 but for dynamic creep)."""
        ...

    @property
    def rate_dependent(self) -> bool:
        """Whether the mechanism acts only over steps of some duration (creep: a step
        ``t1 = t0`` is elastic and the engine skips it); a yield model acts in any step."""
        ...

    @property
    def label(self) -> str:
        """What the mechanism is, for error messages (e.g. ``"creep law Norton"``)."""
        ...

    def residual(
        self,
        x: FloatArray,
        sbar_tr: FloatArray,
        c: FloatArray,
        q_n: FloatArray,
        t0: Times,
        t1: Times,
        T: FloatArray | None,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(r, dr/dx, dR/d sbar_tr, dR/d p1)``: the residual, its total derivative and
        the partials at fixed ``x`` (consistent tangent, sub-step error)."""
        ...

    def dr_dq0(
        self,
        x: FloatArray,
        sbar_tr: FloatArray,
        c: FloatArray,
        q_n: FloatArray,
        t0: Times,
        t1: Times,
        T: FloatArray | None,
    ) -> FloatArray:
        """``dR / d q0`` at the solution: the dependence on the start-of-step ``q_n`` other
        than through ``p1`` (zero but for a law integrating from ``p0``)."""
        ...


@dataclass(frozen=True)
class CreepReturn:
    """A creep law on the engine (:class:`ReturnModel`): ``R = x - phi(sbar_tr - c x, p1; p0 = q0)``
    with ``phi`` the law's implicit increment (:meth:`CreepLaw.increment`) and ``k`` the
    dynamic-creep coefficient."""

    law: CreepLaw
    k: float = 1.0
    rate_dependent = True

    @property
    def label(self) -> str:
        return f"creep law {type(self.law).__name__}"

    def residual(
        self,
        x: FloatArray,
        sbar_tr: FloatArray,
        c: FloatArray,
        q_n: FloatArray,
        t0: Times,
        t1: Times,
        T: FloatArray | None,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        phi, ds, dq = self.law.increment(sbar_tr - c * x, q_n + x, t0, t1, T, p0=q_n)
        return x - phi, 1.0 + c * ds - dq, -ds, -dq

    def dr_dq0(
        self,
        x: FloatArray,
        sbar_tr: FloatArray,
        c: FloatArray,
        q_n: FloatArray,
        t0: Times,
        t1: Times,
        T: FloatArray | None,
    ) -> FloatArray:
        return -self.law.dphi_dp0(sbar_tr - c * x, q_n + x, t0, t1, T, p0=q_n)


def _backward_euler(
    ee: FloatArray,
    p_n: ArrayLike,
    t0: Times,
    t1: Times,
    *,
    G: float | FloatArray,
    K: float | FloatArray,
    inelastic: ReturnModel,
    layout: StressLayout,
    T: ArrayLike | None,
    rtol: float,
    max_iter: int,
    name: str,
    points: IndexArray | None = None,
) -> _Step:
    """The radial return of one step (module docstring, steps 1--3) in a full ``layout``;
    ``t0``, ``t1`` floats or per-point arrays.  ``points`` are the indices reported in error
    messages."""
    N = ee.shape[0]

    def label(i: int) -> int:
        return int(i) if points is None else int(points[i])

    p_n = np.broadcast_to(np.asarray(p_n, dtype=np.float64), (N,))
    bad = ~np.all(np.isfinite(ee), axis=1) | ~np.isfinite(p_n)
    if np.any(bad):
        i = _first_bad(bad)
        raise FloatingPointError(
            f"{name}: non-finite input at point {label(i)}: elastic trial strain {_fmt(ee[i])}, p = {p_n[i]!r}"
        )
    Tarr = None if T is None else np.broadcast_to(np.asarray(T, dtype=np.float64), (N,))
    t0a = np.broadcast_to(np.asarray(t0, dtype=np.float64), (N,))
    t1a = np.broadcast_to(np.asarray(t1, dtype=np.float64), (N,))
    scalar_times = np.ndim(t0) == 0 and np.ndim(t1) == 0

    def times(idx: IndexArray) -> tuple[Times, Times]:
        return (t0, t1) if scalar_times else (t0a[idx], t1a[idx])

    G, K = (np.broadcast_to(np.asarray(m, dtype=np.float64), (N,)) for m in (G, K))
    sig_tr = tensors.isotropic_stress(K, G, ee, layout)
    s_tr = tensors.deviator(sig_tr, layout)
    n_eng, sbar_tr = tensors.flow_direction(sig_tr, layout)
    k = inelastic.k
    c3 = 3.0 * G * k
    q_n = p_n / k  # the model's own (unscaled) hardening variable

    x = np.zeros(N)  # the model's increment, dp / k
    r_sbar = np.zeros(N)  # partials of the residual at the solution
    r_p1 = np.zeros(N)
    r_x = np.ones(N)
    iterations = 0

    # A deviator at the rounding level of the trial stress (e.g. a hydrostatic state,
    # whose computed deviator is ~1e-16 |sigma| instead of 0) has no direction: no creep.
    noise = 16.0 * _EPS * np.max(np.abs(sig_tr), axis=1)
    active = np.flatnonzero((sbar_tr > noise) & ((t1a > t0a) | (not inelastic.rate_dependent)))
    if active.size:

        def evaluate(idx: IndexArray, xv: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
            Ti = None if Tarr is None else Tarr[idx]
            with np.errstate(all="ignore"):
                return inelastic.residual(xv, sbar_tr[idx], c3[idx], q_n[idx], *times(idx), Ti)

        # x = 0: the model is inactive where r(0) >= 0 (a creep law: phi(sbar_tr, q_n) <= 0).
        r, dr, ds, dq = evaluate(active, np.zeros(active.size))
        if np.any(np.isnan(r)):
            j = _first_bad(np.isnan(r))
            i = int(active[j])
            raise FloatingPointError(
                f"{name}: {inelastic.label} returned NaN at point {label(i)}: "
                f"sigma_bar = {sbar_tr[i]!r}, p = {p_n[i]!r}, t0 = {t0a[i]!r}, t1 = {t1a[i]!r}"
            )
        creeping = r < 0.0
        idx = active[creeping]
        r, dr = r[creeping], dr[creeping]
        # annotated: numpy 2 would infer 1-d shapes from np.zeros and refuse the general ones below
        xv: FloatArray = np.zeros(idx.size)
        lo: FloatArray = np.zeros(idx.size)
        hi = sbar_tr[idx] / c3[idx]
        dx = hi - lo
        dx_old = dx.copy()
        for it in range(1, max_iter + 1):
            if idx.size == 0:
                break
            iterations = it
            with np.errstate(all="ignore"):
                step = r / dr
                xn = xv - step
                slow = np.abs(step) > 0.5 * np.abs(dx_old)
                bis = ~np.isfinite(xn) | (xn <= lo) | (xn >= hi) | slow
            dx_old = dx
            dx = np.where(bis, 0.5 * (hi - lo), step)
            xv = np.where(bis, 0.5 * (lo + hi), xn)
            r, dr, ds, dq = evaluate(idx, xv)
            lo = np.where(r < 0.0, xv, lo)
            hi = np.where(r > 0.0, xv, hi)
            sb_tr = sbar_tr[idx]
            sbar = sb_tr - c3[idx] * xv
            tol = np.minimum(rtol * xv, (rtol * sbar + 8.0 * _EPS * sb_tr) / c3[idx])
            conv = (np.abs(r) <= tol) | (hi - lo <= 4.0 * _EPS * hi)
            if np.any(conv):
                ic = idx[conv]
                with np.errstate(all="ignore"):
                    polished = xv[conv] - r[conv] / dr[conv]
                ok = np.isfinite(polished) & (polished >= lo[conv]) & (polished <= hi[conv])
                x[ic] = np.where(ok, polished, xv[conv])
                r_x[ic] = dr[conv]
                r_sbar[ic] = ds[conv]
                r_p1[ic] = dq[conv]
                keep = ~conv
                idx, xv, lo, hi, r, dr = idx[keep], xv[keep], lo[keep], hi[keep], r[keep], dr[keep]
                dx, dx_old = dx[keep], dx_old[keep]
        if idx.size:
            i, j = int(idx[0]), 0
            raise FloatingPointError(
                f"{name}: {inelastic.label}: Newton iteration did not converge in {max_iter} iterations at "
                f"point {label(i)} ({idx.size} point(s) unconverged): sigma_bar_trial = "
                f"{sbar_tr[i]!r}, p = {p_n[i]!r}, dp = {k * xv[j]!r}, residual = {r[j]!r}, "
                f"bracket = [{k * lo[j]!r}, {k * hi[j]!r}], t0 = {t0a[i]!r}, t1 = {t1a[i]!r}"
            )

    dp = k * x
    sbar = sbar_tr - c3 * x
    with np.errstate(all="ignore"):
        factor = np.where(dp > 0.0, c3 * x / np.where(sbar_tr > 0, sbar_tr, 1.0), 0.0)
    stress = sig_tr - factor[:, None] * s_tr
    creep_inc = dp[:, None] * n_eng

    # Consistent tangent D_alg = D - a P + b n (x) n (n in tensor components);
    # a = b = 0 exactly where dp = 0, so D_alg = D there.
    on = dp > 0.0
    r_q0 = np.zeros(N)
    if np.any(on):  # the start-of-step sensitivity (strain-hardening laws integrating from p0)
        io = np.flatnonzero(on)
        with np.errstate(all="ignore"):
            r_q0[io] = inelastic.dr_dq0(
                x[io], sbar_tr[io], c3[io], q_n[io], *times(io), None if Tarr is None else Tarr[io]
            )
    n_t = tensors.to_tensor(n_eng, layout)
    phi_s = -r_sbar
    with np.errstate(all="ignore"):
        x_sbar = np.where(on, phi_s / r_x, 0.0)  # d x / d sbar_tr
        x_q = np.where(on, -(r_p1 + r_q0) / r_x, 0.0)  # d x / d q_n
        a = np.where(on, 2.0 * G * factor, 0.0)  # 6 G^2 dp / sbar_tr
        b = np.where(on, 4.0 * G * G * (dp / np.where(on, sbar_tr, 1.0) - k * x_sbar), 0.0)
    parts = _TangentParts(K, G, a, b, n_t, layout)

    finite = np.isfinite(dp) & np.isfinite(a) & np.isfinite(b)
    bad = ~np.all(np.isfinite(stress), axis=1) | ~finite
    if np.any(bad):
        i = _first_bad(bad)
        raise FloatingPointError(
            f"{name}: non-finite result at point {label(i)}: stress {_fmt(stress[i])}, "
            f"dp = {dp[i]!r}, "
            f"sigma_bar_trial = {sbar_tr[i]!r}, d r/d sigma_bar = {r_sbar[i]!r}, "
            f"d r/d p = {r_p1[i]!r}"
        )
    result = ReturnResult(stress, None, creep_inc, dp, sbar, iterations)
    return _Step(result, parts, phi_s, x_sbar, x_q)


def radial_return(
    strain_e_trial: ArrayLike,
    p_n: ArrayLike,
    t0: float,
    t1: float,
    *,
    G: float | FloatArray,
    K: float | FloatArray,
    law: CreepLaw,
    model: tensors.Model = "3d",
    T: ArrayLike | None = None,
    k: float = 1.0,
    rtol: float = 1e-12,
    max_iter: int = 100,
    tangent: bool = True,
    name: str = "creep",
) -> ReturnResult:
    """One backward-Euler radial return (no sub-steps) for ``"3d"`` or ``"plane_strain"``.

    Parameters
    ----------
    strain_e_trial:
        Elastic trial strain ``eps - eps_c,n - eps_th`` (engineering shear), shape
        ``(N, 6)`` or ``(N, 4)``.
    p_n:
        Committed equivalent creep strain, shape ``(N,)``.
    t0, t1:
        Step [s], ``0 <= t0 <= t1``.
    G, K:
        Shear and bulk moduli [Pa], scalars or ``(N,)``.
    law:
        The creep law.
    model:
        ``"3d"`` or ``"plane_strain"`` (4-component layout).
    T:
        Temperature [K], scalar or ``(N,)``, or ``None``.
    k:
        Dynamic-creep coefficient (see the module docstring).
    rtol, max_iter:
        Newton tolerance and iteration limit.
    tangent:
        Compute the consistent tangent (else ``None``).
    name:
        Prefix of error messages.

    Raises
    ------
    FloatingPointError
        Non-finite input or output at a point, or a point whose Newton iteration does not
        converge (the message names the point index and its values).
    """
    step = _backward_euler(
        np.asarray(strain_e_trial, dtype=np.float64),
        p_n,
        t0,
        t1,
        G=G,
        K=K,
        inelastic=CreepReturn(law, k),
        layout=tensors._full(model),
        T=T,
        rtol=rtol,
        max_iter=max_iter,
        name=name,
    )
    return step.result._replace(tangent=step.parts.assemble() if tangent else None)


_MAX_SUBSTEPS = 10_000
"""Sub-steps (accepted and rejected) a point may take in one step before it is an error."""
_MIN_LEVEL = 40
"""Finest sub-step, ``2**-_MIN_LEVEL`` of the step."""


def _local_error(step: _Step, sbar_start: FloatArray, c3: FloatArray) -> FloatArray:
    """Estimated error of a backward-Euler (sub-)step relative to the equivalent stress.

    The step holds ``sigma_bar`` at its end value; with ``sigma_bar`` varying linearly from
    ``sbar_start`` the increment is over-estimated by ``phi_s |d sigma_bar| / 2``, i.e. a
    stress error ``3 G k phi_s |d sigma_bar| / 2`` (module docstring).  NaN where the
    estimate cannot be formed (so that it fails every ``<= tol`` test).
    """
    sbar_end = step.result.sbar
    with np.errstate(all="ignore"):
        scale = np.maximum(sbar_start, sbar_end)
        est = 0.5 * c3 * step.phi_s * np.abs(sbar_end - sbar_start) / scale
    error: FloatArray = np.where(step.result.dp > 0.0, est, 0.0)
    return error


def _levels(est: FloatArray, tol: float) -> FloatArray:
    """Halvings of a sub-step whose estimate is ``est > tol`` (the estimate is quadratic in
    the sub-step), at least 1; 4 where it is not finite."""
    with np.errstate(all="ignore"):
        m = np.ceil(0.5 * np.log2(est / tol))
    levels: FloatArray = np.where(np.isfinite(m), np.maximum(m, 1.0), 4.0)
    return levels


def substepped_return(
    mech0: FloatArray,
    mech1: FloatArray,
    creep_n: FloatArray,
    p_n: FloatArray,
    t0: float,
    t1: float,
    *,
    substep_tol: float | None,
    G: float | FloatArray,
    K: float | FloatArray,
    inelastic: ReturnModel,
    layout: StressLayout,
    T: ArrayLike | None,
    rtol: float,
    max_iter: int,
    name: str,
    sizes: FloatArray | None = None,
) -> tuple[ReturnResult, FloatArray]:
    """The update of a step with error-controlled sub-steps in a full ``layout``.

    ``mech0``/``mech1``: mechanical strain ``eps - eps_th`` at the start/end of the step
    (linearly interpolated in between), ``creep_n``/``p_n``: the committed creep strain and
    ``p``.  Returns the result (with the full tangent ``d sigma / d mech1``) and the
    sub-step sizes taken, ``(N, m)`` fractions of the step padded with zeros.  Given
    ``sizes``, the same sub-steps are taken again without error control (a fixed grid: the
    update is then smooth in the strain, for a local Newton iteration around it).
    """
    step_of = functools.partial(
        _backward_euler, inelastic=inelastic, layout=layout, rtol=rtol, max_iter=max_iter, name=name
    )
    k = inelastic.k
    N, nc = mech1.shape
    G, K = (np.broadcast_to(np.asarray(m, dtype=np.float64), (N,)) for m in (G, K))
    whole = step_of(mech1 - creep_n, p_n, t0, t1, G=G, K=K, T=T)
    res = whole.result
    C = whole.parts.assemble()
    single = np.ones((N, 1))
    if substep_tol is None or not t1 > t0:
        return res._replace(tangent=C), single
    c3 = 3.0 * G * k
    sbar0 = tensors.von_mises(tensors.isotropic_stress(K, G, mech0 - creep_n, layout), layout)
    replay = sizes is not None
    if sizes is not None:  # replay
        redo = np.flatnonzero(sizes[:, 1] > 0.0) if sizes.shape[1] > 1 else np.zeros(0, dtype=int)
    else:
        est = _local_error(whole, sbar0, c3)
        redo = np.flatnonzero(~(est <= substep_tol))
    if redo.size == 0:
        return res._replace(tangent=C), single

    # March the points in `redo` through dyadic sub-steps [f, f + h] of the step, each its
    # own (vectorised: every pass advances all unfinished points by one attempt).
    stress, dp, sbar = res.stress.copy(), res.dp.copy(), res.sbar.copy()
    creep_inc = res.creep_increment.copy()
    iterations = res.iterations
    M = redo.size
    m0, dm = mech0[redo], mech1[redo] - mech0[redo]
    ec, p, sb_start = creep_n[redo].copy(), p_n[redo].copy(), sbar0[redo].copy()
    frac = np.zeros(M)
    size = np.ones(M) if replay else 2.0 ** -_levels(est[redo], substep_tol)
    taken: list[tuple[IndexArray, IndexArray, FloatArray]] = []  # (points, their sub-step number, size) of every pass
    Tr = None if T is None else np.broadcast_to(np.asarray(T, dtype=np.float64), (N,))[redo]
    eye = np.eye(nc)
    Gr, Kr, c3r = G[redo], K[redo], c3[redo]
    # Tangent chain: Ec = d eps_c / d mech1 and Qd = d q / d mech1 (q = p / k) along the march.
    Ec = np.zeros((M, nc, nc))
    Qd = np.zeros((M, nc))
    attempts = np.zeros(M, dtype=int)
    accepted = np.zeros(M, dtype=int)
    live = np.arange(M)
    dt = t1 - t0
    while live.size:
        f0 = frac[live]
        h = np.minimum(sizes[redo[live], accepted[live]] if sizes is not None else size[live], 1.0 - f0)
        f1 = f0 + h
        ta = t0 + f0 * dt
        tb = np.where(f1 == 1.0, t1, t0 + f1 * dt)
        e_tr = m0[live] + f1[:, None] * dm[live] - ec[live]
        step = step_of(
            e_tr, p[live], ta, tb, G=Gr[live], K=Kr[live], T=None if Tr is None else Tr[live], points=redo[live]
        )
        r = step.result
        iterations = max(iterations, r.iterations)
        e = _local_error(step, sb_start[live], c3r[live])
        ok = np.ones(live.size, dtype=bool) if replay else e <= substep_tol
        attempts[live] += 1
        # rejected: shrink the sub-step
        rej = live[~ok]
        size[rej] = h[~ok] * 2.0 ** -_levels(e[~ok], substep_tol)
        fail = (size[rej] < 2.0**-_MIN_LEVEL) | (attempts[rej] >= _MAX_SUBSTEPS)
        if np.any(fail):
            j = _first_bad(fail)
            i = rej[j]
            raise FloatingPointError(
                f"{name}: creep sub-steps failed at point {int(redo[i])}: "
                f"{int(attempts[i])} sub-steps, "
                f"the last of {h[~ok][j] * dt!r} s at t = {ta[~ok][j]!r} s with error estimate "
                f"{e[~ok][j]!r} > substep_tol = {substep_tol!r} (cut the step)"
            )
        # accepted: chain the tangent, advance the state
        acc = live[ok]
        if acc.size:
            de = f1[ok][:, None, None] * eye - Ec[acc]  # d e_tr / d mech1
            n_t = step.parts.n_t[ok]
            x_q = np.where(p[acc] > 0.0, step.x_q[ok], 0.0)  # p = 0: no creep yet, Qd = 0
            two_G = 2.0 * Gr[acc]
            dsbar = two_G[:, None] * np.einsum("ni,nij->nj", n_t, de)  # d sbar_tr / d mech1
            dq_n = x_q[:, None] * Qd[acc]
            dsig = step.parts.assemble(ok) @ de - (two_G * k)[:, None, None] * n_t[:, :, None] * dq_n[:, None, :]
            # eps_c = mech - D^-1 sigma (D^-1 on the columns of d sigma)
            compliant = tensors.isotropic_strain(Kr[acc, None], Gr[acc, None], dsig.transpose(0, 2, 1), layout)
            Ec[acc] = f1[ok][:, None, None] * eye - compliant.transpose(0, 2, 1)
            Qd[acc] += step.x_sbar[ok][:, None] * dsbar + dq_n
            ec[acc] += r.creep_increment[ok]
            p[acc] += r.dp[ok]
            sb_start[acc] = r.sbar[ok]
            frac[acc] = f1[ok]
            taken.append((acc, accepted[acc], h[ok]))
            accepted[acc] += 1
            size[acc] = np.where(e[ok] <= 0.25 * substep_tol, 2.0 * h[ok], h[ok])
            done = frac[acc] == 1.0
            gi = redo[acc[done]]
            stress[gi] = r.stress[ok][done]
            sbar[gi] = r.sbar[ok][done]
            C[gi] = dsig[done]
        live = live[frac[live] < 1.0]
    creep_inc[redo] = ec - creep_n[redo]
    dp[redo] = p - p_n[redo]
    grid = np.zeros((N, int(accepted.max())))
    grid[:, 0] = 1.0
    for acc, number, h in taken:
        grid[redo[acc], number] = h
    return ReturnResult(stress, C, creep_inc, dp, sbar, iterations), grid


def plane_stress_return(
    strain: FloatArray,
    creep_strain_n: FloatArray,
    thermal_strain: FloatArray,
    p_n: FloatArray,
    t0: float,
    t1: float,
    *,
    G: float | FloatArray,
    K: float | FloatArray,
    inelastic: ReturnModel,
    mech0: FloatArray | None = None,
    substep_tol: float | None = None,
    sizes: FloatArray | None = None,
    T: ArrayLike | None = None,
    rtol: float = 1e-12,
    max_iter: int = 100,
    name: str = "creep",
) -> tuple[ReturnResult, FloatArray]:
    """Plane-stress update: local Newton on ``eps_zz`` so that ``sigma_zz = 0``.

    ``strain`` is the in-plane total strain ``(N, 3)`` = ``(xx, yy, gamma_xy)``;
    ``creep_strain_n`` and ``thermal_strain`` have the 4-component layout
    ``(xx, yy, zz, xy)``; ``mech0`` is the 4-component mechanical strain at the start of
    the step (for the sub-steps; ``None`` with ``substep_tol=None``).  Returns the result
    (in-plane stress ``(N, 3)``, the condensed 3x3 tangent, the 4-component creep-strain
    increment and ``eps_zz``) and the sub-step sizes (``sizes`` if given, else chosen in
    the first iteration, at the elastic predictor of ``eps_zz``, and kept for the others).
    """
    strain = np.asarray(strain, dtype=np.float64)
    N = strain.shape[0]
    G, K = (np.broadcast_to(np.asarray(m, dtype=np.float64), (N,)) for m in (G, K))
    lam = K - 2.0 * G / 3.0
    mech = np.zeros((N, 4))
    mech[:, [0, 1, 3]] = strain - thermal_strain[:, [0, 1, 3]]
    # unknown: the mechanical eps_zz; elastic predictor sigma_zz = 0
    e_plane = mech - creep_strain_n
    z = creep_strain_n[:, 2] - lam / (lam + 2.0 * G) * (e_plane[:, 0] + e_plane[:, 1])
    if mech0 is None:
        mech0 = mech

    stress4 = np.zeros((N, 4))
    C4 = np.zeros((N, 4, 4))
    dec = np.zeros((N, 4))
    dp = np.zeros(N)
    sbar = np.zeros(N)
    zfin = np.zeros(N)
    grid = sizes  # sub-steps: given, or those of the first iteration, kept for the others
    iters = 0
    idx = np.arange(N)
    zi = z
    outer_max = 50
    for _ in range(outer_max):
        mi = mech[idx].copy()
        mi[:, 2] = zi
        res, g = substepped_return(
            mech0[idx],
            mi,
            creep_strain_n[idx],
            p_n[idx],
            t0,
            t1,
            substep_tol=substep_tol,
            G=G[idx],
            K=K[idx],
            inelastic=inelastic,
            layout=tensors.PLANE_STRAIN,
            T=None if T is None else np.broadcast_to(T, (N,))[idx],
            rtol=rtol,
            max_iter=max_iter,
            name=name,
            sizes=None if grid is None else grid[idx],
        )
        grid = g if grid is None else grid
        iters = max(iters, res.iterations)
        assert res.tangent is not None  # substepped_return always returns it
        szz = res.stress[:, 2]
        with np.errstate(all="ignore"):
            dz = szz / res.tangent[:, 2, 2]
        scale = np.max(np.abs(res.stress), axis=1)
        ei = mi - creep_strain_n[idx]
        floor = 16.0 * _EPS * (lam + 2.0 * G)[idx] * np.maximum(np.max(np.abs(ei), axis=1), np.abs(zi))
        conv = (np.abs(szz) <= 1e-12 * scale + floor) | (np.abs(dz) <= 2.0 * _EPS * np.abs(zi))
        ic = idx[conv]
        stress4[ic] = res.stress[conv]
        C4[ic] = res.tangent[conv]
        dec[ic] = res.creep_increment[conv]
        dp[ic] = res.dp[conv]
        sbar[ic] = res.sbar[conv]
        zfin[ic] = zi[conv]
        keep = ~conv
        idx, zi = idx[keep], (zi - dz)[keep]
        if idx.size == 0:
            break
        if not np.all(np.isfinite(zi)):
            j = _first_bad(~np.isfinite(zi))
            raise FloatingPointError(f"{name}: plane-stress iteration produced non-finite eps_zz at point {idx[j]}")
    if idx.size:
        i = int(idx[0])
        raise FloatingPointError(
            f"{name}: plane-stress iteration (sigma_zz = 0) did not converge in {outer_max} "
            f"iterations at point {i} ({idx.size} point(s) unconverged): strain "
            f"{_fmt(strain[i])}, p = {p_n[i]!r}"
        )
    assert grid is not None  # given, or set by the first iteration
    stress = stress4[:, [0, 1, 3]]
    C = tensors.condense(C4, tensors.INPLANE, np.array([2]))
    return ReturnResult(stress, C, dec, dp, sbar, iters, eps_zz=zfin + thermal_strain[:, 2]), grid
