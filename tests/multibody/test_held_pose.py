"""The statics of a tree held at its initial pose (multibody.held_pose), mesh-free."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_floating_frame import point_mass_body

from flexcreep.multibody.held_pose import held_pose
from flexcreep.multibody.motion import PrescribedAngle
from flexcreep.multibody.reduced_body import ReducedBody
from flexcreep.multibody.tree import FreeSlide, Joint, TreeBody

GRAVITY = np.array([0.4, -9.81, 1.3])


def cloud(masses, points, n_modes=0) -> ReducedBody:
    """Point masses at ``points`` (body frame), with ``n_modes`` arbitrary modes (which an
    undeformed pose must not feel)."""
    m, P = np.asarray(masses, dtype=float), np.asarray(points, dtype=float)
    Phi = np.random.default_rng(3).normal(size=(len(m), 3, n_modes))
    return point_mass_body(m, P, Phi, np.diag(np.arange(1.0, n_modes + 1) * 50.0), "cloud")


def test_tip_loads_of_a_spatial_chain_match_the_direct_statics():
    """Three bodies in a chain at various angles, about z, y and an inclined axis, with a
    prescribed slide on the first (ζ(0) = 0.1 m, moving: its rate and the drive's must not
    enter) and a free slide on the third, each body a cloud of point masses (the middle one
    with modes): the load each body's children put on it (force, and moment about its
    attachment point, body frame) and each joint's reaction equal the direct sums over the
    point masses, Σ m g and Σ (r − P) × m g, with positions composed independently by
    scipy rotations. Tolerance 1e-12 of the load scale."""
    L = (1.0, 0.7, 0.4)
    masses = ([2.0, 1.5], [0.8, 0.6, 0.3], [3.0, 0.5])
    points = (
        [[0.3, 0.05, 0.0], [0.9, -0.02, 0.01]],
        [[0.2, 0.0, 0.03], [0.5, 0.01, -0.02], [0.7, 0.0, 0.0]],
        [[0.4, 0.0, 0.0], [0.1, 0.05, -0.1]],
    )
    axes = (np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0]), np.array([1.0, 1.0, 0.5]) / 1.5)
    slide_axes = (np.array([1.0, 0.0, 0.0]), None, np.array([0.0, 0.6, 0.8]))
    angles = (0.4, -0.7, 1.1)
    zeta = (0.1, 0.0, 0.05)
    drive = PrescribedAngle.from_scene(angle="0.4 + 2*t + 3*t**2")
    slide = PrescribedAngle.from_scene(angle="0.1 + 0.5*t")
    joints = [
        Joint(prescribed=drive, axis=axes[0], slide=slide, slide_axis=slide_axes[0]),
        Joint(axis=axes[1], stiffness=40.0, rest=0.3),  # the hold carries the spring's torque
        Joint(axis=axes[2], slide=FreeSlide(stiffness=5.0), slide_axis=slide_axes[2]),
    ]
    bodies = []
    for j in range(3):
        body = cloud(masses[j], points[j], n_modes=2 if j == 1 else 0)
        if j == 0:
            bodies.append(TreeBody(body, joints[0]))
        else:
            n_p = bodies[j - 1].body.n_modes
            bodies.append(
                TreeBody(
                    body,
                    joints[j],
                    parent=j - 1,
                    attach=np.array([L[j - 1], 0.0, 0.0]),
                    attach_displacement=np.ones((3, n_p)),
                    attach_rotation=np.ones((3, n_p)),
                )
            )
    pose = held_pose(bodies, GRAVITY, initial_angles=[9.0, angles[1], angles[2]], initial_slides=[9.0, 0.0, zeta[2]])

    # direct statics: frames by scipy rotation vectors, joint j at the parent's X_P + ζ s
    A, R = [], []
    for j in range(3):
        turn = Rotation.from_rotvec(axes[j] * angles[j]).as_matrix()
        shift = zeta[j] * slide_axes[j] if slide_axes[j] is not None else np.zeros(3)
        if j == 0:
            A.append(turn)
            R.append(shift)
        else:
            A.append(A[j - 1] @ turn)
            R.append(R[j - 1] + A[j - 1] @ (np.array([L[j - 1], 0.0, 0.0]) + shift))
    r = [[R[j] + A[j] @ np.array(p) for p in points[j]] for j in range(3)]
    weight = [[m * GRAVITY for m in masses[j]] for j in range(3)]

    def loads(bodies_carried, about):
        force = sum(w for k in bodies_carried for w in weight[k])
        moment = sum(np.cross(x - about, w) for k in bodies_carried for x, w in zip(r[k], weight[k]))
        return force, moment

    scale = sum(map(sum, masses)) * np.linalg.norm(GRAVITY) * sum(L)
    assert pose.angle == pytest.approx(angles, abs=1e-15)
    assert pose.slide == pytest.approx(zeta, abs=1e-15)
    for j in range(3):
        assert np.abs(pose.rotation[j] - A[j]).max() < 1e-14
        assert np.abs(pose.origin[j] - R[j]).max() < 1e-14
        assert np.abs(pose.gravity[j] - A[j].T @ GRAVITY).max() < 1e-14
        tip_point = R[j] + A[j] @ np.array([L[j], 0.0, 0.0])
        force, moment = loads(range(j + 1, 3), tip_point) if j < 2 else (np.zeros(3), np.zeros(3))
        assert np.abs(pose.tip_force[j] - A[j].T @ force).max() < 1e-12 * scale
        assert np.abs(pose.tip_moment[j] - A[j].T @ moment).max() < 1e-12 * scale
        force, moment = loads(range(j, 3), R[j])  # the joint holds its subtree: reaction = −weight
        assert np.abs(pose.joint_force[j] + A[j].T @ force).max() < 1e-12 * scale
        assert np.abs(pose.joint_moment[j] + A[j].T @ moment).max() < 1e-12 * scale
    assert np.linalg.norm(pose.tip_moment[0]) > 1.0  # the loads are not trivially zero


def test_children_at_different_points_are_refused():
    """Two children of one body attached at different points: a clear ValueError."""
    parent = cloud([1.0], [[0.5, 0.0, 0.0]])
    child = cloud([1.0], [[0.2, 0.0, 0.0]])
    empty = np.zeros((3, 0))
    bodies = [
        TreeBody(parent, Joint(prescribed=PrescribedAngle.from_scene(angle="0"))),
        TreeBody(child, Joint(), 0, np.array([1.0, 0, 0]), empty, empty),
        TreeBody(child, Joint(), 0, np.array([0.5, 0, 0]), empty, empty),
    ]
    with pytest.raises(ValueError, match="different points"):
        held_pose(bodies, GRAVITY)
