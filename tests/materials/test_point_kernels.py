"""The vectorised return mappings against a straightforward per-point reference.

The reference, written here point by point with 6- (or 4-) vectors and np.outer, is the
radial return of linear mixed hardening in closed form, Δp = (q_tr − σ_y(p_n)) / (3G + H_k + H)
(the yield residual is linear in Δp), σ = σ_tr − 2G Δp n, β = β_n + (2/3) H_k Δp n and
D_alg = K 1⊗1 + 2Gθ P − 2Gθ̄ N⊗N (module docstring of flexcreep.materials.plasticity).
Fast and reference agree to 1e-13 of each array's largest entry, on elastic, plastic and
zero-deviator (purely hydrostatic) points of both full layouts.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexcreep.materials import tensors
from flexcreep.materials.plasticity import Hardening, von_mises_return

E, NU, SY, H_ISO, H_KIN = 200e9, 0.3, 250e6, 2e9, 1e9
G, K = E / (2 * (1 + NU)), E / (3 * (1 - 2 * NU))


def reference_point(sigma_tr, p_n, beta_n, model):
    """One point's (stress, p, backstress, Δε_p, tangent), written out."""
    one, P = tensors.identity(model), tensors.deviatoric_projector(model)
    weight = np.where(tensors.shear_mask(model), 2.0, 1.0)  # shear entries count twice in |ξ|
    xi = sigma_tr - one * sigma_tr[:3].sum() / 3.0 - beta_n
    norm = math.sqrt(np.sum(weight * xi * xi))
    q_tr = math.sqrt(1.5) * norm
    sy = SY + H_ISO * p_n
    dp = (q_tr - sy) / (3 * G + H_KIN + H_ISO) if q_tr - sy > 1e-12 * sy else 0.0
    N = xi / norm if norm > 0 else np.zeros_like(xi)
    n_flow = math.sqrt(1.5) * N
    theta = 1 - 3 * G * dp / q_tr if dp > 0 else 1.0
    theta_bar = 1 / (1 + (H_KIN + H_ISO) / (3 * G)) - (1 - theta) if dp > 0 else 0.0
    tangent = K * np.outer(one, one) + 2 * G * theta * P - 2 * G * theta_bar * np.outer(N, N)
    return (
        sigma_tr - 2 * G * dp * n_flow,
        p_n + dp,
        beta_n + 2 / 3 * H_KIN * dp * n_flow,
        dp * weight * n_flow,
        tangent,
    )


@pytest.mark.parametrize("model", ["3d", "plane_strain"])
def test_von_mises_return_equals_the_per_point_reference(model):
    """300 random points (σ̄ from 0.2 to 2.5 σ_y0, some purely hydrostatic), 1e-13."""
    rng = np.random.default_rng(7)
    n = tensors.ncomp(model)
    trial = rng.standard_normal((300, n)) * SY * rng.uniform(0.1, 1.5, (300, 1))
    trial[:10, 3:] = 0.0
    trial[:10, :3] = rng.standard_normal((10, 1)) * SY  # zero deviator
    p_n = rng.uniform(0, 1e-2, 300)
    beta_n = tensors.deviator(0.1 * SY * rng.standard_normal((300, n)), model)
    beta_n[:10] = 0.0
    fast = von_mises_return(trial, p_n, beta_n, G, K, Hardening(SY, isotropic=H_ISO, kinematic=H_KIN), model)
    rows = [reference_point(trial[i], p_n[i], beta_n[i], model) for i in range(300)]
    reference = [np.array([r[k] for r in rows]) for k in range(5)]
    assert 50 < fast.yielding.sum() < 290
    for name, got, want in zip(
        ["stress", "p", "backstress", "plastic strain", "tangent"],
        [fast.stress, fast.p, fast.backstress, fast.plastic_strain_increment, fast.tangent],
        reference,
    ):
        assert np.abs(got - want).max() <= 1e-13 * np.abs(want).max(), name


def test_compiled_principal_axes_equal_lapack_to_round_off():
    """The Tresca kernel's principal stresses and axes (materials.compiled.principal, Jacobi
    rotations) against LAPACK's eigh (numpy): random symmetric matrices, two equal principal
    values (a rotated diag(a, a, b)), a hydrostatic state and one already diagonal. Reference:
    np.linalg.eigh; tolerance 1e-14 of the largest |entry| for the values (descending), for
    the residual |A V − V Λ| and for VᵀV − I."""
    from flexcreep.materials.compiled import principal

    rng = np.random.default_rng(7)
    R = np.linalg.qr(rng.standard_normal((3, 3)))[0]
    mats = [a + a.T for a in rng.standard_normal((20, 3, 3))]
    mats += [R @ np.diag([2.0, 2.0, -1.0]) @ R.T, 3.0 * np.eye(3), np.diag([1.0, -2.0, 5.0])]
    for A in mats:
        values, axes = np.empty(3), np.empty((3, 3))
        principal(A.copy(), values, axes)
        scale = np.abs(A).max()
        assert np.allclose(values, np.linalg.eigvalsh(A)[::-1], rtol=0.0, atol=1e-14 * scale)
        assert np.allclose(A @ axes, axes * values, rtol=0.0, atol=1e-14 * scale)
        assert np.allclose(axes.T @ axes, np.eye(3), rtol=0.0, atol=1e-14)
