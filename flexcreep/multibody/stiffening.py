"""Geometric stiffening from unit inertial load states (paper Eqs. 49–51, K_G = K_σ here).

Linear modes miss the stiffening of a spinning link (Kane, Ryan & Banerjee 1987). The
stress that stiffens it is, to first order, the quasi-static stress of the rigid-body
inertia and gravity loads. Those loads are linear in a few kinematic coefficients c_j,
body force per unit mass −(B_j X + b_j) c_j, so the stress is σ = Σ_j c_j σ_j and the
geometric stiffness K_σ = Σ_j c_j K_σj, where σ_j is the static stress of the clamped link
under unit state j and K_σj[k,l] = ∫ σ_j : (∇φ_kᵀ ∇φ_l) dV. The fem layer computes the
K_σj once; the time loop only scales and adds them.
"""

from __future__ import annotations

import numpy as np

_Z = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # ẑ × (·)

#: name -> (B, b): unit body force per unit mass is −(B X + b).
UNIT_LOADS: dict[str, tuple[np.ndarray, np.ndarray]] = {
    "alpha_z": (_Z, np.zeros(3)),  # angular acceleration about z, coefficient θ̈
    "omega_z2": (_Z @ _Z, np.zeros(3)),  # centripetal, coefficient θ̇²
    "a_x": (np.zeros((3, 3)), np.array([1.0, 0.0, 0.0])),  # frame acceleration − gravity,
    "a_y": (np.zeros((3, 3)), np.array([0.0, 1.0, 0.0])),  # body components
    "a_z": (np.zeros((3, 3)), np.array([0.0, 0.0, 1.0])),
}


def revolute_z_states(spins: bool, accelerates: bool, gravity_body_components: list[int]) -> list[str]:
    """The unit states a body on a z-revolute joint needs: only what its scene excites."""
    states = []
    if accelerates:
        states.append("alpha_z")
    if spins:
        states.append("omega_z2")
    states += ["a_" + "xyz"[a] for a in gravity_body_components]
    return states
