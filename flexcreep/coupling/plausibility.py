"""Plausibility: a run whose numbers stay finite but cannot be physics stops (status
``implausible``) or warns, by the scene's ``simulation.plausibility``.

Two checks on every recorded probe row (coupling.run.Probes), both read from replicated
state, so that every rank decides alike:

* **deflection**, per flexible body: |tip displacement| (its ``B_tip_u*`` probes, body frame)
  over its length, at most ``max_deflection_ratio``: far beyond the small deflections its
  linear modes describe (a diverging spin-up, a pole of a prescribed angle). A body of
  ``kinematics = "large"`` models deflections of the order of its length: its limit is
  ``max_deflection_ratio_large`` (default 1.5 lengths; an inextensible cantilever's tip stays
  within 2), which only a diverging run reaches.
* **energy**: the balance R = E − W + D, E the tree's mechanical energy (``energy_total``),
  W the work of the sources (``B_joint_work`` of the driven joints, ``B_load_work`` of the
  applied loads, ``B_torque_work`` of free joints' applied torques, ``B_slide_work`` of slide
  forces and prescribed slides, ``B_eigenstrain_work`` of eigenstrains that vary in time: a
  transient temperature, creep in the dynamics; coupling.work), D the energy dissipated
  (``B_energy_damping``, ``B_plastic_work``, ``B_creep_work``), must not grow above its initial value by more
  than ``max_energy_growth`` of the run's energy scale: the largest sum so far of |each
  energy|, |W| and D, and at least the strain energy of the flexible bodies deflected
  statically to the deflection limit (so that the start-up of a run from rest, whose energies
  are round-off, is not judged by its round-off: the spin-up's first step has E = 2e-20 J
  against W = 1.5e-22 J). Numerical damping (ρ∞ < 1) and joint and slide dampers only lower
  R. Every source and sink of a scene is probed, so the check runs on every scene.

Importable without the finite-element stack (coupling.plan holds the limits).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from flexcreep.io.probes import ProbeSeries
from flexcreep.multibody.integrators import solve_linear

ENERGIES = ("energy_kinetic", "energy_strain", "energy_gravity", "energy_springs")
#: the probe columns (by their ending) of the work put into the tree, and of the energy taken out
SOURCES = ("_joint_work", "_load_work", "_torque_work", "_slide_work", "_eigenstrain_work")
SINKS = ("_energy_damping", "_plastic_work", "_creep_work")


@dataclass(frozen=True)
class PlausibilityLimits:
    """The scene's ``simulation.plausibility``."""

    max_deflection_ratio: float = 0.2
    max_deflection_ratio_large: float = 1.5  # of a body with kinematics = "large"
    max_energy_growth: float = 0.05
    action: str = "stop"  # or "warn": the run goes on, the summary and one line say what fired


class Implausible(RuntimeError):
    """A plausibility check fired: the run stops (status ``implausible``) at the step it fired."""


@dataclass
class Finding:
    check: str  # "deflection" or "energy"
    body: str | None
    t: float
    value: float
    limit: float
    what: str
    setting: str = "max_deflection_ratio"  # the simulation.plausibility field of the limit

    def __str__(self) -> str:
        where = f" of body {self.body}" if self.body else ""
        return (
            f"{self.check} check{where} at t = {self.t:g} s: {self.what} = {self.value:.4g} exceeds "
            f"simulation.plausibility.{self.setting} = {self.limit:g}"
        )


def deflection_energy(bodies, ratio: float) -> float:
    """The strain energy [J] of the flexible ``bodies`` (coupling.run.BodyRun) each deflected
    statically in its reduced basis until its tip moves by ``ratio`` times its length in its
    softest direction: ½ δ² / λ_max(Φ_tip K⁻¹ Φ_tipᵀ), the tip compliance's largest eigenvalue."""
    energy = 0.0
    for b in bodies:
        if b.reduced.rigid:
            continue
        tip = b.reduced.probes["tip"][: b.fe.dim]
        compliance = tip @ solve_linear(b.reduced.K, tip.T)
        energy += 0.5 * (ratio * b.plan.geometry.length) ** 2 / np.linalg.eigvalsh(compliance)[-1]
    return float(energy)


@dataclass
class Plausibility:
    """The checks on a probe series as it grows: ``check()`` after each recorded row."""

    limits: PlausibilityLimits
    series: ProbeSeries
    lengths: dict[str, float]  # body name -> length [m] (flexible bodies with tip probes)
    energy_floor: float = 0.0  # the least energy scale [J] (deflection_energy)
    warn: Callable[[str], None] = print  # with action = "warn": tells a finding (once per check and body)
    large: frozenset[str] = frozenset()  # the bodies of kinematics = "large" (max_deflection_ratio_large)
    findings: list[Finding] = field(default_factory=list)

    def __post_init__(self):
        col = {c: i + 1 for i, c in enumerate(self.series.columns)}  # row 0 is t
        self._tips = [
            (name, length, [col[f"{name}_tip_u{c}"] for c in "xyz" if f"{name}_tip_u{c}" in col])
            for name, length in self.lengths.items()
        ]
        self._energies = [col[c] for c in ENERGIES]
        self._sources = [i for c, i in col.items() if c.endswith(SOURCES)]
        self._sinks = [i for c, i in col.items() if c.endswith(SINKS)]
        self.max_deflection = {name: 0.0 for name in self.lengths}
        self.max_energy_growth = 0.0
        self._start, self._scale = None, self.energy_floor

    def check(self) -> Implausible | None:
        """The last recorded row's verdict: Implausible for the first check that fires, or None
        (with action = "warn", a finding is kept and told through ``warn`` instead, once per
        check and body)."""
        return self._judge(self.series.last_row)

    def replay(self) -> None:
        """Judge every row the series holds, silently: a resumed run's checks then carry the
        start, scale, largest values and findings of the uninterrupted run (the series
        restored from a checkpoint holds its rows)."""
        for data_row in self.series.data:
            self._judge([float(x) for x in data_row], quiet=True)

    def _judge(self, row: list[float], quiet: bool = False) -> Implausible | None:
        found, energy = self._deflection(row), self._energy(row)
        if energy is not None:
            found.append(energy)
        if not found:
            return None
        told = {(f.check, f.body) for f in self.findings}
        new = next((f for f in found if (f.check, f.body) not in told), None)
        if new is None:
            return None
        self.findings.append(new)
        if quiet:
            return None
        if self.limits.action == "stop":
            return Implausible(str(new))
        self.warn(str(new))
        return None

    def _deflection(self, row) -> list[Finding]:
        t, found = row[0], []
        for name, length, columns in self._tips:
            setting = "max_deflection_ratio_large" if name in self.large else "max_deflection_ratio"
            limit = getattr(self.limits, setting)
            ratio = math.hypot(*[row[i] for i in columns]) / length
            self.max_deflection[name] = max(self.max_deflection[name], ratio)
            if not ratio <= limit:  # NaN fires too
                found.append(Finding("deflection", name, t, ratio, limit, "|tip displacement| / length", setting))
        return found

    def _energy(self, row) -> Finding | None:
        energies = [row[i] for i in self._energies]
        work, dissipated = sum([row[i] for i in self._sources]), sum([row[i] for i in self._sinks])
        balance = sum(energies) - work + dissipated
        self._scale = max(self._scale, sum(map(abs, energies)) + abs(work) + abs(dissipated))
        if self._start is None:
            self._start = balance
        if self._scale == 0.0:
            return None
        growth = (balance - self._start) / self._scale
        self.max_energy_growth = max(self.max_energy_growth, growth)
        if not growth <= self.limits.max_energy_growth:
            return Finding(
                "energy",
                None,
                row[0],
                growth,
                self.limits.max_energy_growth,
                "growth of E − W + D / energy scale",
                "max_energy_growth",
            )
        return None

    def summary(self) -> dict:
        """The summary's ``plausibility`` block: limits, the largest values met, what fired."""
        return {
            "limits": {
                "max_deflection_ratio": self.limits.max_deflection_ratio,
                "max_deflection_ratio_large": self.limits.max_deflection_ratio_large,
                "max_energy_growth": self.limits.max_energy_growth,
                "action": self.limits.action,
            },
            "max_deflection_ratio": self.max_deflection,
            "max_energy_growth": self.max_energy_growth,
            "fired": [str(f) for f in self.findings],
        }


def of_run(limits: PlausibilityLimits, bodies, series, warn: Callable[[str], None] = print) -> Plausibility:
    """The checks of a run of ``bodies`` (coupling.run.BodyRun) on its probe series."""
    return Plausibility(
        limits,
        series,
        {b.plan.name: b.plan.geometry.length for b in bodies if not b.reduced.rigid},
        deflection_energy(bodies, limits.max_deflection_ratio),
        warn,
        frozenset(b.plan.name for b in bodies if b.plan.kinematics == "large"),
    )
