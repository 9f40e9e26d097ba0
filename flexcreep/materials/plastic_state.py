"""An elastic–plastic material at quadrature points on the constitutive protocol (mesh-free).

``update(strain, eigenstrain, t0, t1, T)`` returns the trial stress and the consistent
tangent of :func:`flexcreep.materials.plasticity.strain_update` from the committed state,
``commit()`` keeps the last trial and ``revert()`` drops it — the protocol of the creep
state, so a global solver treats both alike. Plasticity is rate-independent: ``t0, t1``
are a pseudo-time (e.g. load factors) and play no part, unless the state creeps too
(``creep``: a law of materials.creep, von Mises with isotropic hardening): then ``t0, t1``
are the step's creep times [s] and creep and plasticity share one local solve
(materials.plasticity.creep_plastic_return), with the equivalent creep strain ``c`` kept. Strains, stresses and tangents
are in the element's layout: ``"3d"`` (xx, yy, zz, yz, xz, xy) or the in-plane
(xx, yy, xy) of ``"plane_strain"`` (ε_zz = 0; σ_zz is kept in the state) and
``"plane_stress"`` (σ_zz = 0), engineering shears for strains. In plane strain the eigenstrain
may carry its zz part, (xx, yy, zz, xy): a thermal strain α ΔT (1, 1, 1, 0) then leaves the
mechanical ε_zz = −α ΔT, so σ_zz, the yield and the energies see the blocked expansion.

Young's modulus may follow the temperature (``modulus_table``: E(T), ν constant): each update
takes E at its T, and the elastic strain of the committed state carries over, so the trial
stress is (E₁/E₀) σₙ + D(E₁) Δε (the plastic strain and the backstress are unchanged by a
change of E).

Energies per unit volume (full layout, σ_zz included): ``stored_energy`` ½ σ:D⁻¹σ of the last
trial, and ``step_work`` the trial step's inelastic dissipation σ̄·Δε_in and the work the
eigenstrain and the modulus change did on the stored energy, −σ̄·Δε* + ½ σₙ·(Cₙ − C₁)σ₁
(σ̄ = ½(σₙ + σ₁), C = D⁻¹): with ΔW = σ̄·Δε − σ̄·Δε_in − σ̄·Δε* + ½ σₙ·(Cₙ − C₁)σ₁ exactly,
a global balance built from them closes to the round-off of its own trapezoidal work.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from flexcreep._typing import FloatArray
from flexcreep.materials import tensors
from flexcreep.materials.creep import CreepLaw
from flexcreep.materials.elastic import IsotropicElastic
from flexcreep.materials.material import Committed, CommittedState
from flexcreep.materials.plasticity import RETURNS, Hardening, ReturnResult, strain_update
from flexcreep.materials.thermal import PropertyTable

__all__ = ["PlasticState"]

_MODELS = ("3d", "plane_strain", "plane_stress")


class PlasticState(CommittedState[dict[str, FloatArray], ReturnResult]):
    """Committed σ (full layout: 6 or 4 components), equivalent plastic strain p, backstress β,
    and mechanical strain at ``n_points`` points; ``modulus``: Young's modulus per
    point [Pa] where it varies over the body (G, K scale with modulus / material.E), None for
    material.E; ``modulus_table``: E(T) [K → Pa] instead, taken at each update's T.
    ``initial_stress``: σ0 of Eq. 39 at the points (N, n) in the element layout, the committed
    stress at zero mechanical strain (σ = σ0 + D ε while elastic), None for zero."""

    def __init__(
        self,
        material: IsotropicElastic,
        hardening: Hardening,
        n_points: int,
        model: str,
        criterion: str = "von_mises",
        modulus: ArrayLike | None = None,
        creep: CreepLaw | None = None,
        modulus_table: PropertyTable | None = None,
        initial_stress: ArrayLike | None = None,
    ) -> None:
        if model not in _MODELS:
            raise ValueError(f"model = {model!r} is not allowed: need one of {', '.join(_MODELS)}")
        if criterion not in RETURNS:
            raise ValueError(f"criterion = {criterion!r} is not allowed: need one of {', '.join(RETURNS)}")
        if modulus is not None and modulus_table is not None:
            raise ValueError("PlasticState: give modulus or modulus_table, not both")
        self.material, self.modulus_table = material, modulus_table
        E = material.E if modulus is None else np.asarray(modulus, dtype=float)
        self.hardening, self.model, self.criterion, self.creep = hardening, model, criterion, creep
        self.n_points = n_points
        full = 6 if model == "3d" else 4
        self._full = "3d" if model == "3d" else "plane_strain"  # the layout of the state arrays
        self._n_in = 6 if model == "3d" else 3
        self._n_strain = 3 if model == "plane_stress" else full  # the mechanical strain's components
        stress = np.zeros((n_points, full))
        if initial_stress is not None:
            sigma0 = np.asarray(initial_stress, dtype=float)
            if sigma0.shape != (n_points, self._n_in) or not np.all(np.isfinite(sigma0)):
                raise ValueError(f"initial_stress: need {n_points} finite rows of {self._n_in}, got {sigma0.shape}")
            stress[:, slice(None) if model == "3d" else tensors.INPLANE] = sigma0
        self._committed = {
            "stress": stress,
            "p": np.zeros(n_points),
            "backstress": np.zeros((n_points, full)),
            "strain": np.zeros((n_points, self._n_strain)),
            "modulus": np.broadcast_to(np.asarray(E, dtype=float), (n_points,)).copy(),
            "c": np.zeros(n_points),
        }
        self._trial_strain: tuple[FloatArray, FloatArray, FloatArray] | None = None  # (mechanical, eigen, E)

    name = "plastic state"
    stress = Committed[FloatArray]("Committed stress [Pa] (full layout: 6 or 4 components).")
    p = Committed[FloatArray]("Committed equivalent plastic strain [-], ``(N,)``.")
    backstress = Committed[FloatArray]("Committed backstress β [Pa] (full layout).")
    _strain = Committed[FloatArray]("Mechanical strain of the committed state (its layout).", "strain")
    E = Committed[FloatArray]("Committed Young's modulus per point [Pa].", "modulus")
    c = Committed[FloatArray]("Committed equivalent creep strain [-] (0 without creep), ``(N,)``.")

    @property
    def G(self) -> FloatArray:
        """The committed shear modulus per point [Pa]."""
        return self.E * (self.material.shear_modulus / self.material.E)

    @property
    def K(self) -> FloatArray:
        """The committed bulk modulus per point [Pa]."""
        return self.E * (self.material.bulk_modulus / self.material.E)

    def _strain_layout(self, strain: ArrayLike, label: str) -> FloatArray:
        """A strain of the element layout (or, in plane strain, the full one) in the mechanical
        strain's layout: plane strain gets ε_zz = 0 where it is not given."""
        a = np.asarray(strain, dtype=float)
        allowed = (self._n_in, self._n_strain)
        if a.ndim != 2 or a.shape[0] != self.n_points or a.shape[1] not in allowed:
            raise ValueError(f"{label}: need shape ({self.n_points}, n) with n in {set(allowed)}, got {a.shape}")
        if a.shape[1] == self._n_strain:
            return a
        out = np.zeros((self.n_points, 4))
        out[:, tensors.INPLANE] = a
        return out

    def _modulus(self, T: ArrayLike | None) -> FloatArray:
        """E at the points for an update at temperature T."""
        if self.modulus_table is None:
            return self.E
        if T is None:
            raise ValueError(f"{self.modulus_table.name} needs a temperature field (T = None)")
        return np.broadcast_to(self.modulus_table(np.asarray(T, dtype=float)), (self.n_points,)).astype(float)

    def update(
        self,
        strain: FloatArray,
        eigenstrain: FloatArray | None = None,
        t0: float = 0.0,
        t1: float = 0.0,
        T: ArrayLike | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """Trial (stress, tangent) in the element layout at total strain ``strain`` (N, n)
        with the eigenstrain (thermal, ...) ``eigenstrain`` of the same layout, in plane strain
        also (N, 4) with its zz part (or None)."""
        total = self._strain_layout(strain, "strain")
        eigen = np.zeros_like(total) if eigenstrain is None else self._strain_layout(eigenstrain, "eigenstrain")
        mechanical = total - eigen
        if not np.all(np.isfinite(mechanical)):
            raise FloatingPointError(
                f"plastic update: non-finite strain at point "
                f"{int(np.flatnonzero(~np.isfinite(mechanical).all(axis=1))[0])}"
            )
        E = self._modulus(T)
        scale = E / self.material.E
        r = strain_update(
            self.stress * (E / self.E)[:, None],  # the committed elastic strain at the new modulus
            mechanical - self._strain,
            self.p,
            self.backstress,
            self.material.shear_modulus * scale,
            self.material.bulk_modulus * scale,
            self.hardening,
            self.model,
            T,
            self.criterion,
            None if self.creep is None else (self.creep, self.c, t0, t1),
        )
        self._trial, self._trial_strain = r, (mechanical, eigen, E)
        if self.model == "3d":
            return r.stress, r.tangent
        keep = tensors.INPLANE
        tangent = r.tangent if self.model == "plane_stress" else r.tangent[:, keep[:, None], keep[None, :]]
        return r.stress[:, keep], tangent

    def _elastic_strain(self, stress: FloatArray, E: FloatArray) -> FloatArray:
        """D⁻¹σ of full-layout stresses at moduli E, in the mechanical strain's layout
        (engineering shears; plane stress: in-plane, where σ_zz = 0 does no work)."""
        scale = E / self.material.E
        G, K = self.material.shear_modulus * scale, self.material.bulk_modulus * scale
        eps = tensors.deviator(stress, self._full) / (2 * G)[:, None]
        eps[:, :3] += (tensors.trace(stress, self._full) / (9 * K))[:, None]
        eps[:, 3:] *= 2.0
        return eps[:, tensors.INPLANE] if self.model == "plane_stress" else eps

    def _work_stress(self, stress: FloatArray) -> FloatArray:
        """The stress components that work on the mechanical strain's components."""
        return stress[:, tensors.INPLANE] if self.model == "plane_stress" else stress

    def stored_energy(self) -> FloatArray:
        """½ σ:D⁻¹σ of the last trial per point [J/m³] (σ_zz included)."""
        r, (_, _, E) = self._trialled()
        energy: FloatArray = 0.5 * np.einsum("pc,pc->p", self._work_stress(r.stress), self._elastic_strain(r.stress, E))
        return energy

    def step_work(self, eigenstrain_n: FloatArray | None) -> tuple[FloatArray, FloatArray]:
        """(inelastic, eigen) work per point of the last trial from the committed state [J/m³]:
        σ̄·Δε_in, with Δε_in = Δε_mech − (C₁σ₁ − Cₙσₙ) (plastic and creep), and the work the
        eigenstrain and the modulus change did on the stored energy, −σ̄·Δε* + ½ σₙ·(Cₙ − C₁)σ₁;
        ``eigenstrain_n``: the eigenstrain the committed energy refers to (as update takes it;
        None: zero)."""
        r, (mechanical, eigen, E) = self._trialled()
        eigen_n = 0.0 if eigenstrain_n is None else self._strain_layout(eigenstrain_n, "eigenstrain_n")
        s0, s1 = self.stress, r.stress
        mean = 0.5 * self._work_stress(s0 + s1)
        C0s0, C1s1 = self._elastic_strain(s0, self.E), self._elastic_strain(s1, E)
        inelastic = (mechanical - self._strain) - (C1s1 - C0s0)
        modulus = 0.5 * np.einsum("pc,pc->p", self._work_stress(s0), self._elastic_strain(s1, self.E) - C1s1)
        eigen_work = modulus - np.einsum("pc,pc->p", mean, eigen - eigen_n)
        return np.einsum("pc,pc->p", mean, inelastic), eigen_work

    def _trialled(self) -> tuple[ReturnResult, tuple[FloatArray, FloatArray, FloatArray]]:
        if self.trial is None or self._trial_strain is None:
            raise RuntimeError("plastic state: no trial update")
        return self.trial, self._trial_strain

    def _committed_of(self, trial: ReturnResult) -> dict[str, FloatArray]:
        _, (mechanical, _, E) = self._trialled()
        c = self.c if trial.creep_increment is None else self.c + trial.creep_increment
        return {
            "stress": trial.stress,
            "p": trial.p,
            "backstress": trial.backstress,
            "strain": mechanical,
            "modulus": E,
            "c": c,
        }

    def creep_share(self) -> FloatArray | None:
        """Per point, the creep part Δc/(Δc + Δp) of the last trial's inelastic strain increment
        (both flow along one deviator: 0 where nothing flowed), None without creep."""
        r = self.trial
        if r is None or r.creep_increment is None:
            return None
        dp = r.p - self.p
        total = r.creep_increment + dp
        return np.divide(r.creep_increment, total, out=np.zeros_like(total), where=total > 0)
