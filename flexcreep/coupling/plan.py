"""The plan of a run: what the scene builder decides and the runner (coupling.run) carries out.

Plain records, importable without the finite-element stack, so that a scene is validated
and explained (``flexcreep validate``, ``explain``) without dolfinx, PETSc or SLEPc.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from flexcreep.coupling.plausibility import PlausibilityLimits
from flexcreep.fem.mesh import BodyModel, LinkGeometry, MeshSpec
from flexcreep.materials.creep import CreepLaw
from flexcreep.materials.damage import KachanovRabotnov
from flexcreep.materials.thermal import TemperatureField
from flexcreep.multibody.motion import PrescribedAngle
from flexcreep.multibody.tree import FreeSlide, Joint


@dataclass
class BodyPlan:
    name: str
    geometry: LinkGeometry
    mesh: MeshSpec
    model: BodyModel
    n_modes: int  # eigenmodes (a nodal body: computed for their frequencies only)
    motion: PrescribedAngle | None  # None: a free joint (see `free_joint`)
    geometric_stiffening: bool = False
    stiffening_states: tuple[str, ...] = ()  # the unit load states its scene excites
    temperature: TemperatureField | None = None
    thermal_shock: bool = False
    thermal_correction: bool = True  # add the static thermal response to the modal basis
    creep_law: CreepLaw | None = None
    creep_k: float = 1.0  # the paper's dynamic-creep coefficient
    creep_a66: float | None = None  # an orthotropic body's matrix creep: Sun & Chen's a66 (materials.matrix_creep)
    creep_during_dynamics: bool = False  # the creep strain keeps evolving in the dynamic phase
    creep_correction: bool = True  # with dynamic creep: add the shape of the creep to come to the basis
    damage: DamagePlan | None = None  # creep damage in its creep phase (coupling.damage)
    parent: int = -1  # index of the parent body, −1 for ground (joint at the parent's tip)
    free_joint: Joint | None = None  # spring, damper and applied torque of a free joint
    initial_angle: float = 0.0  # of a free joint [rad]
    initial_rate: float = 0.0  # [rad/s]
    slide: PrescribedAngle | FreeSlide | None = None  # translation ζ of the joint [m]: ζ(t) or free
    slide_axis: np.ndarray | None = None
    initial_slide: float = 0.0  # of a free slide [m]
    initial_slide_rate: float = 0.0  # [m/s]
    joint_axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))  # revolute axis
    correction_states: tuple[str, ...] = ()  # unit load states whose static responses join the basis
    attach: str | int | list = "tip"  # where on the parent the joint sits (FlexibleBody.load_site)
    damping: tuple[str, list[float]] | None = None  # ("ratio", [ζ, ...]) or ("rayleigh", [α, β])
    loads: list[LoadPlan] = field(default_factory=list)
    load_corrections: bool = False  # the static responses to unit loads at the loads' sites join the basis
    facet_groups: dict = field(default_factory=dict)  # facet group -> the field naming it (checked on meshing)
    coordinates: str = "modal"  # or "nodal": every free displacement dof (fem.nodal_body)
    plasticity: tuple | None = None  # (criterion, materials.plasticity.Hardening) of a plastic body
    plastic_corrections: int = 0  # a modal plastic body's plastic-strain correction vectors (fem.plastic_corrections)
    elastic_law: object | None = None  # materials.nonlinear_elastic.NonlinearElastic of a nodal body
    linearised_law: object | None = None  # the elastic law a modal body takes linearised (its tangent at ε = 0)
    kinematics: str = "small"  # or "large": Green–Lagrange strain on nodal coordinates (fem.large_deformation)


@dataclass
class DamagePlan:
    """Kachanov–Rabotnov damage with a body's creep: the law at the points, the largest change
    of ω since the last modal refresh that triggers the next (``refresh``), and the largest
    change of ω a creep step may make (``max_step``; the step control's damage limit)."""

    law: KachanovRabotnov
    refresh: float = 0.02
    max_step: float = 0.05


@dataclass
class LoadPlan:
    """An applied load before its site exists (multibody.loads.AppliedLoad)."""

    at: str | int | list  # FlexibleBody.load_site
    force: Callable[[float], np.ndarray] | None
    moment: Callable[[float], np.ndarray] | None
    inertial: bool
    name: str  # the scene field, e.g. bodies[0].loads[1]


@dataclass
class CreepPhasePlan:
    """A quasi-static creep phase held at ``pose`` for ``duration`` seconds (adaptive steps)."""

    duration: float
    pose: float
    max_increment: float = 1e-4
    first_step: float = 1.0
    max_steps: int = 2000


@dataclass
class AccuracyPlan:
    """An error target (scene [accuracy]): the probes.csv ``column`` whose peak-relative error
    is to stay within ``rtol``, and the most eigenmodes per body the search may take
    (coupling.accuracy)."""

    column: str
    rtol: float
    max_modes: int = 30


@dataclass
class RunPlan:
    """Everything a run needs, decided by the scene builder."""

    name: str
    bodies: list[BodyPlan]
    gravity: np.ndarray  # (3,) inertial [m/s^2]
    t_end: float
    dt: float
    rho_inf: float
    initial: str  # "rest", "static_gravity" or "quasi_static"
    newton_rtol: float = 1e-10
    linear_solver: str = "superlu"  # a nodal scene's Newton solve: superlu, mumps, iterative (fem.dynamics_solver)
    kernel: str = "auto"  # the time step: "compiled" where a kernel exists (multibody.compiled), "python", or "auto"
    output_every: int = 10
    xdmf: bool = True
    plots: bool = True
    checkpoint_wall: float = 0.0  # wall seconds between checkpoints (0: none by wall time; coupling.checkpoint)
    checkpoint_every: float = 0.0  # simulated seconds between checkpoints (0: none by simulated time)
    settings: dict = field(default_factory=dict)  # the resolved scene (a resumed run must have the same)
    active_terms: dict[str, str] = field(default_factory=dict)  # term -> why it is active
    body_terms: dict[str, dict[str, str]] = field(default_factory=dict)  # body -> term -> why (or why not)
    creep_phase: CreepPhasePlan | None = None
    fast_path: bool = True  # integrate a single driven link with SwingingLink (equal to the tree, faster)
    plausibility: PlausibilityLimits = field(default_factory=PlausibilityLimits)
    accuracy: AccuracyPlan | None = None  # choose modes, dt and mesh for a probe's tolerance


def held_angle(plan: RunPlan, j: int) -> float | None:
    """The joint angle at which body j is held for its creep phase, if the held static load
    is its own weight alone (a body on ground without children; the first body's pose is the
    scene's creep_phase.pose), else None: its load comes from the whole tree's statics."""
    bplan = plan.bodies[j]
    if bplan.parent >= 0 or any(b.parent == j for b in plan.bodies):
        return None
    if j == 0 and plan.creep_phase is not None:
        return plan.creep_phase.pose
    return bplan.motion.angle(0.0) if bplan.motion is not None else bplan.initial_angle
