"""Structural damping, applied loads and off-centre attachments of finite-element tree bodies.

References: the full finite-element static solution (LU on the nodal mesh) for loads; the
damping ratio asked for against the logarithmic decrement; the energy balance (work of the
drive and the loads = change of energy + dissipated); Euler–Bernoulli's first cantilever mode
for the point maps; the rigid double pendulum for a child hinged at mid-length.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import ufl
from bodies import make_body
from dolfinx import fem, mesh
from mpi4py import MPI
from references.beams import euler_bernoulli_cantilever_roots
from references.pendulum import rigid_double_pendulum
from scipy.signal import find_peaks

from flexcreep.coupling.run import Timer, prepare_bodies, run, tree_bodies
from flexcreep.fem.body import FlexibleBody
from flexcreep.fem.mesh import LinkMesh
from flexcreep.io.probes import read_csv
from flexcreep.materials.elastic import IsotropicElastic
from flexcreep.multibody.integrators import GeneralizedAlpha
from flexcreep.multibody.loads import AppliedLoad
from flexcreep.multibody.motion import PrescribedAngle
from flexcreep.multibody.tree import Joint, Tree, TreeBody
from flexcreep.scene import schema
from flexcreep.scene.builder import build

L, H, TH = 1.0, 0.1, 0.01
TIP_FORCE = -100.0  # N, along y
ZETA = 0.05


def link_scene(
    joint: dict, loads: list[dict], t_end: float, dt: float, gravity=(0.0, 0.0, 0.0), divisions=(40, 4), modes=6
) -> dict:
    return schema.validate(
        {
            "name": "loaded_link",
            "gravity": list(gravity),
            "simulation": {"t_end": t_end, "dt": dt, "rho_inf": 1.0},
            "output": {"xdmf": False, "plots": False},
            "bodies": [
                {
                    "name": "link",
                    "geometry": {"kind": "rectangle", "length": L, "height": H, "thickness": TH},
                    "mesh": {"divisions": list(divisions)},
                    "material": {"E": 2e11, "nu": 0.29, "density": 7850.0},
                    "modes": {"count": modes},
                    "joint": joint,
                    "damping": {"ratio": [ZETA]},
                    "loads": loads,
                }
            ],
        }
    )


def probes(scene: dict, out) -> dict[str, np.ndarray]:
    run(build(scene), out, progress=False)
    header, data = read_csv(out / "probes.csv")
    return {name: data[:, i] for i, name in enumerate(header)}


def full_fe_tip(body: FlexibleBody, load_form) -> np.ndarray:
    return body.tip_average(body.solve_static(load_form))


@pytest.fixture(scope="module")
def step_response(tmp_path_factory):
    """A locked steel link (40 × 4 P2, 6 modes, ζ = 5 %) under a tip force stepped on at t = 0,
    no gravity, 0.5 s (40 periods of the first mode) at dt = 1.25e-4 s."""
    scene = link_scene({"angle": "0"}, [{"at": "tip", "force": [0.0, TIP_FORCE, 0.0]}], 0.5, 1.25e-4)
    return probes(scene, tmp_path_factory.mktemp("step"))


@pytest.mark.slow
def test_static_tip_force_gives_the_full_fe_deflection(step_response):
    """The damped step response settles at the full-FE static deflection of the same mesh
    under the uniform tip-face traction F/A (≤ 0.5 %; measured 0.05 %)."""
    body = make_body(L, H, TH, divisions=(40, 4), comm=MPI.COMM_WORLD)
    v = ufl.TestFunction(body.V)
    traction = fem.Constant(body.mesh, np.array([0.0, TIP_FORCE / (body.tip_area * TH)]))
    reference = full_fe_tip(body, TH * ufl.inner(traction, v) * body.ds_tip)[1]
    final = step_response["link_tip_uy"][-1]
    print(f"tip force: settled {final:.6e} m, full FE {reference:.6e} m")
    assert abs(final / reference - 1) < 5e-3


@pytest.mark.slow
def test_damped_vibration_decays_at_the_given_ratio(step_response):
    """Logarithmic decrement of the oscillation about the settled deflection, peaks 2 to 8:
    ζ = δ/√(4π² + δ²) is the asked 5 % within 1 % (measured 0.2 %)."""
    y = step_response["link_tip_uy"] - step_response["link_tip_uy"][-1]
    peaks, _ = find_peaks(np.abs(y))
    amplitudes = np.abs(y[peaks[2:16]])  # maxima and minima, half a period apart
    delta = 2.0 * np.mean(np.log(amplitudes[:-1] / amplitudes[1:]))
    zeta = delta / math.sqrt(4 * math.pi**2 + delta**2)
    print(f"damped vibration: ζ = {zeta:.5f} (asked {ZETA})")
    assert abs(zeta / ZETA - 1) < 1e-2


def test_energy_balance_closes_with_the_damping_and_load_probes(tmp_path):
    """A driven link (θ = 0.5 sin 8t) under gravity, ζ = 5 %, with a dead tip force, a point force
    and a follower moment: drive work ∫τ dθ (trapezoidal in θ) + load work = ΔE + dissipated,
    to 1e-6 of the energy change at dt = 1e-4 s over 0.2 s (measured 1.3e-7; 4× less per halved
    step); the dissipation is positive and grows."""
    loads = [
        {"at": "tip", "force": [0.0, "-100*sin(30*t)", 0.0], "frame": "inertial"},
        {"at": [0.5, 0.05, 0.0], "force": ["20", 0.0, 0.0], "moment": [0, 0, "30*cos(20*t)"]},
    ]
    p = probes(
        link_scene({"angle": "0.5*sin(8*t)"}, loads, 0.2, 1e-4, gravity=(0.0, -9.81, 0.0), divisions=(20, 2), modes=4),
        tmp_path,
    )
    tau, theta = p["link_joint_torque"], p["link_angle"]
    drive = np.concatenate([[0.0], np.cumsum(0.5 * (tau[1:] + tau[:-1]) * np.diff(theta))])
    E, dissipated = p["energy_total"], p["link_energy_damping"]
    scale = np.max(np.abs(E - E[0]))
    mismatch = np.max(np.abs(drive + p["link_load_work"] - (E - E[0]) - dissipated))
    print(f"energy balance: mismatch {mismatch / scale:.2e} of ΔE = {scale:.3f} J; dissipated {dissipated[-1]:.2e} J")
    assert mismatch < 1e-6 * scale
    assert dissipated[-1] > 0 and np.all(np.diff(dissipated) >= -1e-15)


def with_top_face(link: LinkMesh, tag: int = 3) -> LinkMesh:
    """The link mesh with its top face (y = h/2) tagged ``tag`` besides the joint and tip."""
    m = link.mesh
    fdim = m.topology.dim - 1
    top = mesh.locate_entities_boundary(m, fdim, lambda x: np.isclose(x[1], H / 2))
    old = link.facet_tags
    indices = np.concatenate([old.indices, top])
    values = np.concatenate([old.values, np.full(top.size, tag, dtype=old.values.dtype)])
    order = np.argsort(indices)
    return LinkMesh(m, link.cell_tags, mesh.meshtags(m, fdim, indices[order], values[order]), link.path)


def test_facet_traction_gives_the_full_fe_deflection():
    """A uniform pressure p = 2 kPa on the top face (a mesh tag 3) of the locked link, 10 modes,
    static equilibrium of the Tree (K η = Φ̄ᵀ F, F = p × face area): tip deflection within 0.5 %
    of the full-FE solution under the same traction (measured 3e-6)."""
    from flexcreep.fem.body import BodyModel
    from flexcreep.fem.mesh import LinkGeometry, MeshSpec, link_mesh

    geometry = LinkGeometry("rectangle", L, H, TH)
    link = with_top_face(link_mesh(geometry, MeshSpec(divisions=(40, 4)), MPI.COMM_WORLD))
    body = FlexibleBody(link, BodyModel(geometry, IsotropicElastic(E=2e11, nu=0.29, density=7850.0)), "link")
    reduced = body.reduce(10)
    pressure = -2000.0
    area = L * TH
    site = body.load_site(3, "top")
    np.testing.assert_allclose(site.point, [L / 2, H / 2, 0.0], atol=1e-12)
    load = AppliedLoad(site, force=lambda t: np.array([0.0, pressure * area, 0.0]))
    tree = Tree([TreeBody(reduced, Joint(prescribed=PrescribedAngle.from_scene(angle="0")), loads=[load])], np.zeros(3))
    zero = np.zeros(tree.n)
    R, _, _, K = tree.residual(0.0, zero, zero, zero)
    eta = np.linalg.solve(K, -R)
    ours = reduced.probes["tip"] @ eta
    v = ufl.TestFunction(body.V)
    ds_top = ufl.Measure("ds", domain=body.mesh, subdomain_data=link.facet_tags)(3)
    reference = full_fe_tip(body, TH * pressure * v[1] * ds_top)
    print(f"top-face traction: tip {ours[1]:.6e} m, full FE {reference[1]:.6e} m")
    assert abs(ours[1] / reference[1] - 1) < 5e-3


def test_body_force_gives_the_full_fe_deflection():
    """A uniform body force (resultant 500 N along −y, `at = "body"`) on the locked link, 10 modes:
    the Tree's static tip deflection within 0.5 % of the full-FE solution under b = F/V
    (measured 6e-6)."""
    body = make_body(L, H, TH, divisions=(40, 4), comm=MPI.COMM_WORLD)
    reduced = body.reduce(10)
    force = np.array([0.0, -500.0, 0.0])
    load = AppliedLoad(body.load_site("body", "body force"), force=lambda t: force)
    tree = Tree([TreeBody(reduced, Joint(prescribed=PrescribedAngle.from_scene(angle="0")), loads=[load])], np.zeros(3))
    zero = np.zeros(tree.n)
    R, _, _, K = tree.residual(0.0, zero, zero, zero)
    ours = reduced.probes["tip"] @ np.linalg.solve(K, -R)
    v = ufl.TestFunction(body.V)
    b = fem.Constant(body.mesh, force[:2] / (L * H * TH))
    reference = full_fe_tip(body, TH * ufl.inner(b, v) * body.dx)
    print(f"body force: tip {ours[1]:.6e} m, full FE {reference[1]:.6e} m")
    assert abs(ours[1] / reference[1] - 1) < 5e-3


def test_point_maps_follow_the_first_cantilever_mode():
    """Φ and ½ curl Φ of the first mode at points of the axis (slender steel link, L/h = 20,
    80 × 4 P2): Φ_y(L/2)/Φ_y(L) and L Φ'(L)/Φ_y(L) of Euler–Bernoulli's first cantilever mode
    (β L = 1.8751) within 1 % (measured 0.14 % and 0.18 %: shear and the finite height)."""
    body = make_body(L, L / 20, TH, divisions=(80, 4), comm=MPI.COMM_WORLD)
    body.reduce(1)
    bl = float(euler_bernoulli_cantilever_roots(1)[0])
    sigma = (math.cosh(bl) + math.cos(bl)) / (math.sinh(bl) + math.sin(bl))

    def shape(x):
        b = bl * x / L
        return math.cosh(b) - math.cos(b) - sigma * (math.sinh(b) - math.sin(b))

    slope = bl * (math.sinh(bl) + math.sin(bl) - sigma * (math.cosh(bl) - math.cos(bl)))  # L φ'(L)
    middle, tip = body.load_site([L / 2, 0.0, 0.0], "mid"), body.load_site([L, 0.0, 0.0], "tip point")
    ratio = middle.displacement[1, 0] / tip.displacement[1, 0]
    turn = L * tip.rotation[2, 0] / tip.displacement[1, 0]
    print(
        f"first mode: Φ(L/2)/Φ(L) = {ratio:.5f} ({shape(L / 2) / shape(L):.5f}), "
        f"L Φ'(L)/Φ(L) = {turn:.5f} ({slope / shape(L):.5f})"
    )
    assert ratio == pytest.approx(shape(L / 2) / shape(L), rel=1e-2)
    assert turn == pytest.approx(slope / shape(L), rel=1e-2)


def test_child_hinged_at_mid_length_swings_like_the_rigid_pendulum():
    """Two stiff links (E × 1000, 4 modes), the second hinged at the first's point (L/2, 0, 0)
    (its point maps as the attachment): both angles follow the rigid double pendulum with the
    hinge at L/2 within 1e-3 rad over 1.5 s (measured 2e-5)."""
    stiff = IsotropicElastic(E=2.0e14, nu=0.29, density=7850.0)
    parent_fe = make_body(L, H, TH, divisions=(20, 2), material=stiff, comm=MPI.COMM_SELF)
    parent = parent_fe.reduce(4)
    child = make_body(L, H, TH, divisions=(20, 2), material=stiff, comm=MPI.COMM_SELF).reduce(4)
    site = parent_fe.load_site([L / 2, 0.0, 0.0], "attach")
    tree = Tree(
        [
            TreeBody(parent, Joint()),
            TreeBody(
                child,
                Joint(),
                parent=0,
                attach=site.point,
                attach_displacement=site.displacement,
                attach_rotation=site.rotation,
            ),
        ],
        np.array([0.0, -9.81]),
    )
    phi0 = (-0.3, 0.4)
    q = np.zeros(tree.n)
    q[:2] = phi0[0], phi0[1] - phi0[0]
    ga = GeneralizedAlpha(0.5, 1e-3)
    s = ga.initial_state(tree, 0.0, q, np.zeros(tree.n))
    times, angles = [0.0], [phi0]
    for i in range(1500):
        s = ga.step(tree, s)
        if (i + 1) % 20 == 0:
            p1 = s.q[0]
            times.append(s.t)
            angles.append((p1, p1 + site.rotation[2] @ s.q[tree.modal_index[0]] + s.q[1]))
    ref1, ref2 = rigid_double_pendulum(phi0, np.array(times), L / 2, parent.mass, L, H)
    angles = np.array(angles)
    error = max(np.abs(angles[:, 0] - ref1).max(), np.abs(angles[:, 1] - ref2).max())
    print(f"child at mid-length: max angle deviation from the rigid pendulum {error:.2e} rad")
    assert error < 1e-3


@pytest.mark.parametrize("kind,moment", [("rectangle", [0.0, 0.0, 50.0]), ("box", [20.0, 0.0, 30.0])])
def test_load_corrections_make_a_tip_moment_exact(kind, moment, tmp_path):
    """A tip moment (a uniform couple density on the tip face) on a locked link with 4 modes and
    `modes.corrections = ["loads"]`, built from a scene: the Tree's static tip deflection and
    tip rotation equal the full-FE solution under ∫ (m/A)·½ curl v dA to 1e-6 of their peak
    (the correction vectors span the load's response; 4 modes alone miss 0.5 % in 2-D)."""
    thickness = TH if kind == "rectangle" else 0.05
    divisions = [20, 2] if kind == "rectangle" else [12, 3, 2]
    scene = schema.validate(
        {
            "name": "moment",
            "output": {"xdmf": False, "plots": False},
            "bodies": [
                {
                    "name": "link",
                    "geometry": {"kind": kind, "length": L, "height": H, "thickness": thickness},
                    "mesh": {"divisions": divisions},
                    "material": {"E": 2e11, "nu": 0.29, "density": 7850.0},
                    "modes": {"count": 4, "corrections": ["loads"]},
                    "joint": {"angle": "0"},
                    "loads": [{"at": "tip", "moment": moment}],
                }
            ],
        }
    )
    plan = build(scene)
    timer = Timer()
    (prepared,) = prepare_bodies(plan, MPI.COMM_WORLD, timer, tmp_path, progress=False)
    body, reduced = prepared.fe, prepared.reduced
    tree = Tree(tree_bodies(plan, [prepared], timer), np.zeros(3))
    zero = np.zeros(tree.n)
    R, _, _, K = tree.residual(0.0, zero, zero, zero)
    eta = np.linalg.solve(K, -R)
    ours = np.concatenate([reduced.probes["tip"] @ eta, reduced.probes["tip_rotation"] @ eta])
    v = ufl.TestFunction(body.V)
    couple = fem.Constant(body.mesh, np.array(moment) / (body.tip_area * body.depth))
    u = body.solve_static(body.depth * ufl.inner(couple, body.small_rotation(v)) * body.ds_tip)
    turn = [body._scalar(body.small_rotation(u)[a] / body.tip_area * body.ds_tip) for a in range(3)]
    reference = np.concatenate([body.tip_average(u), turn])
    deviation = np.abs(ours - reference).max() / np.abs(reference).max()
    print(f"{kind} tip moment with load corrections: deviation {deviation:.2e} of the peak")
    assert deviation < 1e-6


def write_link_with_top_group(path, divisions=(40, 4)):
    """A .msh of the link (the generator's own geometry and groups) with its top edge (y = h/2)
    as one more physical group, tag 3 ("top"), as a user's mesh file would carry it."""
    import gmsh

    from flexcreep.fem.mesh import LinkGeometry, MeshSpec, _rectangle

    if MPI.COMM_WORLD.rank == 0:
        gmsh.initialize()
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            _rectangle(gmsh, LinkGeometry("rectangle", L, H, TH), MeshSpec(divisions=divisions))
            top = [
                tag
                for _, tag in gmsh.model.getEntities(1)
                if np.allclose(gmsh.model.getBoundingBox(1, tag)[1::3], H / 2, atol=1e-9)
            ]
            gmsh.model.addPhysicalGroup(1, top, 3)
            gmsh.model.mesh.generate(2)
            gmsh.write(str(path))
        finally:
            gmsh.finalize()
    MPI.COMM_WORLD.barrier()


@pytest.mark.slow
def test_traction_on_a_mesh_file_facet_group(tmp_path):
    """A scene whose link is a mesh file with a tag-3 top edge, loaded there (`at = 3`, 20 N
    along −y, 10 modes, locked, ζ = 5 %, 0.5 s): it settles at the full-FE deflection under the
    uniform traction on that edge (≤ 0.5 %; measured 7e-6); `at = 7`, a tag the file lacks, is refused by validation
    naming the field."""
    msh = tmp_path / "link_top.msh"
    write_link_with_top_group(msh)
    raw = {
        "name": "top",
        "simulation": {"t_end": 0.5, "dt": 1.25e-4, "rho_inf": 1.0},
        "output": {"xdmf": False, "plots": False},
        "bodies": [
            {
                "name": "link",
                "geometry": {"kind": "rectangle", "length": L, "height": H, "thickness": TH},
                "mesh": {"file": str(msh)},
                "material": {"E": 2e11, "nu": 0.29, "density": 7850.0},
                "modes": {"count": 10},
                "joint": {"angle": "0"},
                "damping": {"ratio": [ZETA]},
                "loads": [{"at": 3, "force": [0.0, -20.0, 0.0]}],
            }
        ],
    }
    p = probes(schema.validate(raw), tmp_path / "run")
    from flexcreep.coupling.run import build_body

    body = build_body(build(schema.validate(raw)).bodies[0], MPI.COMM_WORLD, Timer())
    v = ufl.TestFunction(body.V)
    reference = full_fe_tip(body, -20.0 / L * v[1] * body.facet_measure(3, "top"))[1]
    print(f"mesh-file facet group: settled {p['link_tip_uy'][-1]:.6e} m, full FE {reference:.6e} m")
    assert abs(p["link_tip_uy"][-1] / reference - 1) < 5e-3
    raw["bodies"][0]["loads"][0]["at"] = 7
    with pytest.raises(schema.SceneError, match=r"bodies\[0\].loads\[0\].at = 7: .*link_top.msh' tags no facets 7"):
        schema.validate(raw)  # refused by validation, before any finite-element work
