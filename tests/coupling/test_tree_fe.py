"""Finite-element links in a planar tree: the stiff two-link pendulum (rigid limit), rigid
bodies (modes.count = 0) alone and on a flexible parent."""

from __future__ import annotations

import numpy as np
import pytest
from bodies import make_body
from mpi4py import MPI
from references.pendulum import rigid_double_pendulum

from flexcreep.coupling.run import frequencies, run
from flexcreep.io.probes import read_csv
from flexcreep.materials.elastic import IsotropicElastic
from flexcreep.multibody.integrators import GeneralizedAlpha
from flexcreep.multibody.tree import Joint, Tree, TreeBody
from flexcreep.scene import schema
from flexcreep.scene.builder import build

RHO, L, H, TH, G = 7850.0, 1.0, 0.1, 0.01, 9.81
ALU = IsotropicElastic(E=7.0e10, nu=0.33, density=2700.0)


MASS = RHO * L * H * TH  # one link's, closed form (mass m = ρLht)


def test_stiff_two_link_pendulum_matches_the_rigid_one():
    """Two paper links (P2, 4 modes each) with E × 1000, the second hinged at the first's tip
    (tip-face mean displacement and rotation as the attachment maps): both link angles
    follow the rigid double pendulum within 1e-3 rad over 2 s."""
    stiff = IsotropicElastic(E=2.0e14, nu=0.29, density=RHO)
    bodies = []
    for _ in range(2):
        body = make_body(L, H, TH, divisions=(20, 2), degree=2, material=stiff, comm=MPI.COMM_SELF)
        bodies.append(body.reduce(4))
    first, second = bodies
    tree = Tree(
        [
            TreeBody(first, Joint()),
            TreeBody(
                second,
                Joint(),
                parent=0,
                attach=np.array([L, 0.0, 0.0]),
                attach_displacement=first.probes["tip"],
                attach_rotation=first.probes["tip_rotation"][2],
            ),
        ],
        np.array([0.0, -G]),
    )
    phi0 = (-0.3, 0.4)
    q = np.zeros(tree.n)
    q[:2] = phi0[0], phi0[1] - phi0[0]
    ga = GeneralizedAlpha(0.5, 1e-3)
    s = ga.initial_state(tree, 0.0, q, np.zeros(tree.n))
    times, angles = [0.0], [(phi0[0], phi0[1])]
    for i in range(2000):
        s = ga.step(tree, s)
        if (i + 1) % 20 == 0:
            p1 = s.q[0]
            p2 = p1 + first.probes["tip_rotation"][2] @ s.q[tree.modal_index[0]] + s.q[1]
            times.append(s.t)
            angles.append((p1, p2))
    ref1, ref2 = rigid_double_pendulum(phi0, np.array(times), L, MASS, L, H)
    angles = np.array(angles)
    error = max(np.abs(angles[:, 0] - ref1).max(), np.abs(angles[:, 1] - ref2).max())
    print(f"stiff two-link pendulum: max angle deviation from the rigid one {error:.2e} rad")
    assert error < 1e-3


def hinged_at_tip(parent, child, gravity=(0.0, -G)) -> Tree:
    """Two bodies on free hinges, the child at the parent's tip-face centre (its tip maps)."""
    return Tree(
        [
            TreeBody(parent, Joint()),
            TreeBody(
                child,
                Joint(),
                parent=0,
                attach=np.array([L, 0.0, 0.0]),
                attach_displacement=parent.probes["tip"],
                attach_rotation=parent.probes["tip_rotation"],
            ),
        ],
        np.array(gravity),
    )


def double_pendulum_angles(tree, phi0, dt, t_end=2.0, samples=100):
    """Absolute link angles of a planar two-body tree (ρ∞ = 1) at ``samples`` equal intervals."""
    q = np.zeros(tree.n)
    q[:2] = phi0[0], phi0[1] - phi0[0]
    ga = GeneralizedAlpha(1.0, dt)
    s = ga.initial_state(tree, 0.0, q, np.zeros(tree.n))
    n_steps = round(t_end / dt)
    angles = [phi0]
    for i in range(n_steps):
        s = ga.step(tree, s)
        if (i + 1) % (n_steps // samples) == 0:
            angles.append((s.q[0], s.q[0] + s.q[1]))
    return np.array(angles)


def test_rigid_box_has_the_closed_form_inertia():
    """modes.count = 0 on a 3-D box (1 m × 0.1 × 0.02, P1, 2 × 1 × 1 cells) with a 0.3 kg tip
    mass smeared over its tip face: m = ρLht + m_t, S = (ρLht L/2 + m_t L, 0, 0) and
    J = diag(m_b L²/3 + m_t L², (m_b + m_t) h²/12, (m_b + m_t) t²/12) to 1e-12 relative
    (the integrands are quadratic: exact on any mesh); no modal columns."""
    length, height, thickness, tip = 1.0, 0.1, 0.02, 0.3
    rigid = make_body(
        length, height, thickness, divisions=(2, 1, 1), degree=1, tip_mass=tip, kind="box", comm=MPI.COMM_SELF
    ).reduce(0)
    m_b = RHO * length * height * thickness
    J = np.diag([m_b * length**2 / 3 + tip * length**2, (m_b + tip) * height**2 / 12, (m_b + tip) * thickness**2 / 12])
    assert rigid.rigid and rigid.C.shape == (3, 0) and rigid.E.shape == (3, 3, 0, 0) and rigid.K.shape == (0, 0)
    assert abs(rigid.mass - (m_b + tip)) < 1e-12 * rigid.mass
    assert np.abs(rigid.S - [m_b * length / 2 + tip * length, 0.0, 0.0]).max() < 1e-12 * rigid.S[0]
    assert np.abs(rigid.J - J).max() < 1e-12 * J[0, 0]


@pytest.mark.slow
def test_rigid_fe_bodies_are_the_rigid_double_pendulum():
    """Two modes.count = 0 links (P1, 4 × 1 cells: the mesh integrates m, S and J exactly, so
    no eigenproblem and no modal coordinate) follow the closed-form rigid double pendulum
    (DOP853, rtol 1e-10): the error is the time step's alone — second order (halving h
    divides it by 4.000 ± 0.05; measured 2.06e-5 rad at h = 1e-3 s, 5.14e-6 at 5e-4) and
    the Richardson extrapolation (4 φ_h/2 − φ_h)/3 agrees within 1e-6 rad over 2 s (5e-10)."""
    links = [
        make_body(
            L,
            H,
            TH,
            divisions=(4, 1),
            degree=1,
            material=IsotropicElastic(E=2e11, nu=0.29, density=RHO),
            comm=MPI.COMM_SELF,
        ).reduce(0)
        for _ in range(2)
    ]
    assert links[0].n_modes == 0 and links[0].probes["tip"].shape == (3, 0) and links[0].frequencies_hz.size == 0
    tree = hinged_at_tip(*links)
    assert tree.n == 2  # the two hinge angles only
    phi0 = (-0.3, 0.4)
    coarse, fine = (double_pendulum_angles(tree, phi0, dt) for dt in (1e-3, 5e-4))
    reference = np.array(rigid_double_pendulum(phi0, np.linspace(0.0, 2.0, 101), L, MASS, L, H)).T
    errors = [np.abs(a - reference).max() for a in (coarse, fine)]
    extrapolated = np.abs((4 * fine - coarse) / 3 - reference).max()
    print(
        f"rigid FE double pendulum: error {errors[0]:.3e} rad (h = 1e-3 s), {errors[1]:.3e} (5e-4), "
        f"ratio {errors[0] / errors[1]:.4f}; Richardson {extrapolated:.1e} rad"
    )
    assert abs(errors[0] / errors[1] - 4.0) < 0.05
    assert extrapolated < 1e-6


def flexible_link_with_child(child_material, child_modes, divisions=(8, 1)):
    """A free aluminium link (1 m × 50 mm × 10 mm, P2, 3 modes) carrying a 0.4 m child with a
    0.5 kg tip mass at its tip."""
    link = make_body(L, 0.05, 0.01, divisions=(10, 1), degree=2, material=ALU, comm=MPI.COMM_SELF).reduce(3)
    child = make_body(
        0.4, 0.02, 0.01, divisions=divisions, degree=2, tip_mass=0.5, material=child_material, comm=MPI.COMM_SELF
    ).reduce(child_modes)
    return link, hinged_at_tip(link, child)


@pytest.mark.slow
def test_free_flexible_link_with_a_rigid_child_conserves_energy():
    """Unactuated, undamped, ρ∞ = 1, h = 1e-3 s: the total energy of a flexible link carrying
    a rigid child (it hangs at the link's deflecting, turning tip) stays constant to 1e-5 of
    the peak kinetic energy over 3 s (measured 5.5e-6; 1.4e-6 at h = 5e-4: the trapezoidal
    rule's O(h²) energy error), while the link bends."""
    link, tree = flexible_link_with_child(ALU, 0)
    q0 = np.zeros(tree.n)
    q0[:2] = -1.0, -0.6
    ga = GeneralizedAlpha(1.0, 1e-3)
    s = ga.initial_state(tree, 0.0, q0, np.zeros(tree.n))
    e0 = tree.energy(0.0, q0, np.zeros(tree.n))
    energies, kinetic, deflection = [], [], []
    for i in range(3000):
        s = ga.step(tree, s)
        if (i + 1) % 10 == 0:
            energies.append(tree.energy(s.t, s.q, s.v))
            kinetic.append(energies[-1] - tree.energy(s.t, s.q, np.zeros(tree.n)))
            deflection.append(abs(link.probes["tip"][1] @ s.q[tree.modal_index[0]]))
    drift = np.abs(np.array(energies) - e0).max() / max(kinetic)
    print(
        f"flexible link + rigid child: peak kinetic energy {max(kinetic):.4f} J, energy drift {drift:.2e} "
        f"of it over 3 s, link tip deflection up to {max(deflection):.2e} m"
    )
    assert drift < 1e-5
    assert max(deflection) > 1e-5  # the link does bend (and its tip carries the child)


@pytest.mark.slow
def test_rigid_child_is_the_limit_of_a_stiff_flexible_one():
    """The same tree with the rigid child replaced by a flexible one 1e4× stiffer (E = 7e14 Pa,
    3 modes, first at 3.2 kHz; ρ∞ = 0.5 so that the integrator damps those unresolved modes,
    the same ρ∞ for both, h = 1e-3 s, 2 s). The stiff child's quasi-static deflection is
    a/ω₁² ≈ 50 m/s² / (2e4 rad/s)² ≈ 1e-7 m, ~3e-7 rad over its 0.4 m, so both link angles
    agree within 1e-6 rad (measured 2e-8) and the link's tip deflection within 1e-4 of its
    peak (2.3e-6)."""
    histories = []
    for material, modes in ((ALU, 0), (IsotropicElastic(E=7.0e14, nu=0.33, density=2700.0), 3)):
        link, tree = flexible_link_with_child(material, modes)
        q = np.zeros(tree.n)
        q[:2] = -1.0, -0.6
        ga = GeneralizedAlpha(0.5, 1e-3)
        s = ga.initial_state(tree, 0.0, q, np.zeros(tree.n))
        rows = []
        for i in range(2000):
            s = ga.step(tree, s)
            if (i + 1) % 10 == 0:
                eta = s.q[tree.modal_index[0]]
                slope = link.probes["tip_rotation"][2] @ eta
                rows.append([s.q[0], s.q[0] + slope + s.q[1], link.probes["tip"][1] @ eta])
        histories.append(np.array(rows))
    rigid, stiff = histories
    angle_error = np.abs(rigid[:, :2] - stiff[:, :2]).max()
    tip_error = np.abs(rigid[:, 2] - stiff[:, 2]).max() / np.abs(rigid[:, 2]).max()
    print(
        f"rigid vs 1e4× stiffer child: link angles within {angle_error:.1e} rad, link tip deflection within "
        f"{tip_error:.1e} of its peak {np.abs(rigid[:, 2]).max():.2e} m"
    )
    assert angle_error < 1e-6
    assert tip_error < 1e-4


@pytest.mark.slow
def test_rigid_double_pendulum_scene(tmp_path):
    """Scene → plan → run with two modes.count = 0 bodies: the probed angles follow the rigid
    double pendulum within 1e-4 rad over 2 s at h = 1e-3 s (the time-step error, 2.06e-5
    measured above); a rigid body has no tip-deflection columns, empty frequencies in
    summary.json and for `flexcreep modes`, and an XDMF series of its rigid motion."""
    link = {
        "name": "upper",
        "geometry": {"length": L, "height": H, "thickness": TH},
        "mesh": {"divisions": [4, 1], "order": 1},
        "modes": {"count": 0},
        "material": {"E": 2e11, "nu": 0.29, "density": RHO},
        "joint": {"angle0": -0.3},
    }
    raw = {
        "name": "rigid_pair",
        "gravity": [0.0, -G, 0.0],
        "bodies": [link, {**link, "name": "lower", "parent": "upper", "joint": {"angle0": 0.7}}],
        "simulation": {"t_end": 2.0, "dt": 1e-3, "rho_inf": 1.0},
        "output": {"xdmf": True, "plots": False, "every": 100},
    }
    plan = build(schema.validate(raw))
    summary = run(plan, tmp_path, MPI.COMM_SELF, progress=False)
    header, data = read_csv(tmp_path / "probes.csv")
    joint = ["joint_torque", "joint_Fx", "joint_Fy"]
    assert header == [
        "t",
        "upper_angle",
        *(f"upper_{c}" for c in joint),
        "lower_angle",
        *(f"lower_{c}" for c in joint),
        "energy_kinetic",
        "energy_strain",
        "energy_gravity",
        "energy_springs",
        "energy_total",
    ]
    phi1 = data[:, header.index("upper_angle")]
    phi2 = phi1 + data[:, header.index("lower_angle")]
    ref1, ref2 = rigid_double_pendulum((-0.3, 0.4), data[:, 0], L, MASS, L, H)
    error = max(np.abs(phi1 - ref1).max(), np.abs(phi2 - ref2).max())
    print(f"rigid double pendulum scene: max angle error {error:.2e} rad")
    assert error < 1e-4
    for name in ("upper", "lower"):
        assert summary["bodies"][name]["modes"] == 0 and summary["bodies"][name]["frequencies_hz"] == []
        assert (tmp_path / f"{name}.xdmf").stat().st_size > 0 and (tmp_path / f"{name}.0.h5").stat().st_size > 0
    assert all(entry["frequencies_hz"] == [] for entry in frequencies(plan, MPI.COMM_SELF, spins=[5.0]).values())
