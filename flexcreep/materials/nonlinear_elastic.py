"""Nonlinear elasticity and the initial-strain / initial-stress form (mesh-free, numpy + sympy).

Paper Sec. II.C, case 1: ``sigma = sigma(eps)`` (Eq. 36) with the tangent
``D_t = d sigma / d eps`` (Eq. 38) that enters ``K_t = ∫ Bᵀ D_t B dV`` (Eq. 37), and
``sigma = D (eps - eps0) + sigma0`` (Eq. 39).

The multiaxial law (:class:`NonlinearElastic`)
---------------------------------------------
A linear volumetric part and a deviatoric part whose secant stiffness follows the
equivalent strain (Hencky's deformation-theory form):

    ``sigma = K tr(eps) I + 2 G h(J) e``,   ``e = dev eps`` (tensor),  ``J = ebar² = 2/3 e:e``

``ebar`` is the von Mises equivalent strain, so that the equivalent stress is
``sbar = 3 G h ebar`` and under uniaxial stress the law's curve is ``sbar(ebar)``; ``h = 1``
is linear isotropic elasticity with ``E``, ``nu``.  The named laws:

* ``"linear"`` -- ``h = 1``.
* ``"power"`` -- ``sbar = 3 G ebar (1 + (ebar/strain_ref)²)^((n-1)/2)``: linear below
  ``strain_ref``, ``sbar ∝ ebar^n`` above it (softening for ``n < 1``, stiffening for
  ``n > 1``); ``h(J) = (1 + J / strain_ref²)^((n-1)/2)``.  Monotone for every ``n > 0``.
* ``"expression"`` -- ``h`` given as an expression of the equivalent strain ``ebar``
  (``sbar = 3 G ebar h(ebar)``), e.g. from a scene through flexcreep.expressions; sympy
  writes it in ``J = ebar²`` and differentiates and integrates it as the power law's.  It
  must be positive with an increasing ``sbar(ebar)`` on ``0 <= ebar <=``
  :data:`EXPRESSION_CHECK_STRAIN`, and have a closed-form stored energy.
* ``"ramberg_osgood"`` -- given as the strain of the stress,
  ``ebar = sbar/(3G) [1 + a (sbar/sigma0)^(n-1)]``: ``h = 1 / [1 + a (sbar/sigma0)^(n-1)]``
  with ``sbar`` solved from ``ebar`` per point by Newton's method (``ebar(sbar)`` is
  increasing and convex: from the linear guess Newton converges monotonically).
  Monotone for ``a >= 0``, ``n >= 1``.

Derivatives
-----------
No derivative (or integral) is written by hand: sympy differentiates ``sigma(eps; H)`` with respect to the
strain components and to ``H = h``, and ``J(eps)`` with respect to the strain, and the law's
``h`` with respect to its variable; the tangent is the chain rule
``D_t = ∂sigma/∂eps + ∂sigma/∂H ⊗ h'(J) ∂J/∂eps`` of those symbolic parts, compiled with
``lambdify``.  For a law given in ``sbar`` (Ramberg--Osgood) ``h'(J) = (dh/dsbar) /
(dJ/dsbar)``, both symbolic.  At ``J = 0`` the second term vanishes (``∂J/∂eps = 0``).

The stored energy density (:meth:`NonlinearElastic.energy`, for energy balances) is
``W = K tr(eps)²/2 + W_dev`` with ``dW_dev = sbar d ebar = (3/2) G h dJ``: sympy integrates
``W_dev = (3/2) G ∫_0^J h dJ'`` of a law in ``J``, and ``W_dev = sbar ebar − ∫_0^sbar ebar(s) ds``
(the complementary form) of a law in ``sbar``.

Stress layouts as in :mod:`flexcreep.materials.tensors`: the point components, plane
stress by a per-point Newton on ``eps_zz`` (``sigma_zz = 0``) and the condensed tangent.

The material (:class:`ElasticMaterial`)
--------------------------------------
Any elastic response -- a :class:`NonlinearElastic`, or the constant ``D`` of an isotropic,
orthotropic or laminate material (:class:`LinearResponse`) -- on the constitutive protocol,
with Eq. 39's initial strain ``eps0`` and initial stress ``sigma0`` (fields at the points,
e.g. a residual stress read from a mesh file): ``sigma = sigma(eps - eps_th - eps0) + sigma0``.
Elasticity has no history: commit and revert only move the last trial.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
import sympy
from numpy.typing import ArrayLike

from flexcreep._typing import FloatArray

from .elastic import IsotropicElastic, _as_real
from .material import Committed, SnapshotState
from .orthotropic import Laminate, OrthotropicElastic
from .radial_return import _first_bad, _fmt
from .tensors import INPLANE, StressLayout, condense, isotropic_D, stress_layout

__all__ = ["LAWS", "ElasticMaterial", "ElasticResponse", "LinearResponse", "NonlinearElastic"]

LAWS = ("linear", "power", "ramberg_osgood", "expression")
"""The laws of :class:`NonlinearElastic` (``"expression"``: a secant ratio h(ε̄) given as a sympy
expression of the equivalent strain)."""

EXPRESSION_CHECK_STRAIN = 0.1
"""An ``"expression"`` law must be positive and give an increasing σ̄(ε̄) on 0 ≤ ε̄ ≤ this."""


class ElasticResponse(Protocol):
    """``response(strain, layout) -> (stress, tangent)`` at the points, in the layout's point
    components (engineering shear): stress ``(N, n)``, tangent ``(N, n, n)``; ``energy(strain,
    layout)``: the stored energy density ``W`` [J/m³] ``(N,)`` whose derivative is the stress."""

    def response(self, strain: FloatArray, layout: StressLayout) -> tuple[FloatArray, FloatArray]: ...

    def energy(self, strain: FloatArray, layout: StressLayout) -> FloatArray: ...


def _point_D(material: IsotropicElastic | OrthotropicElastic | Laminate, layout: StressLayout) -> FloatArray:
    """A linear material's D in the point components of the layout."""
    if not isinstance(material, IsotropicElastic):
        return material.D_point(layout)
    if layout.out_of_plane == "stress":
        return material.D(layout)
    return isotropic_D(material.lame_lambda, material.shear_modulus, layout.full_layout)


class LinearResponse:
    """The constant ``D`` of a linear material (isotropic, orthotropic or laminate), or of a ply
    turned at each point by a fibre-angle field ``angles`` [degrees] ``(N,)``."""

    def __init__(
        self, material: IsotropicElastic | OrthotropicElastic | Laminate, angles: ArrayLike | None = None
    ) -> None:
        if angles is not None and not isinstance(material, OrthotropicElastic):
            raise ValueError(f"{material.name}: a fibre-angle field needs one orthotropic ply")
        self.material = material
        self.angles = None if angles is None else np.asarray(angles, dtype=np.float64)

    def response(self, strain: FloatArray, layout: StressLayout) -> tuple[FloatArray, FloatArray]:
        if self.angles is None:
            D = _point_D(self.material, layout)
            stress: FloatArray = strain @ D.T
            return stress, np.broadcast_to(D, (strain.shape[0], *D.shape))
        assert isinstance(self.material, OrthotropicElastic)
        Dp = self.material.D_point(layout, self.angles)
        if Dp.shape[0] != strain.shape[0]:
            raise ValueError(f"{self.material.name}: {Dp.shape[0]} fibre angles for {strain.shape[0]} points")
        return np.einsum("pij,pj->pi", Dp, strain), Dp

    def energy(self, strain: FloatArray, layout: StressLayout) -> FloatArray:
        """``eps·D eps / 2`` at the points [J/m³]."""
        stress, _ = self.response(strain, layout)
        density: FloatArray = 0.5 * np.einsum("pc,pc->p", stress, strain)
        return density


def _positive(name: str, value: object) -> float:
    v = _as_real(name, value)
    if not (v > 0.0 and math.isfinite(v)):
        raise ValueError(f"{name} = {v!r} is not allowed: need 0 < value < inf")
    return v


def _compile(exprs: Any, args: list[sympy.Symbol]) -> Callable[..., Any]:
    compiled: Callable[..., Any] = sympy.lambdify(args, exprs, modules="numpy")
    return compiled


def _stack(values: list[Any], n_points: int, shape: tuple[int, ...]) -> FloatArray:
    """The flat list of a lambdified list of entries (scalars or arrays over the points) as
    one array ``(N, *shape)``."""
    arr = np.array([np.broadcast_to(np.asarray(v, dtype=np.float64), (n_points,)) for v in values])
    out: FloatArray = np.moveaxis(arr, 0, -1).reshape(n_points, *shape)
    return out


class NonlinearElastic:
    """A nonlinear isotropic elastic law (module docstring).

    Parameters
    ----------
    E, nu:
        Small-strain Young's modulus [Pa] and Poisson's ratio (``K``, ``G`` of the linear limit).
    law:
        One of :data:`LAWS`.
    strain_ref, n:
        ``"power"``: the equivalent strain where the curve turns (> 0) and the exponent (> 0).
    sigma0, a, n:
        ``"ramberg_osgood"``: reference stress [Pa] (> 0), ``a >= 0`` and ``n >= 1``.
    name:
        Prefix of error messages.
    """

    def __init__(
        self,
        E: float,
        nu: float,
        law: str = "linear",
        *,
        strain_ref: float | None = None,
        sigma0: float | None = None,
        a: float | None = None,
        n: float | None = None,
        secant: sympy.Expr | None = None,
        name: str = "material",
    ) -> None:
        self.name = name
        self.elastic = IsotropicElastic(E, nu, 1.0, name=name)  # validates E, nu
        self.K, self.G = self.elastic.bulk_modulus, self.elastic.shear_modulus
        if law not in LAWS:
            raise ValueError(f"{name}.law = {law!r} is not allowed: need one of {', '.join(map(repr, LAWS))}")
        self.law = law
        x = sympy.Symbol("x", nonnegative=True)  # J for "power"/"linear", sbar for "ramberg_osgood"
        self._implicit = law == "ramberg_osgood"
        h: sympy.Expr
        J: sympy.Expr = x  # the law's J as a function of its variable x
        self._ebar: Callable[..., Any] | None = None
        self._debar: Callable[..., Any] | None = None
        if law == "linear":
            h = sympy.Integer(1)
        elif law == "power":
            if strain_ref is None or n is None:
                raise ValueError(f"{name}: law 'power' needs strain_ref and n")
            er, nn = _positive(f"{name}.strain_ref", strain_ref), _positive(f"{name}.n", n)
            h = (1 + x / sympy.Float(er) ** 2) ** ((sympy.Float(nn) - 1) / 2)
        elif law == "expression":
            h = _secant_of_J(secant, x, f"{name}.secant")
        else:
            if sigma0 is None or a is None or n is None:
                raise ValueError(f"{name}: law 'ramberg_osgood' needs sigma0, a and n")
            s0 = _positive(f"{name}.sigma0", sigma0)
            aa = _as_real(f"{name}.a", a)
            nn = _as_real(f"{name}.n", n)
            if not (aa >= 0.0 and math.isfinite(aa)):
                raise ValueError(f"{name}.a = {aa!r} is not allowed: need 0 <= a < inf (a monotone law)")
            if not (nn >= 1.0 and math.isfinite(nn)):
                raise ValueError(f"{name}.n = {nn!r} is not allowed: need 1 <= n < inf (a monotone law)")
            h = 1 / (1 + sympy.Float(aa) * (x / sympy.Float(s0)) ** (sympy.Float(nn) - 1))
            ebar = x / (3 * sympy.Float(self.G) * h)
            self._ebar = _compile(ebar, [x])
            self._debar = _compile(sympy.diff(ebar, x), [x])
            J = ebar**2
        self._h = _compile(h, [x])
        self._dh_dJ = _compile(sympy.diff(h, x) / sympy.diff(J, x), [x])
        y = sympy.Symbol("y", nonnegative=True)  # the upper limit of the energy's integral
        if self._implicit:  # W_dev = sbar ebar - ∫ ebar dsbar, at sbar = x
            ebar_of = x / (3 * sympy.Float(self.G) * h)
            deviatoric = x * ebar_of - sympy.integrate(ebar_of.subs(x, y), (y, 0, x))
        else:  # W_dev = 3/2 G ∫ h dJ, at J = x
            deviatoric = sympy.Rational(3, 2) * sympy.Float(self.G) * sympy.integrate(h.subs(x, y), (y, 0, x))
            if deviatoric.has(sympy.Integral):
                raise ValueError(
                    f"{name}.secant: sympy finds no closed-form stored energy ∫ h dJ of h = {h} (the energy "
                    "balance needs it); give an expression it can integrate"
                )
        self._deviatoric_energy = _compile(deviatoric, [x])
        self._laws: dict[str, tuple[Callable[..., Any], ...]] = {}

    def initial_moduli(self) -> tuple[float, float]:
        """(E_t, ν_t) of the law's tangent at ε = 0 (Eq. 38 there: isotropic, K and G h(0)): what a
        modal body linearised about its undeformed state takes. h(0) = 1 but for Ramberg--Osgood
        with n = 1, a linear law of shear modulus G / (1 + a)."""
        G = self.G * float(np.asarray(self._h(0.0), dtype=np.float64))
        return 9.0 * self.K * G / (3.0 * self.K + G), (3.0 * self.K - 2.0 * G) / (2.0 * (3.0 * self.K + G))

    def _multiaxial(self, layout: StressLayout) -> tuple[Callable[..., Any], ...]:
        """Compiled ``J(eps)``, ``sigma(eps, H)`` and ``D_t(eps, H, H')`` in the full components."""
        full = layout.full_layout
        if full.name not in self._laws:
            eps = sympy.symbols(f"e0:{full.n_full}")
            H, H1 = sympy.symbols("H H1")
            tensor = sympy.zeros(3, 3)
            for c, (i, j) in enumerate(full.pairs):
                tensor[i, j] = tensor[j, i] = eps[c] if i == j else eps[c] / 2
            tr = tensor.trace()
            dev = tensor - tr / 3 * sympy.eye(3)
            J = sympy.Rational(2, 3) * sum(dev[i, j] ** 2 for i in range(3) for j in range(3))
            sig = self.K * tr * sympy.eye(3) + 2 * self.G * H * dev
            sigma = sympy.Matrix([sig[i, j] for i, j in full.pairs])
            dJ = sympy.Matrix([J]).jacobian(eps)
            tangent = sigma.jacobian(eps) + sigma.diff(H) * H1 * dJ
            args = [*eps, H, H1]
            flat = [tangent[i, j] for i in range(full.n_full) for j in range(full.n_full)]
            self._laws[full.name] = (_compile(J, list(eps)), _compile(list(sigma), args), _compile(flat, args))
        return self._laws[full.name]

    def _secant(self, J: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``h`` and ``h'(J)`` at the points (``h' = 0`` where ``J = 0``, where it is not used)."""
        if not np.all(np.isfinite(J)):
            i = _first_bad(~np.isfinite(J))
            raise FloatingPointError(f"{self.name}: non-finite strain at point {i}")
        x = J
        if self._implicit:
            x = self._sbar(np.sqrt(J))
        h = np.broadcast_to(np.asarray(self._h(x), dtype=np.float64), J.shape)
        with np.errstate(divide="ignore", invalid="ignore"):
            dh = np.broadcast_to(np.asarray(self._dh_dJ(x), dtype=np.float64), J.shape)
        dh = np.where(J > 0.0, dh, 0.0)
        if not np.all(np.isfinite(h) & np.isfinite(dh)):
            i = _first_bad(~(np.isfinite(h) & np.isfinite(dh)))
            raise FloatingPointError(f"{self.name}: law {self.law!r} not finite at point {i} (J = {J[i]!r})")
        return h, dh

    def energy(self, strain: FloatArray, layout: StressLayout) -> FloatArray:
        """The stored energy density ``W`` [J/m³] at the points (module docstring), ``(N,)``;
        plane stress at the ``eps_zz`` of ``sigma_zz = 0``."""
        full = self._full_strain(strain, layout)
        J_of = self._multiaxial(layout)[0]
        N = full.shape[0]
        J = np.broadcast_to(np.asarray(J_of(*full.T), dtype=np.float64), (N,))
        x = self._sbar(np.sqrt(J)) if self._implicit else J
        deviatoric = np.broadcast_to(np.asarray(self._deviatoric_energy(x), dtype=np.float64), (N,))
        volume = full[:, :3].sum(axis=1)
        density: FloatArray = 0.5 * self.K * volume**2 + deviatoric
        return density

    def _sbar(self, ebar: FloatArray, rtol: float = 1e-14, max_iter: int = 100) -> FloatArray:
        """``sbar`` with ``ebar(sbar) = ebar`` (Ramberg--Osgood), Newton from ``3 G ebar``."""
        assert self._ebar is not None and self._debar is not None
        s = 3.0 * self.G * ebar
        r = ebar
        for _ in range(max_iter):
            r = np.asarray(self._ebar(s), dtype=np.float64) - ebar
            if np.all(np.abs(r) <= rtol * ebar):
                return s
            s = s - r / np.asarray(self._debar(s), dtype=np.float64)
        i = _first_bad(~(np.abs(r) <= rtol * ebar))
        raise FloatingPointError(f"{self.name}: Ramberg-Osgood inverse did not converge at point {i}: {_fmt(ebar[i])}")

    def _full_response(self, strain: FloatArray, layout: StressLayout) -> tuple[FloatArray, FloatArray]:
        J_of, sigma_of, tangent_of = self._multiaxial(layout)
        N = strain.shape[0]
        cols = list(strain.T)
        J = np.broadcast_to(np.asarray(J_of(*cols), dtype=np.float64), (N,))
        h, dh = self._secant(J)
        n = layout.n_full
        return _stack(sigma_of(*cols, h, dh), N, (n,)), _stack(tangent_of(*cols, h, dh), N, (n, n))

    def response(self, strain: FloatArray, layout: StressLayout) -> tuple[FloatArray, FloatArray]:
        """Stress and tangent at the points (layout's point components; plane stress solves
        ``sigma_zz = 0`` for ``eps_zz`` per point)."""
        if layout.out_of_plane != "stress":
            return self._full_response(strain, layout)
        sigma, D = self._full_response(self._full_strain(strain, layout), layout)
        return sigma[:, INPLANE], condense(D, INPLANE, [2])

    def _full_strain(self, strain: FloatArray, layout: StressLayout) -> FloatArray:
        """The strain in the full components: as given, or in plane stress completed by the
        ``eps_zz`` of ``sigma_zz = 0`` (a Newton per point from the linear one)."""
        if layout.out_of_plane != "stress":
            return strain
        full = np.zeros((strain.shape[0], 4))
        full[:, INPLANE] = strain
        nu = self.elastic.nu
        full[:, 2] = -nu / (1 - nu) * (strain[:, 0] + strain[:, 1])  # the linear eps_zz
        scale = self.K + self.G
        for _ in range(50):
            sigma, D = self._full_response(full, layout)
            if np.all(np.abs(sigma[:, 2]) <= 1e-13 * scale * (np.abs(full).max(axis=1) + 1e-300)):
                return full
            full[:, 2] -= sigma[:, 2] / D[:, 2, 2]
        raise FloatingPointError(f"{self.name}: plane-stress condition sigma_zz = 0 did not converge")


def _secant_of_J(secant: sympy.Expr | None, x: sympy.Symbol, name: str) -> sympy.Expr:
    """The secant ratio h of an ``"expression"`` law in ``x = J = ebar²``, checked positive and
    with an increasing ``sbar = 3 G ebar h`` on ``0 <= ebar <= EXPRESSION_CHECK_STRAIN``."""
    if secant is None:
        raise ValueError(f"{name}: law 'expression' needs the secant ratio h(ebar)")
    other = sorted(str(s) for s in secant.free_symbols if str(s) != "ebar")
    if other:
        raise ValueError(f"{name} = {secant}: unknown name(s) {', '.join(other)}; allowed is ebar")
    ebar = sympy.Symbol("ebar", nonnegative=True)
    h_of_ebar = secant.subs({s: ebar for s in secant.free_symbols})
    grid = np.linspace(0.0, EXPRESSION_CHECK_STRAIN, 2001)
    with np.errstate(all="ignore"):
        h = np.broadcast_to(np.asarray(_compile(h_of_ebar, [ebar])(grid), dtype=np.float64), grid.shape)
        slope = np.asarray(_compile(sympy.diff(ebar * h_of_ebar, ebar), [ebar])(grid), dtype=np.float64)
        slope = np.broadcast_to(slope, grid.shape)
    bad = ~(np.isfinite(h) & (h > 0.0) & np.isfinite(slope) & (slope > 0.0))
    if bad.any():
        e = grid[np.flatnonzero(bad)[0]]
        raise ValueError(
            f"{name} = {secant} is not allowed: at ebar = {e:.4g} it gives h = {h[bad][0]:.4g}, "
            f"dσ̄/dε̄ = 3G × {slope[bad][0]:.4g}; need h > 0 and an increasing σ̄ = 3G ebar h(ebar) "
            f"(a monotone law) on 0 ≤ ebar ≤ {EXPRESSION_CHECK_STRAIN}"
        )
    return h_of_ebar.subs(ebar, sympy.sqrt(x))


class ElasticMaterial(SnapshotState[dict[str, FloatArray]]):
    """An elastic response on the constitutive protocol, with Eq. 39's ``eps0``, ``sigma0``.

    Parameters
    ----------
    response:
        A :class:`NonlinearElastic`, a :class:`LinearResponse` or an isotropic, orthotropic
        or laminate material (taken as its :class:`LinearResponse`).
    n_points, model:
        Number of points and the stress layout (or its name).
    eps0, sigma0:
        Initial strain and initial (residual) stress at the points, ``(N, n)`` or ``(n,)``
        in the layout's point components (engineering shear), or ``None`` for zero.
    """

    def __init__(
        self,
        response: ElasticResponse | IsotropicElastic | OrthotropicElastic | Laminate,
        n_points: int,
        model: StressLayout | str = "3d",
        *,
        eps0: ArrayLike | None = None,
        sigma0: ArrayLike | None = None,
        name: str = "material",
    ) -> None:
        self.name = name
        self.response: ElasticResponse = (
            LinearResponse(response)
            if isinstance(response, (IsotropicElastic, OrthotropicElastic, Laminate))
            else response
        )
        self.layout = stress_layout(model, f"{name}.model")
        self.n_points = int(n_points)
        n = len(self.layout.point)
        self.eps0 = self._field("eps0", eps0, n)
        self.sigma0 = self._field("sigma0", sigma0, n)
        self._committed = {"stress": self.sigma0.copy()}  # elasticity has no other history
        self._trial_strain: FloatArray | None = None  # eps - eps_th - eps0 of the last update

    def _field(self, label: str, v: ArrayLike | None, n: int) -> FloatArray:
        if v is None:
            return np.zeros((self.n_points, n))
        a = np.asarray(v, dtype=np.float64)
        if a.shape not in ((n,), (1, n), (self.n_points, n)):
            raise ValueError(f"{self.name}.{label} of shape {a.shape} is not allowed: need ({self.n_points}, {n})")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{self.name}.{label}: need finite values")
        return np.array(np.broadcast_to(a, (self.n_points, n)))

    stress = Committed[FloatArray]("The committed stress [Pa] (``sigma0`` before the first commit).")

    def update(
        self,
        strain_total: ArrayLike,
        thermal_strain: ArrayLike | None,
        t0: float,
        t1: float,
        T: ArrayLike | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """``sigma(eps - eps_th - eps0) + sigma0`` and its tangent (Eqs. 36--39); elastic, so
        the times and temperature do not enter."""
        n = len(self.layout.point)
        eps = self._field("strain_total", strain_total, n)
        if thermal_strain is not None:
            eps = eps - self._field("thermal_strain", thermal_strain, n)
        self._trial_strain = eps - self.eps0
        sigma, tangent = self.response.response(self._trial_strain, self.layout)
        self._trial = {"stress": sigma + self.sigma0}
        return self._trial["stress"], tangent

    def stored_energy(self) -> FloatArray:
        """The stored energy density [J/m³] of the last update, ``(N,)``:
        ``W(e) + sigma0·e`` with ``e = eps - eps_th - eps0`` (its derivative is the stress)."""
        if self._trial_strain is None:
            raise RuntimeError(f"{self.name}: stored_energy() without an update")
        e = self._trial_strain
        density: FloatArray = self.response.energy(e, self.layout) + np.einsum("pc,pc->p", self.sigma0, e)
        return density
