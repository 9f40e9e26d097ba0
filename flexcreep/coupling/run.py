"""Run a scene's plan: build the bodies (fem), reduce them, integrate (multibody), write.

Every rank holds the same reduced arrays (the fem layer sums them over the
communicator), so the time loop runs identically on each rank; rank 0 writes the
history files and all ranks write the XDMF collectively.
"""

from __future__ import annotations

import resource
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np
from mpi4py import MPI

from flexcreep.coupling.dynamic_creep import DynamicCreep
from flexcreep.coupling.eigenstrains import Eigenstrains
from flexcreep.coupling.phases import CreepPhaseFailed, creep_increment_load, creep_phase, held_gravity_load
from flexcreep.fem._compat import DOLFINX_VERSION
from flexcreep.fem.body import BodyModel, FlexibleBody
from flexcreep.fem.mesh import LinkGeometry, MeshSpec, link_mesh, msh_path
from flexcreep.fem.quadrature import QuadratureBridge
from flexcreep.io import interrupt
from flexcreep.io.interrupt import Interrupted
from flexcreep.io.output import OutputFolder
from flexcreep.io.probes import ProbeSeries
from flexcreep.io.xdmf import BodyXDMF
from flexcreep.materials.creep import CreepLaw
from flexcreep.materials.thermal import TemperatureField
from flexcreep.multibody.integrators import GeneralizedAlpha, State
from flexcreep.multibody.loads import AppliedLoad, load_work, modal_damping, rayleigh_damping
from flexcreep.multibody.motion import PrescribedAngle
from flexcreep.multibody.system import SwingingLink
from flexcreep.multibody.tree import FreeSlide, Joint, Tree, TreeBody, spinning_eigenvalues


@dataclass
class BodyPlan:
    name: str
    geometry: LinkGeometry
    mesh: MeshSpec
    model: BodyModel
    n_modes: int
    motion: PrescribedAngle | None  # None: a free joint (see `free_joint`)
    geometric_stiffening: bool = False
    stiffening_states: tuple[str, ...] = ()  # the unit load states its scene excites
    temperature: TemperatureField | None = None
    thermal_shock: bool = False
    thermal_correction: bool = True  # add the static thermal response to the modal basis
    creep_law: CreepLaw | None = None
    creep_k: float = 1.0  # the paper's dynamic-creep coefficient
    creep_during_dynamics: bool = False  # the creep strain keeps evolving in the dynamic phase
    creep_correction: bool = True  # with dynamic creep: add the shape of the creep to come to the basis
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
    output_every: int = 10
    xdmf: bool = True
    plots: bool = True
    active_terms: dict[str, str] = field(default_factory=dict)  # term -> why it is active
    creep_phase: CreepPhasePlan | None = None
    tree: bool = False  # several bodies, free or sliding joints, other axes: the tree path


class RunFailed(RuntimeError):
    """The time loop stopped (``status``: "failed", or "interrupted" by a signal); outputs up to
    the last good step were written."""

    def __init__(self, message: str, status: str = "failed"):
        super().__init__(message)
        self.status = status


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
    with timer.phase("eigenproblem"):
        body.compute_modes(plan.n_modes)
    return body


def probe_columns(dim: int, dynamic_creep: bool = False) -> list[str]:
    tip = [f"tip_u{c}" for c in "xyz"[:dim]]
    return tip + ["joint_torque", "joint_Fx", "joint_Fy", "energy_kinetic", "energy_strain",
                  "energy_gravity", "energy_total", "joint_work"] + (["creep_p_max"] if dynamic_creep else [])


def run(plan: RunPlan, out: Path, comm: MPI.Comm = MPI.COMM_WORLD, progress: bool = True) -> dict:
    """Run the plan, write ``out``/summary.json, probes.csv, XDMF and plots; return the summary.
    The folder holds this run's files only, written as the run goes (io.output)."""
    with OutputFolder(out, comm, plan.name, [b.name for b in plan.bodies]) as folder:
        return (_run_tree if plan.tree else _run_link)(plan, folder, comm, progress, Timer(), time.perf_counter())


def _run_link(plan: RunPlan, out: OutputFolder, comm: MPI.Comm, progress: bool, timer: Timer, t_start: float) -> dict:
    """A single link on a prescribed joint, with its creep, thermal and stiffening options."""
    (bplan,) = plan.bodies
    body = build_body(bplan, comm, timer)
    material, model = bplan.model.material, body.element_model
    creep = None
    if bplan.creep_law is not None and (plan.creep_phase is not None or bplan.creep_during_dynamics):
        # without a creep phase, dynamic creep starts from the elastic state at θ(0): a phase of length 0
        phase = plan.creep_phase or CreepPhasePlan(0.0, bplan.motion.angle(0.0))
        with timer.phase("creep phase"):
            thermal = Eigenstrains(QuadratureBridge(body), material, model, bplan.temperature, bplan.thermal_shock,
                                   alpha_table=bplan.model.alpha_table)
            history = ProbeSeries if plan.creep_phase is None else partial(out.series, "creep.csv")  # flushed
            try:
                external = held_gravity_load(body, plan.gravity, phase.pose)
                creep = creep_phase(body, thermal.bridge, thermal, bplan, phase, external, progress=progress,
                                    new_series=history)
            except CreepPhaseFailed as err:
                raise RunFailed(f"{plan.name}: {err}; the creep history so far is in {out / 'creep.csv'}") from None
    with timer.phase("assembly"):
        corrections = []
        if bplan.temperature is not None and bplan.thermal_correction:
            eps_th = body.thermal_strain(bplan.temperature)
            corrections.append(body.eigenstrain_load_form(body.normal_eigenstress(eps_th)))
        if plan.creep_phase is not None and creep is not None:  # the crept shape: the basis holds the phase's end
            corrections.append(creep.statics.load_vector(thermal.eigenstress(creep.eigenstrain)))
        if creep is not None and bplan.creep_during_dynamics and bplan.creep_correction:  # the creep to come
            corrections.append(creep_increment_load(creep, thermal, plan.dt))
        corrections += [body.unit_load_form(s) for s in bplan.correction_states]
        if corrections:
            body.add_static_corrections(corrections)
        reduced = body.reduce(bplan.n_modes, bplan.stiffening_states)
        eigen = Eigenstrains(QuadratureBridge(body), material, model, bplan.temperature, bplan.thermal_shock,
                             frozen=None if creep is None else creep.eigenstrain, alpha_table=bplan.model.alpha_table)
    dynamic = None
    if creep is not None and bplan.creep_during_dynamics:
        dynamic = DynamicCreep(creep.state, eigen, creep.t_final)
    load = None
    if eigen.active:
        load = eigen.load(0.0) if eigen.steady and dynamic is None else eigen.load
    system = SwingingLink(reduced, bplan.motion, plan.gravity, load)
    integrator = GeneralizedAlpha(plan.rho_inf, plan.dt, rtol=plan.newton_rtol)
    n = reduced.n_modes
    q0 = system.initial_deflection(plan.initial, 0.0)
    state = integrator.initial_state(system, 0.0, q0, np.zeros(n))
    tip = reduced.probes["tip"][: body.dim]
    series = out.series("probes.csv", probe_columns(body.dim, dynamic is not None))
    work = 0.0
    power_prev = None

    def record(s: State):
        nonlocal work, power_prev
        d = system.diagnostics(s.t, s.q, s.v, s.qdd)
        power = d.joint_torque * bplan.motion.rate(s.t)
        if power_prev is not None:
            work += 0.5 * (power + power_prev) * plan.dt
        power_prev = power
        series.record(s.t, [*(tip @ s.q), d.joint_torque, d.joint_force[0], d.joint_force[1],
                            d.kinetic, d.strain, d.gravity, d.energy, work] + ([dynamic.p_max] if dynamic else []))

    cell_fields = (("von_mises",) + (("temperature",) if bplan.temperature is not None else ())
                   + (("creep_strain",) if creep is not None else ()))
    writer = BodyXDMF(body, out / f"{bplan.name}.xdmf", eigen.bridge, cell_fields) if plan.xdmf else None

    def write(s: State):
        fields = {"von_mises": eigen.von_mises(s.t, s.q)}
        if bplan.temperature is not None:
            fields["temperature"] = eigen.temperature_at(s.t)
        if creep is not None:
            fields["creep_strain"] = creep.state.p
        writer.write(s.t, s.q, system.frame(s.t).rotation, fields)

    def advance(s: State):
        with timer.phase("dynamic creep"):
            dynamic.advance(s.t, s.q)

    state, steps_done, error = _time_loop(plan, integrator, system, state, record, write if writer else None,
                                          timer, progress, comm, advance if dynamic else None)
    if writer:
        writer.close()  # collective: not after an error that reached only some ranks (cli aborts)
    summary = _summary(plan, comm, timer, t_start, state, steps_done, error, series, {
        bplan.name: {
            "modes": n,
            "correction_modes": reduced.n_corrections,
            "frequencies_hz": reduced.frequencies_hz.tolist(),
            "mass_kg": reduced.mass,
            "mesh": str(msh_path(bplan.geometry, bplan.mesh)),
            "dofs": body.V.dofmap.index_map.size_global * body.V.dofmap.index_map_bs,
        }
    })
    if dynamic is not None:
        summary["dynamic_creep"] = {
            "p_max_start": dynamic.p_max_start, "p_max_end": dynamic.p_max,
            "p_max_growth": dynamic.p_max - dynamic.p_max_start, "creep_time_start_s": dynamic.start,
            "law": type(bplan.creep_law).__name__, "k": bplan.creep_k,
            "microseconds_per_step": 1e6 * timer.seconds.get("dynamic creep", 0.0) / max(steps_done, 1),
        }
    if plan.creep_phase is not None and creep is not None:
        summary["creep_phase"] = {
            "duration_s": plan.creep_phase.duration, "pose_rad": plan.creep_phase.pose,
            "steps": creep.steps, "rejected_steps": creep.rejected,
            "final": dict(zip(creep.history.columns, creep.history.data[-1, 1:].tolist())),
            "law": type(bplan.creep_law).__name__, "k": bplan.creep_k,
        }
    return _finish(out, plan, summary, series, comm, f"{plan.name}: {n} modes, dt = {plan.dt:g} s")


#: What a time step may raise when the numerics fail (the run then ends with status "failed").
STEP_FAILURES = (RuntimeError, ArithmeticError, ValueError, np.linalg.LinAlgError)
#: On several ranks, how many steps at most between agreements on whether to stop. Each is an
#: allreduce that makes the ranks wait for each other: on oversubscribed cores, one per step
#: doubled the cost of a step of the default scene on 2 ranks.
AGREE_EVERY = 200


def _time_loop(plan, integrator, system, state, record, write, timer, progress, comm, advance=None):
    """Integrate to t_end, recording every step and writing every output.every steps; a
    failure (on any rank) or an interruption (SIGINT, SIGTERM) stops the loop between steps
    on every rank (io.interrupt.requested) and is returned as the exception (the last good
    state is kept). ``advance(state)`` updates what follows each accepted step (dynamic
    creep) before the step counts."""
    n_steps = int(round(plan.t_end / plan.dt))
    steps_done, error = 0, None
    report_every = max(1, n_steps // 10)
    try:
        record(state)
        if write:
            write(state)
        with timer.phase("time stepping"), interrupt.deferred():
            for i in range(1, n_steps + 1):
                failure = None
                try:
                    new = integrator.step(system, state)
                except STEP_FAILURES as err:
                    failure = err
                # Every rank stops at its next agreement if any rank failed or was signalled; one
                # comes before each collective (the output, dynamic creep's update, the loop's end).
                output = write is not None and i % plan.output_every == 0
                if (failure is not None or comm.size == 1 or advance is not None or output or i % AGREE_EVERY == 0
                        or i == n_steps):
                    stop = interrupt.requested(comm, failure)
                    if stop is not None:
                        raise stop
                if advance is not None:
                    advance(new)
                state, steps_done = new, i
                record(state)
                if output:
                    with timer.phase("output"):
                        write(state)
                if progress and comm.rank == 0 and i % report_every == 0:
                    print(f"[flexcreep] {plan.name}: t = {state.t:.4g} s ({100 * i // n_steps}%)",
                          file=sys.stderr, flush=True)
    except (*STEP_FAILURES, Interrupted) as err:
        error = err
    except KeyboardInterrupt:  # SIGINT where io.interrupt.install was not called (the Python API)
        error = Interrupted(signal.SIGINT)
    return state, steps_done, error


def _summary(plan, comm, timer, t_start, state, steps_done, error, series, bodies) -> dict:
    """The summary of a finished loop; ``error``: None, or the exception that stopped it."""
    loop_seconds = timer.seconds.get("time stepping", 0.0) - timer.seconds.get("output", 0.0)
    interrupted = isinstance(error, Interrupted)
    return {
        "scene": plan.name,
        "status": "ok" if error is None else "interrupted" if interrupted else "failed",
        "error": None if error is None else str(error) if interrupted else f"{type(error).__name__}: {error}",
        "t_final": state.t,
        "steps": steps_done,
        "dt": plan.dt,
        "rho_inf": plan.rho_inf,
        "initial": plan.initial,
        "mpi_ranks": comm.size,
        "dolfinx_version": DOLFINX_VERSION,
        "active_terms": plan.active_terms,
        "wall_seconds": {**timer.seconds, "total": time.perf_counter() - t_start},
        "microseconds_per_step": 1e6 * loop_seconds / max(steps_done, 1),
        "peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "bodies": bodies,
        "probes": series.extremes(),
    }


def _finish(out: OutputFolder, plan, summary, series, comm, title) -> dict:
    """Write probes.csv, summary.json and the plot (rank 0); raise RunFailed after a failure
    or an interruption. Every rank returns once the files are written (so any rank may read
    them), or raises rank 0's error in writing them."""
    plots = {}
    if plan.plots:
        from flexcreep.io.plots import plot_probes

        plots["probes.png"] = lambda path: plot_probes(series, path, title)
    out.finish(summary, plots)
    if summary["status"] != "ok":
        raise RunFailed(f"{plan.name}: {summary['error']}; outputs up to t = {summary['t_final']:g} s are in {out}",
                        summary["status"])
    return summary


def build_tree_bodies(plan: RunPlan, comm: MPI.Comm, timer: Timer):
    """The finite-element bodies of a tree plan, their reductions and their TreeBody records."""
    fe, reduced, tree_bodies = [], [], []
    for bplan in plan.bodies:
        body = build_body(bplan, comm, timer)
        with timer.phase("assembly"):
            corrections = [body.unit_load_form(s) for s in bplan.correction_states]
            for load in bplan.loads if bplan.load_corrections else ():
                if not isinstance(load.at, list):  # a point has no finite-element load of its own
                    forces, moments = body.region_unit_loads(load.at, load.name)
                    corrections += [*(forces if load.force is not None else []),
                                    *(moments if load.moment is not None else [])]
            if corrections:
                body.add_static_corrections(corrections)
            red = body.reduce(bplan.n_modes, bplan.stiffening_states)
            loads = [AppliedLoad(body.load_site(load.at, f"{load.name}.at"), load.force, load.moment, load.inertial,
                                 load.name) for load in bplan.loads]
        fe.append(body)
        reduced.append(red)
        joint = (Joint(prescribed=bplan.motion, axis=bplan.joint_axis) if bplan.motion is not None
                 else replace(bplan.free_joint, axis=bplan.joint_axis))
        if bplan.slide is not None:
            joint.slide, joint.slide_axis = bplan.slide, bplan.slide_axis
        damping = None
        if bplan.damping is not None:
            kind, values = bplan.damping
            damping = modal_damping(red, values) if kind == "ratio" else rayleigh_damping(red, *values)
        if bplan.parent < 0:
            tree_bodies.append(TreeBody(red, joint, damping=damping, loads=loads))
        elif bplan.attach == "tip":
            parent, geometry = reduced[bplan.parent], plan.bodies[bplan.parent].geometry
            tree_bodies.append(TreeBody(red, joint, parent=bplan.parent, attach=np.array([geometry.length, 0, 0]),
                                        attach_displacement=parent.probes["tip"],
                                        attach_rotation=parent.probes["tip_rotation"], damping=damping, loads=loads))
        else:
            with timer.phase("assembly"):
                site = fe[bplan.parent].load_site(bplan.attach, f"{bplan.name}.attach")
            tree_bodies.append(TreeBody(red, joint, parent=bplan.parent, attach=site.point,
                                        attach_displacement=site.displacement, attach_rotation=site.rotation,
                                        damping=damping, loads=loads))
    return fe, reduced, tree_bodies


def _run_tree(plan: RunPlan, out: OutputFolder, comm: MPI.Comm, progress: bool, timer: Timer, t_start: float) -> dict:
    """Several bodies, free or sliding joints or other axes: Kane's equations of the tree
    (multibody.tree)."""
    fe, reduced, tree_bodies = build_tree_bodies(plan, comm, timer)
    tree = Tree(tree_bodies, plan.gravity)
    q0, u0 = np.zeros(tree.n), np.zeros(tree.n)
    for j, i in tree.joint_index.items():
        q0[i], u0[i] = plan.bodies[j].initial_angle, plan.bodies[j].initial_rate
    for j, i in tree.slide_index.items():
        q0[i], u0[i] = plan.bodies[j].initial_slide, plan.bodies[j].initial_slide_rate
    integrator = GeneralizedAlpha(plan.rho_inf, plan.dt, rtol=plan.newton_rtol)
    state = integrator.initial_state(tree, 0.0, q0, u0)
    names = [b.name for b in plan.bodies]
    dims = [body.dim for body in fe]
    tips = [0 if red.rigid else d for red, d in zip(reduced, dims)]  # deflection columns: none if rigid
    slides = [j in tree.slide_index for j in range(len(names))]  # a free slide: its ζ is a column
    columns = [f"{n}_{c}" for n, d, tip, slide in zip(names, dims, tips, slides)
               for c in [*probe_columns(tip)[:tip], "angle", *(["slide"] if slide else []), "joint_torque",
                         *(f"joint_F{a}" for a in "xyz"[:d])]]
    energies = ("kinetic", "strain", "gravity", "springs")
    damped, loaded = sorted(tree.damping), tree.loaded  # energy dissipated, work of the applied loads
    series = out.series("probes.csv", columns + [f"energy_{e}" for e in energies] + ["energy_total"]
                        + [f"{names[j]}_energy_damping" for j in damped] + [f"{names[j]}_load_work" for j in loaded])
    work = np.zeros(len(damped) + len(loaded))
    last = []  # q, the damping forces and the load states of the last recorded step

    def accumulate(s: State, kin) -> np.ndarray:
        """Dissipated energy, ½(F_n + F_n+1)·(q_n+1 − q_n) per step (exactly what the
        trapezoidal rule, ρ∞ = 1, takes out of a linear system), and the loads' work (load_work)."""
        damping, loads = tree.damping_forces(s.v), tree.load_states(s.t, s.q, s.v, kin)
        if last:
            q, damping_before, loads_before = last
            work[: len(damped)] += [0.5 * (damping[j] + damping_before[j]) @ (s.q - q) for j in damped]
            work[len(damped):] += [load_work(loads_before[j], loads[j]) for j in loaded]
        last[:] = s.q, damping, loads
        return work

    def record(s: State):
        kin = tree.kinematics(s.t, s.q, s.v)
        reactions = tree.joint_reactions(s.t, s.q, s.v, s.qdd, kin)  # body frames, about the joints
        values = []
        for j, (red, d, tip, tree_body) in enumerate(zip(reduced, dims, tips, tree_bodies)):
            values += [*(red.probes["tip"][:tip] @ s.q[tree.modal_index[j]]), kin[j]["theta"]]
            if slides[j]:
                values.append(s.q[tree.slide_index[j]])
            force, moment = reactions[j]
            values += [tree_body.joint.axis @ moment, *force[:d]]
        energy = tree.energies(s.t, s.q, s.v, kin)
        extra = accumulate(s, kin).tolist() if work.size else []
        series.record(s.t, values + [energy[e] for e in energies] + [sum(energy.values())] + extra)

    writers = []
    if plan.xdmf:
        writers = [BodyXDMF(body, out / f"{b.name}.xdmf") for body, b in zip(fe, plan.bodies)]

    def write(s: State):
        kin = tree.kinematics(s.t, s.q, s.v)
        for j, writer in enumerate(writers):
            writer.write(s.t, s.q[tree.modal_index[j]], kin[j]["A"], origin=kin[j]["R"])

    state, steps_done, error = _time_loop(plan, integrator, tree, state, record, write if writers else None,
                                          timer, progress, comm)
    for writer in writers:
        writer.close()  # collective: not after an error that reached only some ranks (cli aborts)
    summary = _summary(plan, comm, timer, t_start, state, steps_done, error, series, {
        b.name: {"modes": red.n_modes, "correction_modes": red.n_corrections,
                 "frequencies_hz": red.frequencies_hz.tolist(), "mass_kg": red.mass,
                 "parent": "ground" if b.parent < 0 else names[b.parent],
                 "joint": "prescribed" if b.motion is not None else "free", "axis": tree_body.joint.axis.tolist(),
                 "dofs": body.V.dofmap.index_map.size_global * body.V.dofmap.index_map_bs}
        for b, red, body, tree_body in zip(plan.bodies, reduced, fe, tree_bodies)
    })
    return _finish(out, plan, summary, series, comm, f"{plan.name}: tree of {len(names)} bodies, dt = {plan.dt:g} s")


def frequencies(plan: RunPlan, comm: MPI.Comm = MPI.COMM_WORLD, spins=()) -> dict[str, dict]:
    """Clamped-interface natural frequencies [Hz] of each body, and for each spin Ω [rad/s]
    in ``spins`` the frequencies linearised about that steady spin (growth rates of
    divergent modes apart): per body on its own joint for a single link (with the
    centrifugal K_σ when it has geometric stiffening), and for a tree those of the whole
    tree spinning about its first joint (entry ``"tree"``; multibody.tree.spinning_eigenvalues)."""
    timer = Timer()
    result = {}
    if plan.tree:
        fe, _, tree_bodies = build_tree_bodies(plan, comm, timer)
        for bplan, body in zip(plan.bodies, fe):
            result[bplan.name] = {"frequencies_hz": (body.omegas / (2 * np.pi)).tolist()}
        if len(spins):
            result["tree"] = {"frequencies_hz": [], "system": True,
                              "spin": [_spin_point(spin, spinning_eigenvalues(tree_bodies, float(spin)))
                                       for spin in spins]}
        return result
    for bplan in plan.bodies:
        body = build_body(bplan, comm, timer)
        entry = {"frequencies_hz": (body.omegas / (2 * np.pi)).tolist()}
        if len(spins) and bplan.n_modes:  # a rigid body has no frequencies at any spin
            states = ("omega_z2",) if bplan.geometric_stiffening else ()
            system = SwingingLink(body.reduce(bplan.n_modes, states), bplan.motion, np.zeros(3))
            entry["spin"] = [_spin_point(spin, system.spinning_eigenvalues(float(spin))) for spin in spins]
        result[bplan.name] = entry
    return result


def _spin_point(spin: float, s: np.ndarray) -> dict:
    stable = np.abs(s.real) <= 1e-9 * np.abs(s)
    return {"omega_rad_s": float(spin), "frequencies_hz": (s.imag[stable] / (2 * np.pi)).tolist(),
            "divergence_rates": s.real[~stable].tolist()}
