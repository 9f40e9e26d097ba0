"""Run a scene's plan: build the bodies (fem), reduce them, integrate (multibody), write.

Every rank holds the same reduced arrays (the fem layer sums them over the
communicator), so the time loop runs identically on each rank; rank 0 writes the
history files and the XDMF (from fields gathered to it).
"""

from __future__ import annotations

import resource
import signal
import sys
import time
from contextlib import nullcontext
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np
from mpi4py import MPI

from flexcreep.coupling import accuracy, deflection, plausibility
from flexcreep.coupling.checkpoint import Checkpoints
from flexcreep.coupling.creep_bodies import CreepBody, rupture_error
from flexcreep.coupling.damage import BodyRuptured
from flexcreep.coupling.dynamic_creep import DynamicCreep
from flexcreep.coupling.eigenstrains import Eigenstrains
from flexcreep.coupling.material_bodies import MaterialBody, material_body
from flexcreep.coupling.phases import (
    CreepPhaseFailed,
    CreepResult,
    creep_increment_load,
    creep_phase,
    held_gravity_load,
)
from flexcreep.coupling.plan import BodyPlan, CreepPhasePlan, RunPlan, held_angle
from flexcreep.coupling.plastic_bodies import plastic_corrections
from flexcreep.coupling.tree_phases import creep_eigenstrains, held_load
from flexcreep.coupling.work import SourceWork
from flexcreep.fem._compat import DOLFINX_VERSION
from flexcreep.fem.body import FlexibleBody
from flexcreep.fem.dynamics_solver import newton_solver
from flexcreep.fem.large_deformation import GreenLagrangeForce, large_deformation_force
from flexcreep.fem.mesh import link_mesh, msh_path
from flexcreep.fem.nodal_body import bridge_for
from flexcreep.io import interrupt
from flexcreep.io.console import Progress
from flexcreep.io.interrupt import Interrupted
from flexcreep.io.output import OutputFolder
from flexcreep.io.pictures import PeakPictures
from flexcreep.io.probes import ProbeSeries
from flexcreep.io.xdmf import BodyXDMF
from flexcreep.multibody.body import EigenstrainLoad
from flexcreep.multibody.held_pose import HeldPose, rigid_part
from flexcreep.multibody.held_pose import held_pose as tree_held_pose
from flexcreep.multibody.integrators import GeneralizedAlpha, LinearSolver, State
from flexcreep.multibody.loads import AppliedLoad, load_work, modal_damping, rayleigh_damping
from flexcreep.multibody.reduced_body import ReducedBody
from flexcreep.multibody.system import SwingingLink, link_class
from flexcreep.multibody.tree import Joint, Tree, TreeBody, spinning_eigenvalues


class RunFailed(RuntimeError):
    """The time loop stopped (``status``: "failed", "implausible" by coupling.plausibility,
    "interrupted" by a signal, or "ruptured" by a creep rupture), or a creep phase did ("failed",
    "ruptured"); after a rupture ``report`` holds summary.json's ``rupture`` entry; outputs up to
    the last good step were written."""

    def __init__(self, message: str, status: str = "failed", report: dict | None = None):
        super().__init__(message)
        self.status, self.report = status, report


@dataclass
class Timer:
    seconds: dict[str, float] = field(default_factory=dict)

    def phase(self, name: str):
        timer = self

        class _Phase:
            def __enter__(self):
                self.t0 = time.perf_counter()

            def __exit__(self, *exc):
                timer.seconds[name] = timer.seconds.get(name, 0.0) + time.perf_counter() - self.t0

        return _Phase()


def build_body(plan: BodyPlan, comm: MPI.Comm, timer: Timer) -> FlexibleBody:
    """Mesh the link, set up its operators and compute its modes."""
    with timer.phase("mesh"):
        mesh = link_mesh(plan.geometry, plan.mesh, comm)
    with timer.phase("assembly"):
        body = FlexibleBody(mesh, plan.model, plan.name)
        for group, name in plan.facet_groups.items():  # before the eigenproblem
            body.facet_measure(group, name)
        if plan.coordinates == "nodal":
            body.keep_nodal_coordinates()
    with timer.phase("eigenproblem"):
        body.compute_modes(plan.n_modes)
    return body


@dataclass
class BodyRun:
    """One body through the per-body pipeline (prepare_bodies): its eigenstrain and creep
    providers (``eigen``, ``dynamic``) own their state; ``load`` is what the tree sees of them
    (multibody.body.EigenstrainLoad)."""

    plan: BodyPlan
    fe: FlexibleBody
    reduced: ReducedBody
    eigen: Eigenstrains
    load: EigenstrainLoad | None
    creep: CreepResult | None = None  # the end of its creep phase (or the elastic start of dynamic creep)
    dynamic: DynamicCreep | None = None  # creep evolving with the dynamics
    damping: np.ndarray | None = None  # structural damping of its modal rates (multibody.loads)
    loads: list[AppliedLoad] = field(default_factory=list)  # its applied loads at their sites
    material_body: MaterialBody | None = None  # a nodal body's point material (coupling.material_bodies)
    large: GreenLagrangeForce | None = None  # the internal force of a body of kinematics = "large"


def held_static_load(plan: RunPlan, j: int, bodies: list[FlexibleBody]):
    """The assembled static load on body j held for its creep phase (PETSc vector): its weight
    at its held angle for a body on ground that carries no other (held_angle), else its weight
    and its children's tip load from the statics of the whole tree held at its initial pose
    (multibody.held_pose, coupling.tree_phases.held_load). ``bodies``: every body of the plan,
    meshed (only their rigid moments and attachment points are read)."""
    angle = held_angle(plan, j)
    if angle is not None:
        return held_gravity_load(bodies[j], plan.gravity, angle, plan.bodies[j].joint_axis)
    held = held_tree(plan, bodies)
    return held_load(bodies[j], held.gravity[j], held.tip_force[j], held.tip_moment[j])


def held_tree(plan: RunPlan, bodies: list[FlexibleBody]) -> HeldPose:
    """The plan's tree held at rest at its initial pose, undeformed (multibody.held_pose), from
    the bodies' rigid moments: per body its frame, gravity in it and its children's tip load."""
    records = []
    for bplan, body in zip(plan.bodies, bodies):
        rigid = rigid_part(bplan.name, *body.rigid_moments())
        if bplan.parent < 0:
            records.append(TreeBody(rigid, _joint(bplan)))
            continue
        parent = plan.bodies[bplan.parent]
        point = (
            np.array([parent.geometry.length, 0.0, 0.0])
            if bplan.attach == "tip"
            else bodies[bplan.parent].load_site(bplan.attach, f"{bplan.name}.attach").point
        )
        records.append(
            TreeBody(
                rigid,
                _joint(bplan),
                parent=bplan.parent,
                attach=point,
                attach_displacement=np.zeros((3, 0)),
                attach_rotation=np.zeros((3, 0)),
            )
        )
    return tree_held_pose(
        records, plan.gravity, [b.initial_angle for b in plan.bodies], [b.initial_slide for b in plan.bodies]
    )


def _joint(bplan: BodyPlan) -> Joint:
    """The joint of a body: prescribed θ(t) or free (spring, damper, torque), about its axis,
    with its slide."""
    joint = (
        Joint(prescribed=bplan.motion, axis=bplan.joint_axis)
        if bplan.motion is not None
        else replace(bplan.free_joint, axis=bplan.joint_axis)
    )
    if bplan.slide is not None:
        joint.slide, joint.slide_axis = bplan.slide, bplan.slide_axis
    return joint


@dataclass
class CreepStart:
    """Where a creeping body's creep begins: the end of its creep phase (or, without one, its
    elastic state under its held load: a phase of length 0); ``thermal``: its eigenstrains on
    the eigenmode basis the phase used."""

    thermal: Eigenstrains
    phase: CreepResult


def creep_start(
    plan: RunPlan,
    j: int,
    bodies: list[FlexibleBody],
    comm: MPI.Comm,
    timer: Timer,
    out: OutputFolder,
    progress: bool,
    checkpoints: Checkpoints | None = None,
) -> CreepStart | None:
    """The creep phase of body j (or its start of dynamic creep); None if it does not creep.
    Its history goes to ``out`` as it grows; a failed phase raises RunFailed. ``checkpoints``:
    the phase's end is saved there, or taken from there (a resumed run)."""
    bplan, body = plan.bodies[j], bodies[j]
    if bplan.creep_law is None or (plan.creep_phase is None and not bplan.creep_during_dynamics):
        return None
    if bplan.plasticity is not None:  # it creeps in its plastic point state (coupling.plastic_bodies)
        return None
    thermal = creep_eigenstrains(body, bplan)
    name = "creep.csv" if len(plan.bodies) == 1 else f"{bplan.name}.creep.csv"
    history = ProbeSeries if plan.creep_phase is None else partial(out.series, name)  # flushed as it goes
    with timer.phase("creep phase"):
        try:
            external = held_static_load(plan, j, bodies)
            phase = plan.creep_phase or CreepPhasePlan(0.0, held_angle(plan, j) or 0.0)  # a tree body: held at its pose
            run_phase = creep_phase if checkpoints is None else partial(checkpoints.creep_phase, j)
            result = run_phase(
                body, thermal.bridge, thermal, bplan, phase, external, progress=progress, new_series=history
            )
        except CreepPhaseFailed as err:
            status = "failed" if err.rupture is None else "ruptured"
            raise RunFailed(
                f"{plan.name}: {err}; the creep history so far is in {out / name}", status, err.rupture
            ) from None
    return CreepStart(thermal, phase=result)


def prepare_body(plan: RunPlan, j: int, body: FlexibleBody, start: CreepStart | None, timer: Timer) -> BodyRun:
    """Body j of the plan (meshed, with its modes) from its creep start through correction
    vectors and reduction to its eigenstrain and creep providers (BodyRun)."""
    bplan = plan.bodies[j]
    material, model = bplan.model.material, body.element_model
    creep = None if start is None else start.phase
    with timer.phase("assembly"):
        corrections = []
        if bplan.temperature is not None and bplan.thermal_correction:
            corrections.append(body.eigenstrain_load_form(body.thermal_eigenstress(bplan.temperature)))
        initial = None if bplan.model.initial_state is None else body.initial_state_stress()
        if initial is not None and bplan.thermal_correction:  # the static shape of ε0 and σ0's load
            corrections.append(body.eigenstrain_load_form(initial))
        if (
            plan.creep_phase is not None and creep is not None and body.nodal is None
        ):  # the crept shape: the basis holds the phase's end
            corrections.append(creep.statics.load_vector(start.thermal.eigenstress(creep.eigenstrain)))
        if creep is not None and bplan.creep_during_dynamics and bplan.creep_correction:  # the creep to come
            corrections.append(creep_increment_load(creep, start.thermal, plan.dt))
        corrections += [body.unit_load_form(s) for s in bplan.correction_states]
        for load in bplan.loads if bplan.load_corrections else ():
            if not isinstance(load.at, list):  # a point has no finite-element load of its own
                forces, moments = body.region_unit_loads(load.at, load.name)
                corrections += [
                    *(forces if load.force is not None else []),
                    *(moments if load.moment is not None else []),
                ]
        if corrections:
            body.add_static_corrections(corrections)
        plastic_added = plastic_corrections(bplan, body)  # after the others: it spans what they miss
        reduced = body.reduce(bplan.n_modes, bplan.stiffening_states)
        loads = [
            AppliedLoad(body.load_site(load.at, f"{load.name}.at"), load.force, load.moment, load.inertial, load.name)
            for load in bplan.loads
        ]
        eigen = Eigenstrains(
            bridge_for(body, bplan.kinematics),
            material,
            model,
            bplan.temperature,
            bplan.thermal_shock,
            frozen=None if creep is None else creep.eigenstrain,
            alpha_table=bplan.model.alpha_table,
            initial_state=bplan.model.initial_state,
        )
    dynamic = None
    creeping = creep if start is not None and bplan.creep_during_dynamics else None
    if creeping is not None and body.nodal is None:  # a nodal body creeps at its points (coupling.creep_bodies)
        dynamic = DynamicCreep(
            creep.state, eigen, creep.t_final, None if bplan.damage is None else bplan.damage.refresh, bplan.name
        )
    points = material_body(bplan, body, eigen, creeping, plastic_added)
    load = None
    if eigen.active and points is None:  # a material body takes its temperature at the points
        load = EigenstrainLoad(eigen.load(0.0) if eigen.steady and dynamic is None else eigen.load)
    damping = None
    if bplan.damping is not None:
        kind, values = bplan.damping
        damping = modal_damping(reduced, values) if kind == "ratio" else rayleigh_damping(reduced, *values)
    large = large_deformation_force(bplan.kinematics, body) if points is None else None  # a material one: its bridge
    return BodyRun(bplan, body, reduced, eigen, load, creep, dynamic, damping, loads, points, large)


def prepare_bodies(
    plan: RunPlan,
    comm: MPI.Comm,
    timer: Timer,
    out: OutputFolder,
    progress: bool,
    checkpoints: Checkpoints | None = None,
) -> list[BodyRun]:
    """The per-body pipeline of every body: mesh → operators → modes (all bodies first, so that
    a creep phase may see the whole tree) → creep phase → correction vectors → reduction →
    eigenstrain and creep providers."""
    fe = [build_body(bplan, comm, timer) for bplan in plan.bodies]
    starts = [creep_start(plan, j, fe, comm, timer, out, progress, checkpoints) for j in range(len(fe))]
    return [prepare_body(plan, j, fe[j], starts[j], timer) for j in range(len(fe))]


def tree_bodies(plan: RunPlan, bodies: list[BodyRun], timer: Timer) -> list[TreeBody]:
    """The TreeBody records of the plan's bodies: joints, attachments (the parent's tip-face
    centre, or any site of it: FlexibleBody.load_site), eigenstrain loads, damping, applied loads."""
    out = []
    for b in bodies:
        bplan = b.plan
        joint = _joint(bplan)
        internal = b.large if b.material_body is None else b.material_body.force
        own = dict(eigenstrain=b.load, damping=b.damping, loads=b.loads, internal=internal)
        if bplan.parent < 0:
            out.append(TreeBody(b.reduced, joint, **own))
        elif bplan.attach == "tip":
            parent, geometry = bodies[bplan.parent].reduced, plan.bodies[bplan.parent].geometry
            out.append(
                TreeBody(
                    b.reduced,
                    joint,
                    parent=bplan.parent,
                    attach=np.array([geometry.length, 0, 0]),
                    attach_displacement=parent.probes["tip"],
                    attach_rotation=parent.probes["tip_rotation"],
                    **own,
                )
            )
        else:
            with timer.phase("assembly"):
                site = bodies[bplan.parent].fe.load_site(bplan.attach, f"{bplan.name}.attach")
            out.append(
                TreeBody(
                    b.reduced,
                    joint,
                    parent=bplan.parent,
                    attach=site.point,
                    attach_displacement=site.displacement,
                    attach_rotation=site.rotation,
                    **own,
                )
            )
    return out


def multibody_system(plan: RunPlan, records: list[TreeBody]):
    """The tree of the bodies, or its proven fast path (SwingingLink.of_tree) where it fits."""
    if plan.fast_path:
        link = link_class(plan.kernel, round(plan.t_end / plan.dt)).of_tree(records, plan.gravity)
        if link is not None:
            return link
    return Tree(records, plan.gravity)


def creeping_points(b: BodyRun) -> DynamicCreep | CreepBody | None:
    """What creeps in the dynamics of body run ``b``: a modal body's lagged creep, a nodal body's
    creep state at its points, or None."""
    return b.material_body if isinstance(b.material_body, CreepBody) else b.dynamic


class Probes:
    """The one probe schema of every scene, per body ``B``: ``B_tip_ux, B_tip_uy[, B_tip_uz]``
    (mean tip-face displacement, body frame; none for a rigid body), ``B_angle`` (joint
    angle), ``B_slide`` (a free slide's ζ), ``B_joint_torque`` (about the joint axis) and
    ``B_joint_Fx, B_joint_Fy[, B_joint_Fz]`` (the joint's force on the body and all it
    carries, body frame); then ``energy_kinetic, energy_strain, energy_gravity,
    energy_springs, energy_total`` of the whole tree; then per body on a prescribed joint
    ``B_joint_work`` (the drive torque's work ∫τθ̇ dt, trapezoidal), per damped body
    ``B_energy_damping`` (the energy dissipated so far), per loaded body ``B_load_work`` (the work
    of its applied loads), per body creeping in the dynamics ``B_creep_p_max`` (its largest
    equivalent creep strain; with creep damage also ``B_damage_max``, its largest ω), per
    elastic-plastic body ``B_plastic_work`` (the plastic work dissipated so far,
    coupling.plastic_bodies) and per nodal body creeping at its points ``B_creep_work`` (the
    creep, and damage, dissipation so far; coupling.creep_bodies); last the work
    of the other sources (coupling.work): ``B_torque_work`` (a free joint's applied torque),
    ``B_slide_work`` (a slide force, or the force a prescribed slide needs) and
    ``B_eigenstrain_work`` (eigenstrains varying in time; of a nodal body with a point material,
    coupling.material_bodies, whose temperature acts at its points, −∫σ:dε_th dV). (Damped and
    loaded bodies always run on the Tree.)"""

    ENERGIES = ("kinetic", "strain", "gravity", "springs")

    def __init__(self, plan: RunPlan, bodies: list[BodyRun], system, out: OutputFolder):
        self.plan, self.bodies, self.system = plan, bodies, system
        columns, self._layout = [], []
        for j, b in enumerate(bodies):
            d, name = b.fe.dim, b.plan.name
            tip = 0 if b.reduced.rigid else d
            modal = system.modal_index[j]
            slide = system.slide_index.get(j)
            self._layout.append(
                (b.reduced.probes["tip"][:tip], slice(modal[0], modal[-1] + 1) if tip else None, slide, d)
            )
            columns += [f"{name}_tip_u{c}" for c in "xyz"[:tip]] + [f"{name}_angle"]
            columns += [f"{name}_slide"] if slide is not None else []
            columns += [f"{name}_joint_torque"] + [f"{name}_joint_F{c}" for c in "xyz"[:d]]
        columns += [f"energy_{e}" for e in self.ENERGIES] + ["energy_total"]
        self._driven = [(j, b.plan.motion) for j, b in enumerate(bodies) if b.plan.motion is not None]
        creeping = [(b.plan.name, creeping_points(b)) for b in bodies if creeping_points(b) is not None]
        self._creeping = [points for _, points in creeping]
        self._damaging = [points for _, points in creeping if points.damage_max is not None]
        columns += [f"{bodies[j].plan.name}_joint_work" for j, _ in self._driven]
        self._damped = [j for j, b in enumerate(bodies) if b.damping is not None]
        self._loaded = [j for j, b in enumerate(bodies) if b.loads]
        columns += [f"{bodies[j].plan.name}_energy_damping" for j in self._damped]
        columns += [f"{bodies[j].plan.name}_load_work" for j in self._loaded]
        columns += [f"{name}_creep_p_max" for name, _ in creeping]
        columns += [f"{name}_damage_max" for name, points in creeping if points.damage_max is not None]
        material_bodies = [b for b in bodies if b.material_body is not None]
        self._points = [b.material_body for b in material_bodies]
        columns += [f"{b.plan.name}_plastic_work" for b in material_bodies if b.material_body.yields]
        columns += [f"{b.plan.name}_creep_work" for b in material_bodies if b.material_body.creeps]
        columns += [f"{b.plan.name}_eigenstrain_work" for b in material_bodies if b.material_body.heats]
        self.sources = SourceWork(bodies, system)
        self.series = out.series("probes.csv", columns + self.sources.columns)
        self.work = [0.0] * len(self._driven)
        self._power = None
        self.dissipated = np.zeros(len(self._damped) + len(self._loaded))
        self._last = None  # q, damping forces and load states of the last recorded step

    def _dissipation(self, s: State) -> list[float]:
        """Dissipated energy, ½(F_n + F_n+1)·(q_n+1 − q_n) per step (exactly what the trapezoidal
        rule, ρ∞ = 1, takes out of a linear system), and the loads' work (multibody.loads.load_work)."""
        if not self.dissipated.size:
            return []
        damping, loads = self.system.damping_forces(s.v), self.system.load_states(s.t, s.q, s.v)
        if self._last is not None:
            q, damping_before, loads_before = self._last
            nd = len(self._damped)
            self.dissipated[:nd] += [0.5 * (damping[j] + damping_before[j]) @ (s.q - q) for j in self._damped]
            self.dissipated[nd:] += [load_work(loads_before[j], loads[j]) for j in self._loaded]
        self._last = s.q, damping, loads
        return self.dissipated.tolist()

    def checkpoint(self) -> dict[str, np.ndarray]:
        """What :meth:`restore` needs to go on after the last recorded step (coupling.checkpoint)."""
        return {
            "rows": self.series.data,
            "work": np.array(self.work),
            "power": np.array(self._power),
            "dissipated": self.dissipated.copy(),
            **{f"sources.{k}": v for k, v in self.sources.checkpoint().items()},
        }

    def restore(self, s: State, saved: dict[str, np.ndarray]) -> None:
        """Go on from a :meth:`checkpoint` taken at state ``s``."""
        self.series.restore(saved["rows"])
        self.work, self._power, self.dissipated = saved["work"].tolist(), saved["power"].tolist(), saved["dissipated"]
        self.sources.restore({k[len("sources.") :]: v for k, v in saved.items() if k.startswith("sources.")})
        if self.dissipated.size:
            self._last = s.q, self.system.damping_forces(s.v), self.system.load_states(s.t, s.q, s.v)

    def record(self, s: State) -> None:
        angles, loads, energy = self.system.probe_state(s.t, s.q, s.v, s.qdd)
        power = [loads[j][1] * motion.rate(s.t) for j, motion in self._driven]
        if self._power is not None:
            half_dt = 0.5 * self.plan.dt
            self.work = [w + half_dt * (p + p_prev) for w, p, p_prev in zip(self.work, power, self._power)]
        self._power = power
        values = []
        for (tip, modal, slide, d), theta, (force, torque) in zip(self._layout, angles, loads):
            if modal is not None:
                values += (tip @ s.q[modal]).tolist()
            values.append(theta)
            if slide is not None:
                values.append(s.q[slide])
            values.append(torque)
            values += force[:d].tolist()
        values += [energy[e] for e in self.ENERGIES] + [sum(energy.values())]
        self.series.record(
            s.t,
            values
            + self.work
            + self._dissipation(s)
            + [points.p_max for points in self._creeping]
            + [points.damage_max for points in self._damaging]
            + [points.dissipated for points in self._points if points.yields]
            + [points.crept for points in self._points if points.creeps]
            + [points.heated for points in self._points if points.heats]
            + self.sources.record(s, loads),
        )


def run(
    plan: RunPlan,
    out: Path,
    comm: MPI.Comm = MPI.COMM_WORLD,
    progress: bool = True,
    resume: bool = False,
    pictures: PeakPictures | None = None,
) -> dict:
    """Run the plan, write ``out``/summary.json, probes.csv, XDMF and plots; return the summary.
    Every scene takes the same way: each body through prepare_body, the bodies into one tree
    (multibody.tree, or its fast path), one time loop, one probe schema (Probes). The folder
    holds this run's files only, written as the run goes (io.output), and its checkpoints
    (coupling.checkpoint); ``resume``: go on from the last checkpoint in ``out``. Rank 0's
    renderer of the pictures (plots and XDMF on) starts now unless ``pictures`` is one started
    earlier (the command line's): its imports overlap the run."""
    report = None
    if plan.accuracy is not None:  # choose modes, dt and mesh for the probe's tolerance (trial runs)
        plan, report = accuracy.choose(plan, comm, progress)
    checkpoints = Checkpoints(plan, out, comm, resume)
    if pictures is None and plan.plots and plan.xdmf and comm.rank == 0:
        pictures = PeakPictures()
    with (
        OutputFolder(out, comm, plan.name, [b.name for b in plan.bodies], resume) as folder,
        pictures or nullcontext(),
    ):
        return _run(plan, folder, comm, progress, checkpoints, pictures, report)


def start(plan: RunPlan, system, linear_solver: LinearSolver | None = None) -> tuple[GeneralizedAlpha, State]:
    """The integrator of the plan and the system's state at t = 0 (joints and slides at their
    initial values, the elastic state as ``plan.initial`` says); ``linear_solver``: its Newton
    corrections' (None: dense LU; fem.dynamics_solver.newton_solver for nodal bodies)."""
    q0, u0 = np.zeros(system.n), np.zeros(system.n)
    for j, i in system.joint_index.items():
        q0[i], u0[i] = plan.bodies[j].initial_angle, plan.bodies[j].initial_rate
    for j, i in system.slide_index.items():
        q0[i], u0[i] = plan.bodies[j].initial_slide, plan.bodies[j].initial_slide_rate
    q0 = system.initial_coordinates(plan.initial, 0.0, q0, u0)
    integrator = GeneralizedAlpha(plan.rho_inf, plan.dt, rtol=plan.newton_rtol, linear_solver=linear_solver)
    return integrator, integrator.initial_state(system, 0.0, q0, u0)


def _run(
    plan: RunPlan,
    out: OutputFolder,
    comm: MPI.Comm,
    progress: bool,
    checkpoints: Checkpoints,
    pictures=None,
    accuracy_report: dict | None = None,
) -> dict:
    timer = Timer()
    t_start = time.perf_counter()
    bodies = prepare_bodies(plan, comm, timer, out, progress, checkpoints)
    system = multibody_system(plan, tree_bodies(plan, bodies, timer))
    integrator, state = start(plan, system, newton_solver(plan.linear_solver, [b.reduced for b in bodies], comm))
    probes = Probes(plan, bodies, system, out)
    warn = partial(print, "flexcreep: warning: implausible:", file=sys.stderr) if comm.rank == 0 else lambda _: None
    checks = plausibility.of_run(plan.plausibility, bodies, probes.series, warn)

    writers = []
    if plan.xdmf:
        for b in bodies:
            fields = (
                ("von_mises",)
                + (("temperature",) if b.plan.temperature is not None else ())
                + (("creep_strain",) if b.creep is not None or b.dynamic is not None else ())
                + (("damage",) if b.plan.damage is not None else ())
                + (b.material_body.field_names() if b.material_body is not None else ())
            )
            writers.append(BodyXDMF(b.fe, out / f"{b.plan.name}.xdmf", b.eigen.bridge, fields))

    def write(s: State):
        for j, (b, writer, (_, A, R)) in enumerate(zip(bodies, writers, system.frames(s.t, s.q, s.v))):
            eta = s.q[system.modal_index[j]]
            fields = {"von_mises": b.eigen.von_mises(s.t, eta)}
            if b.plan.temperature is not None:
                fields["temperature"] = b.eigen.temperature_at(s.t)
            if b.dynamic is not None or b.creep is not None:
                fields["creep_strain"] = (b.creep.state if b.dynamic is None else b.dynamic.state).p
            if b.plan.damage is not None:
                fields["damage"] = b.creep.state.damage
            if b.material_body is not None:
                fields.update(b.material_body.fields())  # its von Mises stress is the committed state's
            writer.write(s.t, eta, A, fields, origin=R)

    creeping = [(j, b.dynamic) for j, b in enumerate(bodies) if b.dynamic is not None]
    points = [(j, b.material_body) for j, b in enumerate(bodies) if b.material_body is not None]

    def advance(s: State):
        with timer.phase("dynamic creep"):
            for j, dynamic in creeping:
                dynamic.advance(s.t, s.q[system.modal_index[j]])
        for j, body in points:
            body.commit(s.q[system.modal_index[j]], s.t)

    state = checkpoints.resume(state, probes, writers, bodies)
    if checkpoints.step:
        checks.replay()
    state, steps_done, error = _time_loop(
        plan,
        integrator,
        system,
        state,
        probes.record,
        write if writers else None,
        timer,
        progress,
        comm,
        advance if creeping or points else None,
        checks.check,
        checkpoints,
    )
    error = rupture_error(error, [b.material_body for b in bodies])  # a nodal body's rupture names it
    checkpoints.stopped(steps_done, state, error)
    for writer in writers:
        writer.close()  # collective: not after an error that reached only some ranks (cli aborts)
    summary = _summary(
        plan,
        comm,
        timer,
        t_start,
        state,
        steps_done,
        error,
        probes.series,
        {
            b.plan.name: _body_summary(plan, b, timer, steps_done, state.q[system.modal_index[j]], state.t)
            for j, b in enumerate(bodies)
        },
    )
    modes = sum(b.reduced.n_modes for b in bodies)
    kind = "SwingingLink" if isinstance(system, SwingingLink) else "Tree"
    summary["system"] = kind
    summary["plausibility"] = checks.summary()
    summary["deflection"] = deflection.measured(plan, probes.series)  # a note past a few per cent
    summary["kernel"] = "compiled" if hasattr(system, "compiled_step") else "python"
    summary.update(checkpoints.summary())
    if accuracy_report is not None:
        summary["accuracy"] = accuracy_report
    title = f"{plan.name}: {len(bodies)} bod{'y' if len(bodies) == 1 else 'ies'}, {modes} modes, dt = {plan.dt:g} s"
    return _finish(out, plan, summary, probes.series, comm, title, pictures)


def _body_summary(plan: RunPlan, b: BodyRun, timer: Timer, steps_done: int, eta: np.ndarray, t: float) -> dict:
    bplan, red = b.plan, b.reduced
    entry = {
        "modes": red.n_modes,
        "correction_modes": red.n_corrections,
        "frequencies_hz": red.frequencies_hz.tolist(),
        "mass_kg": red.mass,
        "mesh": str(msh_path(bplan.geometry, bplan.mesh)),
        "parent": "ground" if bplan.parent < 0 else plan.bodies[bplan.parent].name,
        "joint": "prescribed" if bplan.motion is not None else "free",
        "axis": bplan.joint_axis.tolist(),
        "dofs": b.fe.V.dofmap.index_map.size_global * b.fe.V.dofmap.index_map_bs,
    }
    dynamic, creep = b.dynamic, b.creep
    if b.material_body is not None:
        entry.update(b.material_body.summary(red, eta, t, b.fe.dim))
    if dynamic is not None:
        entry["dynamic_creep"] = {
            "p_max_start": dynamic.p_max_start,
            "p_max_end": dynamic.p_max,
            "p_max_growth": dynamic.p_max - dynamic.p_max_start,
            "creep_time_start_s": dynamic.start,
            "law": type(bplan.creep_law).__name__,
            "k": bplan.creep_k,
            "microseconds_per_step": 1e6 * timer.seconds.get("dynamic creep", 0.0) / max(steps_done, 1),
        }
    if plan.creep_phase is not None and creep is not None:
        entry["creep_phase"] = {
            "duration_s": plan.creep_phase.duration,
            "pose_rad": plan.creep_phase.pose,
            "steps": creep.steps,
            "rejected_steps": creep.rejected,
            "final": dict(zip(creep.history.columns, creep.history.data[-1, 1:].tolist())),
            "law": type(bplan.creep_law).__name__,
            "k": bplan.creep_k,
        }
        if creep.damage is not None:
            entry["damage"] = creep.damage.summary()
    return entry


#: What a time step may raise when the numerics fail (the run then ends with status "failed").
STEP_FAILURES = (RuntimeError, ArithmeticError, ValueError, np.linalg.LinAlgError)
#: On several ranks, how many steps at most between agreements on whether to stop. Each is an
#: allreduce that makes the ranks wait for each other: on oversubscribed cores, one per step
#: doubled the cost of a step of the default scene on 2 ranks.
AGREE_EVERY = 200


def _time_loop(
    plan, integrator, system, state, record, write, timer, progress, comm, advance=None, check=None, checkpoints=None
):
    """Integrate to t_end, recording every step and writing every output.every steps; a
    failure (on any rank) or an interruption (SIGINT, SIGTERM) stops the loop between steps
    on every rank (io.interrupt.requested) and is returned as the exception (the last good
    state is kept). ``advance(state)`` updates what follows each accepted step (dynamic
    creep) before the step counts; ``check()`` judges each recorded step (None, or the
    coupling.plausibility.Implausible that stops the loop there, as a failure does).
    ``checkpoints`` (coupling.checkpoint) are written after the steps they choose; a resumed
    run starts after their step (``state`` is its)."""
    n_steps = round(plan.t_end / plan.dt)
    start = 0 if checkpoints is None else checkpoints.step
    steps_done, error = start, None
    bar = Progress(plan.name, plan.t_end, progress and comm.rank == 0)
    try:
        verdict = None  # a resumed run's checks replayed the rows before its checkpoint
        if not start:  # a resumed run recorded and wrote its start before the checkpoint
            record(state)
            verdict = check() if check else None
            if write:
                write(state)
        with timer.phase("time stepping"), interrupt.deferred():
            for i in range(start + 1, n_steps + 1):
                failure = verdict
                try:
                    new = integrator.step(system, state) if failure is None else None
                except STEP_FAILURES as err:
                    failure = err
                # Every rank stops at its next agreement if any rank failed or was signalled; one
                # comes before each collective (the output, dynamic creep's update, the loop's end).
                output = write is not None and i % plan.output_every == 0
                if (
                    failure is not None
                    or comm.size == 1
                    or advance is not None
                    or output
                    or i % AGREE_EVERY == 0
                    or i == n_steps
                ):
                    stop = interrupt.requested(comm, failure)
                    if stop is not None:
                        raise stop
                if advance is not None:
                    advance(new)
                state, steps_done = new, i
                record(state)
                verdict = check() if check else None
                if output:
                    with timer.phase("output"):
                        write(state)
                if checkpoints is not None:
                    checkpoints.after_step(i, state)
                bar.update(state.t, plan.dt, integrator.iterations)
            if check:  # the last step's verdict, agreed
                stop = interrupt.requested(comm, verdict)
                if stop is not None:
                    raise stop
    except (*STEP_FAILURES, Interrupted) as err:
        error = err
    except KeyboardInterrupt:  # SIGINT where io.interrupt.install was not called (the Python API)
        error = Interrupted(signal.SIGINT)
    finally:
        bar.close()
    return state, steps_done, error


def _summary(plan, comm, timer, t_start, state, steps_done, error, series, bodies) -> dict:
    """The summary of a finished loop; ``error``: None, or the exception that stopped it."""
    loop_seconds = timer.seconds.get("time stepping", 0.0) - timer.seconds.get("output", 0.0)
    if error is None:
        status, message = "ok", None
    elif isinstance(error, Interrupted):
        status, message = "interrupted", str(error)
    elif isinstance(error, plausibility.Implausible):
        status, message = "implausible", str(error)
    elif isinstance(error, BodyRuptured):
        status, message = "ruptured", str(error)
    else:
        status, message = "failed", f"{type(error).__name__}: {error}"
    return {
        "scene": plan.name,
        "status": status,
        "error": message,
        "t_final": state.t,
        "steps": steps_done,
        "dt": plan.dt,
        "rho_inf": plan.rho_inf,
        "initial": plan.initial,
        "mpi_ranks": comm.size,
        "dolfinx_version": DOLFINX_VERSION,
        "active_terms": plan.active_terms,
        "body_terms": plan.body_terms,
        "wall_seconds": {**timer.seconds, "total": time.perf_counter() - t_start},
        "microseconds_per_step": 1e6 * loop_seconds / max(steps_done, 1),
        "peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "bodies": bodies,
        "probes": series.extremes(),
        **({"rupture": error.report} if isinstance(error, BodyRuptured) else {}),
    }


def _finish(out: OutputFolder, plan, summary, series, comm, title, pictures=None) -> dict:
    """Write probes.csv, summary.json, the plot and the pictures (rank 0: ``pictures``, the
    renderer, draws them and the plot, from probes.csv); raise RunFailed after a failure or
    an interruption. Every rank returns once the files are written (so any rank may read them),
    or raises rank 0's error in writing them."""
    plots, pending = {}, {}
    if pictures is not None:
        names, probe_title = [b.name for b in plan.bodies], title if plan.plots else None
        pending["pictures"] = lambda: pictures.draw(out.path, names, probe_title)
    elif plan.plots:

        def plot(path):
            from flexcreep.io.plots import plot_probes  # matplotlib: on rank 0 only

            plot_probes(series, path, title)

        plots["probes.png"] = plot
        if comm.rank == 0 and not plan.xdmf:
            summary["pictures"] = {"skipped": "output.xdmf = false (the pictures are drawn from the XDMF)"}
    out.finish(summary, plots, pending)
    if summary["status"] != "ok":
        raise RunFailed(
            f"{plan.name}: {summary['error']}; outputs up to t = {summary['t_final']:g} s are in {out}",
            summary["status"],
            summary.get("rupture"),
        )
    return summary


def frequencies(plan: RunPlan, comm: MPI.Comm = MPI.COMM_WORLD, spins=()) -> dict[str, dict]:
    """Clamped-interface natural frequencies [Hz] of each body, and for each spin Ω [rad/s]
    in ``spins`` the frequencies linearised about that steady spin (growth rates of
    divergent modes apart): for a single link on its own joint (per body, with the
    centrifugal K_σ when it has geometric stiffening: SwingingLink.spinning_eigenvalues), and
    for a tree those of the whole tree spinning about its first joint (entry ``"tree"``;
    multibody.tree.spinning_eigenvalues)."""
    timer = Timer()
    result, records = {}, []
    for bplan in plan.bodies:
        body = build_body(bplan, comm, timer)
        result[bplan.name] = {"frequencies_hz": (body.omegas / (2 * np.pi)).tolist()}
        if len(spins):
            if bplan.correction_states:
                body.add_static_corrections([body.unit_load_form(s) for s in bplan.correction_states])
            states = bplan.stiffening_states
            if plan.fast_path:  # a single link spins about its own joint: its K_σ is the centrifugal state's
                states = ("omega_z2",) if bplan.geometric_stiffening else ()
            records.append(BodyRun(bplan, body, body.reduce(bplan.n_modes, states), None, None))
    if not len(spins):
        return result
    bodies = tree_bodies(plan, records, timer)
    link = SwingingLink.of_tree(bodies, np.zeros(3)) if plan.fast_path else None
    if link is not None:
        if link.n:  # a rigid body has no frequencies at any spin
            result[plan.bodies[0].name]["spin"] = [
                _spin_point(spin, link.spinning_eigenvalues(float(spin))) for spin in spins
            ]
        return result
    result["tree"] = {
        "frequencies_hz": [],
        "system": True,
        "spin": [_spin_point(spin, spinning_eigenvalues(bodies, float(spin))) for spin in spins],
    }
    return result


def _spin_point(spin: float, s: np.ndarray) -> dict:
    stable = np.abs(s.real) <= 1e-9 * np.abs(s)
    return {
        "omega_rad_s": float(spin),
        "frequencies_hz": (s.imag[stable] / (2 * np.pi)).tolist(),
        "divergence_rates": s.real[~stable].tolist(),
    }
