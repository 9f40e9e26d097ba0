"""Lagrange's equations of a rigid planar double pendulum of two uniform rectangular links
(scipy DOP853), independent of the tree code."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


def rigid_double_pendulum(phi0, t, hinge, m, length, height, g=9.81):
    """Two uniform rectangular links (mass m, first moment S = m l/2, inertia about the pivot
    I = m(l²/3 + h²/12)), the second hinged on the first's axis at distance ``hinge`` from its
    pivot, angles φ from the x axis (``phi0`` at rest at t = 0), gravity −y; Lagrange's
    equations (DOP853, rtol 1e-10). Returns φ1(t), φ2(t)."""
    S, I, a = m * length / 2, m * (length**2 / 3 + height**2 / 12), hinge

    def rhs(_, y):
        p1, p2, w1, w2 = y
        c, s = math.cos(p1 - p2), math.sin(p1 - p2)
        Mm = np.array([[I + m * a**2, a * S * c], [a * S * c, I]])
        f = np.array([-a * S * s * w2**2 - g * (S + m * a) * math.cos(p1), a * S * s * w1**2 - g * S * math.cos(p2)])
        return [w1, w2, *np.linalg.solve(Mm, f)]

    sol = solve_ivp(rhs, (0, t[-1]), [*phi0, 0.0, 0.0], t_eval=t, method="DOP853", rtol=1e-10, atol=1e-12)
    return sol.y[0], sol.y[1]
