"""Continuum creep damage at quadrature points (Kachanov–Rabotnov), mesh-free.

The seed paper says that creep "damage[s] the structure material stiffness characteristics";
an eigenstrain load cannot remove stiffness, continuum damage can. A scalar damage ω ∈ [0, 1)
per point makes the stress σ = (1 − ω) D ε_e and the creep rate a function of the *effective*
stress σ̃ = σ/(1 − ω) = D ε_e (Rabotnov), while

    ω̇ = B ⟨σ_r⟩^χ / (1 − ω)^φ                                          (Kachanov)

with σ_r the nominal rupture stress: von Mises σ_e, the largest principal stress σ1, or
Hayhurst's α σ1 + β σ_e + (1 − α − β) 3σ_m. Under a constant nominal uniaxial stress σ this
gives 1 − (1 − ω)^{φ+1} = (φ + 1) B σ^χ t and the rupture time t_r = 1/((φ + 1) B σ^χ).

The step [t0, t1] (backward Euler, both unknowns at the end of the step, one local Newton):
creep depends on σ̃ only, so the Jacobian of (r_c, r_ω) is block-triangular and the solve
is creep first (the radial return of ``plasticity.creep_plastic_return`` on the effective
trial stress), then the damage equation. It integrates the law exactly with the nominal
rupture stress held at its end-of-step value over the step (as the time-hardening creep laws
integrate theirs), so a constant load is exact for any step: with y = 1 − ω,

    F(y) = y_n^{φ+1} − y^{φ+1} − (φ + 1) Δt B ⟨σ_r(σ̃)⟩^χ y^χ = 0,

using that every rupture measure is homogeneous of degree one, σ_r(σ) = (1 − ω) σ_r(σ̃). F
falls strictly in y, from F(y_n) ≤ 0 to F(0) > 0: one root, found by Newton within a bracket;
the step ruptures when that root lies below 1 − ω_c. The tangent of σ = (1 − ω) σ̃ is
(1 − ω) D̃ − σ̃ ⊗ (∂ω/∂σ_r) D̃ᵀ g, D̃ the creep tangent and g = ∂σ_r/∂σ̃ (not symmetric).
A point whose damage would pass the critical value ω_c within the step has failed:
``on_rupture = "stop"`` raises :class:`CreepRupture` naming the points;
``"residual"`` keeps it at ω = ω_c (stiffness (1 − ω_c) D) from then on, or at the stated
``residual`` stiffness fraction (ω = 1 − residual), elastic: a failed point creeps no more.

:class:`DamageState` carries the update on the constitutive protocol of
:mod:`flexcreep.materials.material` (update / commit / revert), so a body's quasi-static solver
(fem.nodal) integrates damage with creep at its points and assembles (1 − ω) D in its tangent.
At a constant nominal rupture stress σ_r the time a point at damage ω has left before it
reaches ω_c is [(1 − ω)^{φ+1} − (1 − ω_c)^{φ+1}] / ((φ + 1) B σ_r^χ)
(:meth:`KachanovRabotnov.time_to_critical`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from flexcreep._typing import BoolArray, FloatArray, IndexArray
from flexcreep.materials import tensors
from flexcreep.materials.creep import CreepLaw
from flexcreep.materials.elastic import IsotropicElastic
from flexcreep.materials.material import Committed, PointElasticity, SnapshotState
from flexcreep.materials.plasticity import ReturnResult, _elastic_D, _per_point, creep_plastic_return, layout_update
from flexcreep.materials.tensors import stress_layout

__all__ = [
    "CreepRupture",
    "DamageResult",
    "DamageSnapshot",
    "DamageState",
    "KachanovRabotnov",
    "creep_damage_return",
    "per_mpa_hour_to_si",
]

RUPTURE_STRESSES = ("von_mises", "max_principal", "hayhurst")
ON_RUPTURE = ("stop", "residual")
_RTOL = 1e-12
_MAX_ITER = 100


class CreepRupture(ArithmeticError):
    """Damage reached its critical value at some points (``on_rupture = "stop"``)."""

    def __init__(self, message: str, points: IndexArray) -> None:
        super().__init__(message)
        self.points = points


def per_mpa_hour_to_si(coefficient: float, exponent: float) -> float:
    """A power-law coefficient c of a rate c σ^exponent [1/h] with σ in MPa, as that of the rate
    [1/s] with σ in Pa: c (10⁶)^-exponent / 3600 (Norton's A, Kachanov's B)."""
    return float(coefficient * 1e6 ** (-exponent) / 3600.0)


@dataclass(frozen=True)
class KachanovRabotnov:
    """ω̇ = B ⟨σ_r⟩^χ / (1 − ω)^φ. ``B`` [Pa^-χ s^-1] ≥ 0 (0: no damage), ``chi`` > 0,
    ``phi`` > −1; ``rupture_stress`` one of RUPTURE_STRESSES (``alpha``, ``beta`` Hayhurst's
    weights, α, β ≥ 0, α + β ≤ 1); ``critical`` ω_c in (0, 1); ``on_rupture`` "stop" or
    "residual"; ``residual``: the stiffness fraction a failed point keeps, 0 < residual ≤ 1 − ω_c
    (None: 1 − ω_c)."""

    B: float
    chi: float
    phi: float
    rupture_stress: str = "von_mises"
    alpha: float = 0.0
    beta: float = 1.0
    critical: float = 0.99
    on_rupture: str = "stop"
    residual: float | None = None
    name: str = "damage"

    def __post_init__(self) -> None:
        n = self.name
        checks = [
            ("B", self.B >= 0, "B >= 0 (Pa^-chi s^-1)"),
            ("chi", self.chi > 0, "chi > 0"),
            ("phi", self.phi > -1, "phi > -1"),
            ("critical", 0 < self.critical < 1, "0 < critical < 1"),
            ("alpha", self.alpha >= 0, "alpha >= 0"),
            ("beta", self.beta >= 0, "beta >= 0"),
        ]
        for key, ok, allowed in checks:
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or not ok:
                raise ValueError(f"{n}.{key} = {value!r} is not allowed: need {allowed}")
        if self.residual is not None and not (0 < self.residual <= 1 - self.critical):
            raise ValueError(
                f"{n}.residual = {self.residual!r} is not allowed: need 0 < residual <= 1 - critical = "
                f"{1 - self.critical:g}"
            )
        if self.alpha + self.beta > 1:
            raise ValueError(f"{n}.alpha + {n}.beta = {self.alpha + self.beta} is not allowed: need at most 1")
        if self.rupture_stress not in RUPTURE_STRESSES:
            raise ValueError(
                f"{n}.rupture_stress = {self.rupture_stress!r} is not allowed: need one of "
                f"{', '.join(RUPTURE_STRESSES)}"
            )
        if self.on_rupture not in ON_RUPTURE:
            raise ValueError(
                f"{n}.on_rupture = {self.on_rupture!r} is not allowed: need one of {', '.join(ON_RUPTURE)}"
            )

    def rupture_measure(self, stress: FloatArray, model: tensors.Model) -> tuple[FloatArray, FloatArray]:
        """σ_r of stresses (N, ncomp) and its gradient ∂σ_r/∂σ as engineering (strain-like) vectors."""
        n_e, s_e = tensors.flow_direction(stress, model)
        if self.rupture_stress == "von_mises":
            return s_e, n_e
        values, axes = np.linalg.eigh(tensors.to_matrix(stress, model))
        s1, e1 = values[:, -1], axes[:, :, -1]
        g1 = tensors.from_matrix(np.einsum("ni,nj->nij", e1, e1), model, engineering=True)
        if self.rupture_stress == "max_principal":
            return s1, g1
        a, b = self.alpha, self.beta
        trace = tensors.trace(stress, model)
        return a * s1 + b * s_e + (1 - a - b) * trace, a * g1 + b * n_e + (1 - a - b) * tensors.identity(model)

    def rupture_time(self, sigma: float) -> float:
        """t_r [s] under a constant nominal uniaxial stress σ [Pa]: 1/((φ + 1) B σ^χ)."""
        return math.inf if self.B == 0 or sigma <= 0 else 1.0 / ((self.phi + 1.0) * self.B * sigma**self.chi)

    def time_to_critical(self, rupture_stress: ArrayLike, damage: ArrayLike) -> FloatArray:
        """Time [s] each point (nominal σ_r [Pa], damage ω) needs to reach ω_c if σ_r is held:
        [(1 − ω)^{φ+1} − (1 − ω_c)^{φ+1}] / ((φ + 1) B ⟨σ_r⟩^χ); inf where nothing damages, 0 at ω_c."""
        phi1 = self.phi + 1.0
        rate = phi1 * self.B * np.maximum(np.asarray(rupture_stress, dtype=float), 0.0) ** self.chi
        left = np.maximum((1.0 - np.asarray(damage, dtype=float)) ** phi1 - (1.0 - self.critical) ** phi1, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            time: FloatArray = np.where(rate > 0, left / np.where(rate > 0, rate, 1.0), np.where(left > 0, np.inf, 0.0))
        return time


@dataclass
class DamageResult(ReturnResult):
    """The creep return on the effective stress, with the damage at the end of the step."""

    damage: FloatArray | None = None  # ω_{n+1} (N,)
    effective_stress: FloatArray | None = None  # σ̃ (N, ncomp)
    ruptured: BoolArray | None = None  # bool (N,): at ω_c


def creep_damage_return(
    effective_trial: FloatArray,
    c_n: FloatArray,
    damage_n: ArrayLike,
    G: float | FloatArray,
    K: float | FloatArray,
    law: CreepLaw,
    damage: KachanovRabotnov,
    t0: float,
    t1: float,
    model: str = "3d",
    T: ArrayLike | None = None,
) -> DamageResult:
    """One step of creep with damage from the effective trial stress D(ε − ε_c,n − ε_th) (N, ncomp):
    the nominal stress, its tangent, Δc (``creep_increment``) and ω_{n+1}."""
    creep = creep_plastic_return(effective_trial, 0.0, c_n, G, K, None, law, t0, t1, model, T)
    sig_eff, D_eff = creep.stress, creep.tangent
    N = len(sig_eff)
    w_n = np.broadcast_to(np.asarray(damage_n, dtype=float), (N,))
    at_critical = w_n >= damage.critical
    if (
        at_critical.any()
    ):  # a failed point (on_rupture = "residual") no longer creeps: elastic at its residual stiffness
        sig_eff[at_critical] = np.atleast_2d(effective_trial)[at_critical]
        G_points, K_points = _per_point(sig_eff, G, K)[1]
        D_eff[at_critical] = _elastic_D(G_points, K_points, model)[at_critical]
        assert creep.creep_increment is not None
        creep.creep_increment[at_critical] = 0.0
    sr, g = damage.rupture_measure(sig_eff, model)
    sr = np.maximum(sr, 0.0)
    phi1, chi = damage.phi + 1.0, damage.chi
    k = phi1 * (t1 - t0) * damage.B * sr**chi  # (φ + 1) Δt B ⟨σ_r(σ̃)⟩^χ
    y_n = 1.0 - w_n

    def F(y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return y_n**phi1 - y**phi1 - k * y**chi, -phi1 * y**damage.phi - k * chi * y ** (chi - 1.0)

    floor = 1.0 - damage.critical
    ruptured = at_critical | ((k > 0) & (F(np.minimum(floor, y_n))[0] < 0.0))
    if damage.on_rupture == "stop" and ruptured.any():
        points = np.flatnonzero(ruptured)
        raise CreepRupture(
            f"{damage.name}: creep rupture (ω ≥ ω_c = {damage.critical}) at {points.size} points "
            f"between t = {t0:g} s and {t1:g} s (first point {points[0]}, effective σ_r = "
            f"{sr[points[0]]:.4g} Pa)",
            points,
        )
    kept = floor if damage.residual is None else damage.residual
    y = np.where(ruptured, np.minimum(kept, y_n), y_n)
    lo: FloatArray = np.full(N, floor)  # F(lo) > 0 ≥ F(hi) where not ruptured (annotated: numpy 2
    hi: FloatArray = y_n.copy()  # would infer a 1-d shape and refuse the general one of np.where)
    todo = ~ruptured & (k > 0)
    for _ in range(_MAX_ITER):
        value, slope = F(y)
        todo &= ~(np.abs(value) <= _RTOL * y_n**phi1)
        if not todo.any():
            break
        lo, hi = np.where(value > 0, y, lo), np.where(value < 0, y, hi)
        step = y - value / slope
        y = np.where(todo, np.where((step > lo) & (step < hi), step, 0.5 * (lo + hi)), y)
    else:
        raise ArithmeticError(f"{damage.name}: the damage increment did not converge in {_MAX_ITER} iterations")
    w, one_minus = 1.0 - y, y
    _, slope = F(y)
    with np.errstate(invalid="ignore", divide="ignore"):
        dF_dsr = np.where(sr > 0, -chi * k / np.where(sr > 0, sr, 1.0) * y**chi, 0.0)
    dw_dsr = np.where(ruptured | (k == 0), 0.0, dF_dsr / np.where(slope != 0, slope, 1.0))  # ω = 1 − y
    gD = np.einsum("ni,nij->nj", g, D_eff)  # dσ_r = g · D̃ dε
    tangent = one_minus[:, None, None] * D_eff - dw_dsr[:, None, None] * sig_eff[:, :, None] * gD[:, None, :]
    return DamageResult(
        one_minus[:, None] * sig_eff,
        creep.p,
        creep.backstress,
        creep.plastic_strain_increment,
        tangent,
        creep.yielding,
        creep_increment=creep.creep_increment,
        damage=w,
        effective_stress=sig_eff,
        ruptured=ruptured,
    )


@dataclass(frozen=True)
class DamageSnapshot:
    """A state of :class:`DamageState` at the points: creep strain (full layout, engineering
    shear), equivalent creep strain p, nominal and effective stress (full layout), damage ω and
    the mechanical strain ε − ε_th (the element's point components)."""

    creep_strain: FloatArray
    p: FloatArray
    stress: FloatArray
    effective_stress: FloatArray
    damage: FloatArray
    strain: FloatArray


class DamageState(SnapshotState[DamageSnapshot]):
    """Creep (a creep law) with Kachanov–Rabotnov damage at ``n_points`` points on the
    constitutive protocol: ``update(strain, eigenstrain, t0, t1, T)`` returns the trial nominal
    stress and its tangent in the element layout (``"3d"``: 6 components; ``"plane_stress"``:
    xx, yy, xy, with σ_zz = 0 solved at the points); ``commit()``, ``revert()``. ``modulus``:
    Young's modulus per point [Pa] where it varies (None: material.E). The committed
    :attr:`creep_strain`, :attr:`p`, :attr:`stress` (nominal, full layout) and :attr:`damage`
    are read as those of :class:`flexcreep.materials.material.CreepState`."""

    def __init__(
        self,
        material: IsotropicElastic,
        law: CreepLaw,
        damage: KachanovRabotnov,
        n_points: int,
        model: tensors.Model = "3d",
        modulus: ArrayLike | None = None,
    ) -> None:
        layout = stress_layout(model)
        if layout.out_of_plane == "strain":
            raise ValueError(f"{damage.name}: model = 'plane_strain' is not allowed: need '3d' or 'plane_stress'")
        self.layout, self.law, self.damage_law, self.n_points = layout, law, damage, n_points
        self.name = damage.name
        self.elasticity = PointElasticity(material, n_points, modulus, damage.name)  # undamaged D
        scale = 1.0 if modulus is None else np.asarray(modulus, dtype=float) / material.E
        self.G, self.K = material.shear_modulus * scale, material.bulk_modulus * scale
        self._stress_scale = np.broadcast_to(1e-3 * material.shear_modulus * np.asarray(scale), (n_points,))
        full, point = np.zeros((n_points, layout.n_full)), np.zeros((n_points, len(layout.point)))
        self._committed = DamageSnapshot(full, np.zeros(n_points), full, full, np.zeros(n_points), point)

    creep_strain = Committed[FloatArray]("Committed creep strain (full layout, engineering shear), ``(N, n_full)``.")
    p = Committed[FloatArray]("Committed equivalent creep strain [-], ``(N,)``.")
    stress = Committed[FloatArray]("Committed nominal stress [Pa] (full layout), ``(N, n_full)``.")
    effective_stress = Committed[FloatArray]("Committed effective stress σ/(1 − ω) [Pa] (full layout).")
    damage = Committed[FloatArray]("Committed damage ω [-], ``(N,)``.")

    def update(
        self,
        strain: ArrayLike,
        eigenstrain: ArrayLike | None = None,
        t0: float = 0.0,
        t1: float = 0.0,
        T: ArrayLike | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """Trial (nominal stress, tangent) in the element layout at total strain ``strain``
        (N, n) with the eigenstrain (thermal) ``eigenstrain`` of the same layout or None, over
        the step [t0, t1] [s] from the committed state; raises CreepRupture (``on_rupture =
        "stop"``) or FloatingPointError (non-finite input)."""
        c = self._committed
        mechanical = np.asarray(strain, dtype=float)
        if eigenstrain is not None:
            mechanical = mechanical - np.asarray(eigenstrain, dtype=float)[:, : mechanical.shape[1]]
        if mechanical.shape != c.strain.shape:
            raise ValueError(f"{self.damage_law.name}: strain of shape {mechanical.shape}, need {c.strain.shape}")
        if not np.all(np.isfinite(mechanical)):
            bad = int(np.flatnonzero(~np.isfinite(mechanical).all(axis=1))[0])
            raise FloatingPointError(f"{self.damage_law.name}: non-finite strain at point {bad}")

        def ret(trial: FloatArray, layout: str) -> DamageResult:
            return creep_damage_return(
                trial, c.p, c.damage, self.G, self.K, self.law, self.damage_law, t0, t1, layout, T
            )

        r = layout_update(
            ret, c.effective_stress, mechanical - c.strain, self.G, self.K, self.layout.name, self._stress_scale
        )
        assert isinstance(r, DamageResult) and r.creep_increment is not None and r.effective_stress is not None
        assert r.damage is not None
        direction, _ = tensors.flow_direction(r.effective_stress, self.layout.full_layout.name)
        self._trial = DamageSnapshot(
            c.creep_strain + r.creep_increment[:, None] * direction,
            c.p + r.creep_increment,
            r.stress,
            r.effective_stress,
            r.damage,
            mechanical,
        )
        keep = self.layout.inplane if self.layout.out_of_plane == "stress" else slice(None)
        return r.stress[:, keep], r.tangent

    def rupture_stress(self) -> FloatArray:
        """The nominal rupture stress σ_r of the committed stresses [Pa], (N,)."""
        return self.damage_law.rupture_measure(self.stress, self.layout.full_layout.name)[0]
