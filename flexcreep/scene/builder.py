"""Turn a validated scene into a run plan, deciding which terms the scene needs."""

from __future__ import annotations

import numpy as np
import sympy

from flexcreep.coupling.plan import AccuracyPlan, BodyPlan, CreepPhasePlan, DamagePlan, LoadPlan, RunPlan, held_angle
from flexcreep.coupling.plausibility import PlausibilityLimits
from flexcreep.fem.mesh import BodyModel, LinkGeometry, MeshSpec
from flexcreep.materials.creep import law_from_fields
from flexcreep.materials.damage import KachanovRabotnov, per_mpa_hour_to_si
from flexcreep.materials.elastic import IsotropicElastic
from flexcreep.materials.orthotropic import Laminate, OrthotropicElastic
from flexcreep.multibody.motion import PrescribedAngle, time_function
from flexcreep.multibody.stiffening import revolute_z_states, tip_load_states, tree_states
from flexcreep.multibody.tree import FreeSlide, Joint
from flexcreep.scene.schema import (
    accuracy_column,
    anisotropic_material,
    damage_fields,
    elastic_law,
    initial_state,
    is_tree,
    plasticity,
    property_tables,
    temperature_field,
)


def build(scene: dict, fast_path: bool = True) -> RunPlan:
    """The run plan of a validated scene. A single driven link runs on the tree's fast path
    (multibody.system.SwingingLink) unless ``fast_path`` is False; the unit states of its
    geometric stiffness are those of the system that integrates it."""
    gravity = np.array(scene["gravity"])
    names = [b["name"] for b in scene["bodies"]]
    bodies = [_body(b, i, scene["parameters"], gravity, names) for i, b in enumerate(scene["bodies"])]
    link = fast_path and not is_tree(scene)
    for i, plan in enumerate(bodies):  # the facet groups each mesh must tag: its loads', its children's
        sites = [(load.at, f"{load.name}.at") for load in plan.loads]
        sites += [(child.attach, f"{child.name}.attach") for child in bodies if child.parent == i]
        plan.facet_groups = {at: name for at, name in sites if isinstance(at, (str, int)) and at != "body"}
    for i, (plan, b) in enumerate(zip(bodies, scene["bodies"])):
        if plan.geometric_stiffening:
            plan.stiffening_states = (
                stiffening_states(b, plan.motion, gravity) if link else tree_stiffening_states(bodies, i, gravity)
            )
    sim, out = scene["simulation"], scene["output"]
    plan = RunPlan(
        name=scene["name"],
        bodies=bodies,
        gravity=gravity,
        t_end=sim["t_end"],
        dt=sim["dt"],
        rho_inf=sim["rho_inf"],
        initial=sim["initial"],
        newton_rtol=sim["newton_rtol"],
        linear_solver=sim["linear_solver"],
        kernel=sim["kernel"],
        output_every=out["every"],
        xdmf=out["xdmf"],
        plots=out["plots"],
        checkpoint_wall=out["checkpoint_wall"],
        checkpoint_every=out["checkpoint_every"],
        settings=scene,
        active_terms=active_terms(bodies, gravity),
        creep_phase=_creep_phase(scene["creep_phase"], bodies[0]),
        fast_path=link,
        plausibility=PlausibilityLimits(**sim["plausibility"]),
        accuracy=_accuracy(scene),
    )
    plan.body_terms = body_terms(plan)
    return plan


def _creep_name(b: BodyPlan) -> str:
    """The creep law of a body as ``explain`` names it (a composite's: of its matrix)."""
    law = type(b.creep_law).__name__
    if b.creep_a66 is not None:
        law += f" of the matrix (Sun & Chen's potential, a66 = {b.creep_a66:g}; the fibres elastic)"
    return law


def _accuracy(scene: dict) -> AccuracyPlan | None:
    acc = scene["accuracy"]
    if acc["probe"] is None:
        return None
    return AccuracyPlan(accuracy_column(scene), acc["rtol"], acc["max_modes"])


def _creep_phase(c: dict, first: BodyPlan) -> CreepPhasePlan | None:
    """The creep phase, held at the first joint's pose (default: its angle at t = 0)."""
    if c["duration"] == 0:
        return None
    pose = c["pose"]
    if pose is None:
        pose = first.motion.angle(0.0) if first.motion is not None else first.initial_angle
    return CreepPhasePlan(c["duration"], pose, c["max_increment"], c["first_step"], c["max_steps"])


def _si_creep(creep: dict) -> dict:
    """The creep table with its coefficients in Pa and s (creep.units = "MPa_h": Norton's A and
    the damage B converted exactly, c · (10⁶)^-exponent / 3600)."""
    if creep["units"] == "SI":
        return creep
    out = {**creep, "damage": dict(creep["damage"])}
    if creep["law"] == "norton":
        out["A"] = per_mpa_hour_to_si(creep["A"], creep["n"])
    if creep["damage"]["B"] is not None:
        out["damage"]["B"] = per_mpa_hour_to_si(creep["damage"]["B"], creep["damage"]["chi"])
    return out


def _damage(damage: dict, index: int) -> DamagePlan | None:
    """The creep damage of a body (SI coefficients), or None."""
    if damage["B"] is None:
        return None
    law = KachanovRabotnov(**damage_fields(damage), name=f"bodies[{index}].creep.damage")
    return DamagePlan(law, damage["refresh"], damage["max_step"])


def _body(b: dict, index: int, parameters: dict, gravity: np.ndarray, names: list[str]) -> BodyPlan:
    g, m, mat, joint = b["geometry"], b["mesh"], b["material"], b["joint"]
    geometry = LinkGeometry(g["kind"], g["length"], g["height"], g["thickness"])
    temp = b["temperature"]
    temperature = temperature_field(temp, f"bodies[{index}].temperature")
    E_table, alpha_table = property_tables(mat, f"bodies[{index}]")
    law = elastic_law(b, f"bodies[{index}]")
    nodal = b["coordinates"] == "nodal"
    # a modal body with an elastic law is linearised about its undeformed state: Hooke's law
    # with the law's tangent moduli at ε = 0; a nodal one takes the law at its points
    E, nu = (mat["E"], mat["nu"]) if law is None or nodal else law.initial_moduli()
    # With an E table, material.E is only the scale D(X) = E(X)/E · material.D is measured against.
    material = anisotropic_material(b, f"bodies[{index}]") or IsotropicElastic(
        E=E if E_table is None else E_table.values[0],
        nu=nu,
        density=mat["density"],
        alpha=mat["alpha"],
        name=f"bodies[{index}].material",
    )
    divisions = tuple(m["divisions"]) if m["divisions"] is not None else None
    mesh = MeshSpec(divisions=divisions, size=m["size"], diagonal=m["diagonal"], file=m["file"])
    # E(T(X, 0)): the stiffness follows the temperature at the start of each phase (t = 0)
    modulus = None if E_table is None else (lambda X: E_table(temperature(X, 0.0)))
    model = BodyModel(
        geometry,
        material,
        degree=m["order"],
        stress_state=mat["stress_state"],
        tip_mass=b["tip_mass"],
        modulus=modulus,
        alpha_table=alpha_table,
        E_table=E_table,
        initial_state=initial_state(b["initial_state"], f"bodies[{index}].initial_state"),
    )
    free = joint["angle"] is None and joint["rate"] is None
    motion = (
        None
        if free
        else PrescribedAngle.from_scene(
            angle=joint["angle"],
            rate=joint["rate"],
            angle0=joint["angle0"],
            parameters=parameters,
            field=f"bodies[{index}].joint",
        )
    )
    stiffening = b["geometric_stiffening"]
    # a nodal body's coordinates span every static response: no corrections
    creep = _si_creep(b["creep"])
    return BodyPlan(
        b["name"],
        geometry,
        mesh,
        model,
        b["modes"]["count"],
        motion,
        stiffening,
        (),  # the unit states are chosen in build(), which sees the whole tree
        temperature=temperature,
        thermal_shock=temp["thermal_shock"],
        thermal_correction=b["modes"]["thermal_correction"] and not nodal,
        creep_law=None
        if creep["law"] == "none"
        else law_from_fields(
            creep["law"],
            creep,
            E=mat["E"],
            parameters=parameters,
            activation_energy=b["creep"]["activation_energy"],
            name=f"bodies[{index}].creep",
        ),
        creep_k=b["creep"]["k"],
        creep_a66=b["creep"]["a66"] if creep["law"] != "none" else None,
        creep_during_dynamics=b["creep"]["during_dynamics"],
        creep_correction=b["modes"]["creep_correction"] and not nodal,
        damage=_damage(creep["damage"], index),
        parent=-1 if b["parent"] == "ground" else names.index(b["parent"]),
        free_joint=_free_joint(joint, parameters, index) if free else None,
        slide=_slide(joint, parameters, index),
        slide_axis=np.array(joint["slide_axis"]) / np.linalg.norm(joint["slide_axis"]),
        joint_axis=np.array(joint["axis"], dtype=float),
        initial_angle=joint["angle0"],
        initial_rate=joint["rate0"],
        initial_slide=joint["slide0"],
        initial_slide_rate=joint["slide_rate0"],
        correction_states=correction_states(b["modes"]["corrections"], geometry.dim),
        load_corrections="loads" in b["modes"]["corrections"],
        attach=b["attach"],
        damping=_damping(b["damping"]),
        loads=[_load(load, parameters, f"bodies[{index}].loads[{k}]") for k, load in enumerate(b["loads"])],
        coordinates=b["coordinates"],
        plasticity=plasticity(b, f"bodies[{index}]"),
        elastic_law=law if nodal else None,
        linearised_law=None if nodal or law is None else law,
        plastic_corrections=0 if nodal else b["modes"]["plastic_corrections"],
        kinematics=b["kinematics"],
    )


def _damping(d: dict) -> tuple[str, list[float]] | None:
    for kind in ("ratio", "rayleigh"):
        if d[kind] is not None:
            return kind, d[kind]
    return None


def _load(load: dict, parameters: dict, field: str) -> LoadPlan:
    return LoadPlan(
        load["at"],
        _vector_function(load["force"], parameters, f"{field}.force"),
        _vector_function(load["moment"], parameters, f"{field}.moment"),
        load["frame"] == "inertial",
        field,
    )


def _vector_function(texts: list[str] | None, parameters: dict, field: str):
    """A compiled function of t returning the 3 components of an expression list (None if not given)."""
    if texts is None:
        return None
    components = [_time_function(text, parameters, f"{field}[{c}]") for c, text in enumerate(texts)]
    return lambda t: np.array([f(t) for f in components], dtype=float)


def _free_joint(joint: dict, parameters: dict, index: int) -> Joint:
    applied = _time_function(joint["torque"], parameters, f"bodies[{index}].joint.torque")
    return Joint(stiffness=joint["stiffness"], damping=joint["damping"], rest=joint["rest"], applied=applied)


def _slide(joint: dict, parameters: dict, index: int) -> PrescribedAngle | FreeSlide | None:
    """The joint's translation: prescribed ζ(t), free (spring, damper, force) or none."""
    if joint["slide_free"]:
        force = _time_function(joint["slide_force"], parameters, f"bodies[{index}].joint.slide_force")
        return FreeSlide(joint["slide_stiffness"], joint["slide_damping"], joint["slide_rest"], force)
    if joint["translation"] is None:
        return None
    return PrescribedAngle.from_scene(
        angle=joint["translation"], parameters=parameters, field=f"bodies[{index}].joint.translation"
    )


def _time_function(text: str | None, parameters: dict, field: str):
    """A compiled function of t for an expression field (None if not given)."""
    return None if text is None else time_function(text, parameters, field)


def stiffening_states(b: dict, motion: PrescribedAngle, gravity: np.ndarray) -> tuple[str, ...]:
    """Unit load states of a body's K_σ: only the loads its scene applies."""
    t = sympy.Symbol("t", real=True)
    rate = sympy.diff(motion.angle_expr, t)
    in_plane = bool(gravity[0] or gravity[1])  # rotates through the body's x and y
    components = [0, 1] if in_plane else []
    if b["geometry"]["kind"] == "box" and gravity[2]:
        components.append(2)
    return tuple(revolute_z_states(rate != 0, sympy.diff(rate, t) != 0, components))


def tree_stiffening_states(bodies: list[BodyPlan], index: int, gravity: np.ndarray) -> tuple[str, ...]:
    """Unit states of a tree body's K_G: B entries if it can rotate (any moving or free joint
    on its path to ground, or a flexible parent, whose slope turns it), b entries if its
    origin accelerates (a child or a slide) or gravity acts, tip loads if it has children.
    In a spatial tree (a joint axis off z) a 3-D body can turn, and feel gravity, about any
    axis: all nine B entries and all three gravity components."""
    plan = bodies[index]
    t = sympy.Symbol("t", real=True)
    locked_root = plan.parent < 0 and plan.motion is not None and sympy.diff(plan.motion.angle_expr, t) == 0
    spatial = plan.geometry.dim == 3 and any(abs(b.joint_axis[2]) < np.linalg.norm(b.joint_axis) for b in bodies)
    components = [0, 1] if gravity[0] or gravity[1] else []
    if plan.geometry.dim == 3 and (gravity[2] or (spatial and components)):
        components = [0, 1, 2]
    has_children = any(b.parent == index for b in bodies)
    return tuple(
        tree_states(
            plan.geometry.dim,
            not locked_root,
            plan.parent >= 0 or plan.slide is not None,
            components,
            has_children,
            plane_axes=3 if spatial else 2,
        )
    )


def correction_states(names: list[str], dim: int) -> tuple[str, ...]:
    """Unit load states whose static responses ``modes.corrections`` adds to the basis."""
    states = {
        "attachment": tip_load_states(dim),
        "gravity": ["a_" + "xyz"[c] for c in range(dim)],
        "inertial": ["omega_z2", "alpha_z"],
        "loads": [],
    }  # those of the loads' sites: load_corrections
    return tuple(s for name in names for s in states[name])


def active_terms(bodies: list[BodyPlan], gravity: np.ndarray) -> dict[str, str]:
    """The physical terms this scene exercises, each with the reason (summary.json, `explain`)."""
    terms = {"elastic stiffness K": "flexible bodies"} if any(b.n_modes for b in bodies) else {}
    rigid = [b.name for b in bodies if not b.n_modes]
    if rigid:
        terms["rigid bodies (modes.count = 0)"] = ", ".join(map(repr, rigid))
    nodal = [b.name for b in bodies if b.coordinates == "nodal"]
    if nodal:
        terms["nodal bodies (every free dof of the mesh, coordinates = 'nodal')"] = ", ".join(map(repr, nodal))
    t = sympy.Symbol("t", real=True)
    for b in bodies:
        if b.motion is None:
            rate = accel = sympy.Symbol("θ̇")  # a free joint moves as the dynamics says
            terms["free joints (Kane's equations of the tree)"] = f"{b.name!r} and any others"
        else:
            rate, accel = sympy.diff(b.motion.angle_expr, t), sympy.diff(b.motion.angle_expr, t, 2)
        if rate != 0:
            terms["rigid-flexible coupling"] = f"joint of {b.name!r} moves: θ̇ = {rate}"
            terms["centrifugal (ω̃ω̃ softening and load)"] = f"θ̇ ≠ 0 on {b.name!r}"
            terms["Coriolis (2 ω̃ Φ η̇)"] = f"θ̇ ≠ 0 on {b.name!r}"
        if accel != 0:
            terms["Euler (α̃ w)"] = f"θ̈ = {accel} on {b.name!r}"
        if b.parent >= 0:
            terms["parent deflection and slope at attachments (Eq. 66)"] = f"{b.name!r} and any others"
        if b.joint_axis[0] or b.joint_axis[1]:
            terms["spatial rotations (3-D tree kinematics)"] = f"joint axis {b.joint_axis.tolist()} of {b.name!r}"
        if b.model.tip_mass > 0:
            terms["tip mass"] = f"{b.model.tip_mass} kg on {b.name!r}"
        if b.elastic_law is not None:
            terms["nonlinear elasticity σ(ε), K_t = ∫Bᵀ D_t B dV (Eqs. 36-38)"] = (
                f"{b.elastic_law.law} law at the points of {b.name!r}"
            )
        if b.linearised_law is not None:
            E_t, nu_t = b.linearised_law.initial_moduli()
            terms["nonlinear elasticity linearised about the undeformed state (Eq. 38 at ε = 0)"] = (
                f"{b.linearised_law.law} law of the modal body {b.name!r}: Hooke's law with its tangent E_t = "
                f"{E_t:.6g} Pa, ν_t = {nu_t:.6g} (coordinates = 'nodal' takes the law at the points)"
            )
        if b.temperature is not None and (b.plasticity is not None or b.elastic_law is not None):
            terms["thermal strain at the points (σ(ε − ε_th), σ_y(T))"] = (
                f"{b.temperature.kind} temperature on {b.name!r}"
            )
        elif b.temperature is not None:
            terms["thermal load f_T (Eq. 12)"] = f"{b.temperature.kind} temperature on {b.name!r}" + (
                ", with thermal shock (Eq. 15)" if b.thermal_shock else ""
            )
        if not isinstance(b.model.material, IsotropicElastic):
            terms["anisotropic elasticity D (Eqs. 40-46)"] = f"{anisotropy(b.model.material)} on {b.name!r}"
        if b.model.initial_state is not None:
            terms["initial strain and stress ε0, σ0 (Eq. 39)"] = (
                f"{initial_state_terms(b.model.initial_state, b)} on {b.name!r}"
            )
        if b.model.modulus is not None:
            terms["temperature-dependent stiffness E(T(X))"] = f"material.E_table on {b.name!r}, " + (
                "at T(X, t) in its points" if b.plasticity is not None else "at T(X, 0)"
            )
        if b.model.alpha_table is not None:
            terms["temperature-dependent expansion ε_th = ∫α(T) dT"] = f"material.alpha_table on {b.name!r}"
        if b.creep_law is not None and b.plasticity is not None:
            terms["creep and plasticity at the points (one local solve)"] = (
                f"{type(b.creep_law).__name__} on the plastic body {b.name!r}, during the dynamics"
            )
        elif b.creep_law is not None:
            during = ", continuing during the dynamics" if b.creep_during_dynamics else ""
            terms["creep eigenstrain (Eqs. 1-8, 12)"] = (
                f"{_creep_name(b)} on {b.name!r}, dynamic-creep k = {b.creep_k}{during}"
            )
        if b.stiffening_states:
            terms["geometric stiffening K_σ"] = f"unit states {', '.join(b.stiffening_states)} on {b.name!r}"
        if b.correction_states or b.load_corrections:
            names = [*b.correction_states, *(["the applied loads' sites"] if b.load_corrections else [])]
            terms["static correction modes"] = f"unit loads {', '.join(names)} on {b.name!r}"

    per_term = {
        "structural damping C_s (Eq. 78)": {b.name: b.damping for b in bodies if b.damping},
        "applied loads (Eqs. 80-83)": {b.name: len(b.loads) for b in bodies if b.loads},
        "attachment off the tip-face centre": {b.name: b.attach for b in bodies if b.attach != "tip"},
    }
    for term, per_body in per_term.items():
        if per_body:
            terms[term] = "; ".join(f"{name!r}: {what}" for name, what in per_body.items())
    if np.any(gravity != 0):
        terms["gravity"] = f"g = {gravity.tolist()} m/s²"
    return terms


def body_terms(plan: RunPlan) -> dict[str, dict[str, str]]:
    """Per body, the terms of its equations this plan makes active, each with the reason, and
    the material terms it could have that stay off where the reason is not obvious
    (``explain``, summary.json ``body_terms``)."""
    t = sympy.Symbol("t", real=True)
    out = {}
    moving = []  # does body j's frame move (its joint or any joint above it, or a slide)?
    for j, b in enumerate(plan.bodies):
        terms = {}
        own = b.motion is None or sympy.diff(b.motion.angle_expr, t) != 0 or b.slide is not None
        moving.append(own or (b.parent >= 0 and (moving[b.parent] or plan.bodies[b.parent].n_modes > 0)))
        terms["elastic stiffness K"] = (
            f"nodal coordinates: every free displacement dof of its mesh (full inertia and stiffness; "
            f"{b.n_modes} eigenmodes for their frequencies only)"
            + (
                "; large deformation: Green–Lagrange strain, "
                + (
                    "St Venant–Kirchhoff"
                    if b.plasticity is None
                    else "its second Piola–Kirchhoff stress from the point material"
                )
                + ", K_T = K + K_L + K_σ (Eqs. 47–51)"
                if b.kinematics == "large"
                else ""
            )
            if b.coordinates == "nodal"
            else f"{b.n_modes} modal coordinates"
            if b.n_modes
            else "off: rigid (modes.count = 0)"
        )
        terms["joint"] = (
            "free: " + ("spring-damper" if b.free_joint.stiffness or b.free_joint.damping else "hinge")
            if b.motion is None
            else f"prescribed θ(t) = {b.motion.angle_expr}"
        )
        if b.parent >= 0:
            terms["attachment (Eq. 66)"] = f"moves and turns with the tip of {plan.bodies[b.parent].name!r}"
        if moving[j]:
            terms["inertia of the frame motion (centrifugal, Coriolis, Euler)"] = (
                "its joint moves" if own else "carried by a moving or flexible parent"
            )
        if np.any(plan.gravity != 0):
            terms["gravity"] = f"g = {plan.gravity.tolist()} m/s²"
        if b.model.tip_mass > 0:
            terms["tip mass"] = f"{b.model.tip_mass} kg"
        if b.temperature is not None:
            terms["thermal load f_T (Eq. 12)"] = (
                f"{b.temperature.kind} temperature"
                + (", with thermal shock (Eq. 15)" if b.thermal_shock else "")
                + ("" if b.temperature.steady else ", varying in time")
            )
            terms["thermal correction vector"] = (
                "not needed: nodal coordinates"
                if b.coordinates == "nodal"
                else "the static thermal response joins the basis"
                if b.thermal_correction
                else "off: modes.thermal_correction = false"
            )
        if not isinstance(b.model.material, IsotropicElastic):
            terms["anisotropic elasticity D (Eqs. 40-46)"] = anisotropy(b.model.material)
        if b.model.initial_state is not None:
            terms["initial strain and stress ε0, σ0 (Eq. 39)"] = initial_state_terms(b.model.initial_state, b)
        if b.model.modulus is not None:
            terms["temperature-dependent stiffness E(T(X))"] = "material.E_table, at T(X, 0)"
        if b.model.alpha_table is not None:
            terms["temperature-dependent expansion ε_th = ∫α(T) dT"] = "material.alpha_table"
        if b.creep_law is not None:
            law = _creep_name(b)
            angle = held_angle(plan, j)
            held = (
                f"at pose {angle:g} rad under its weight"
                if angle is not None
                else "in the tree held at its initial pose, under its weight and its children's"
            )
            if plan.creep_phase is not None:
                terms["creep phase (nodal, held)"] = f"{law} for {plan.creep_phase.duration:g} s {held}"
            if b.creep_during_dynamics:
                start = (
                    "from the creep phase's end"
                    if plan.creep_phase is not None
                    else f"from its elastic state held {held}"
                )
                terms["creep during the dynamics (Eqs. 1-8, 12)"] = f"{law}, k = {b.creep_k}, {start}"
                terms["creep-shape correction vector"] = (
                    "off: modes.creep_correction = false"
                    if not b.creep_correction
                    else "the creep of the next step at the held state joins the basis"
                )
        if b.plasticity is not None:
            terms["plasticity (internal force at the points)"] = plasticity_terms(b)
        if b.stiffening_states:
            terms["geometric stiffening K_σ"] = f"unit states {', '.join(b.stiffening_states)}"
        if b.correction_states:
            terms["static correction modes"] = f"unit loads {', '.join(b.correction_states)}"
        if plan.initial != "rest" and b.n_modes:
            terms["initial deflection"] = f"{plan.initial}: " + (
                "static equilibrium of the whole tree held at its initial pose"
                if plan.initial == "static_gravity"
                else "equilibrium with every load at t = 0"
            )
        out[b.name] = terms
    return out


#: per yield criterion, the modal plastic body's accuracy against the nodal body on the short
#: braked arm (README, tests/coupling/test_modal_plasticity.py): with 16 plastic corrections,
#: with the modes alone
MODAL_PLASTIC_ACCURACY = {
    "von_mises": ("within 1 % of the nodal body", "11 % off the nodal body's permanent set"),
    "tresca": (
        "plastic work within 0.2 % of the nodal body's, permanent set and peak deflection 6 % and 4 % over "
        "(bending fibres yield at a corner of Tresca's surface, where the flow direction is not unique)",
        "8 % off the nodal body's permanent set, 11 % off its plastic work",
    ),
}


def plasticity_terms(b: BodyPlan) -> str:
    """Which coordinates a plastic body yields on and why, for ``explain``."""
    criterion = b.plasticity[0]
    if b.coordinates == "nodal":
        return (
            f"{criterion}, nodal coordinates: ∫Bᵀσ dV and ∫Bᵀ D_alg B dV assembled on every free dof in each "
            "step's Newton, exact for the mesh wherever the plastic zone localises (coordinates = 'nodal')"
        )
    with_corrections, modes_alone = MODAL_PLASTIC_ACCURACY[criterion]
    corrections = (
        f"{b.plastic_corrections} plastic-strain correction vectors of the zone its lowest mode's stress "
        f"yields (modes.plastic_corrections; README, on the braked arm with 16: {with_corrections})"
        if b.plastic_corrections
        else "no plastic-strain corrections (modes.plastic_corrections = 0): the modes alone miss a plastic "
        f"hinge (README, on the braked arm: {modes_alone})"
    )
    return (
        f"{criterion}, modal coordinates (coordinates = 'modal', for speed): Φᵀ∫Bᵀσ(BΦη) dV and Φᵀ K_ep Φ at "
        f"the points in each step's Newton, on {b.n_modes} eigenmodes and up to {corrections}"
    )


def initial_state_terms(state, b: BodyPlan) -> str:
    """What an initial state does to a body (``b``: its plan), for ``explain``."""
    if b.plasticity is not None or b.elastic_law is not None:
        return "σ = σ(ε − ε0) + σ0 at the points, fully nonlinear" + (
            "; σ0 in K_σ0" + ("" if state.stress_load else " (held: its reaction f0 = ∫Bᵀσ0 dV)")
            if state.stress is not None
            else ""
        )
    parts = []
    if state.strain is not None:
        parts.append("ε0 as an eigenstrain load")
    if state.stress is not None:
        parts.append("σ0 in K_σ0" + (" and as the load −∫Bᵀσ0 dV" if state.stress_load else " (held: no load)"))
    return ", ".join(parts)


def anisotropy(material: OrthotropicElastic | Laminate) -> str:
    """What an anisotropic material is, for ``explain``."""
    if isinstance(material, OrthotropicElastic):
        return f"orthotropic ply, fibre at {material.angle:g}° from x"
    angles = "/".join(f"{p.angle:g}" for p in material.plies)
    return f"laminate [{angles}] of {len(material.plies)} plies, {material.thickness:g} m (Eq. 45)"
