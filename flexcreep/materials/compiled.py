"""Compiled point kernels (numba) of the return mappings that numpy cannot vectorise well.

``tresca_points`` is the whole Tresca return of :func:`flexcreep.materials.plasticity.tresca_return`
(its module docstring has the equations) at every point, one loop over the points: the
principal stresses and axes of the trial stress (cyclic Jacobi rotations of the symmetric
3 × 3 matrix, accurate to round-off also for close or equal principal values), the return to
the face, or to the edge where the face breaks the ordering, with its Newton on the one or
two multipliers (2 × 2 solves in closed form), the exact tangent (the principal-space
derivative plus the rotation of the axes), the stress rotated back and the plastic strain.
Batched numpy did the same at ~3 µs per point (a LAPACK eigh and small stacked products);
the kernel takes a fraction of a microsecond (benchmarks/points.py).

The kernels are cached on disk (``cache=True``), and the entry kernel has an explicit
signature, so importing this module compiles or loads it: scripts/setup.sh imports it once
after an install, and no run compiles it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import boolean, float64, int64, njit

from flexcreep._typing import BoolArray, FloatArray, IndexArray

_V, _A2, _A3 = float64[::1], float64[:, ::1], float64[:, :, ::1]  # contiguous float arrays of 1, 2, 3 dimensions
_NEWTON_RTOL = 1e-12  # of σ_y: the local residual at convergence (as materials.plasticity)
_NEWTON_MAX = 50
_JACOBI_SWEEPS = 50


@njit(cache=True)
def yield_stress(
    p: float, sigma_y0: float, isotropic: float, eps: FloatArray, sig: FloatArray, slope: FloatArray
) -> tuple[float, float]:
    """σ_y(p) and dσ_y/dp of :meth:`flexcreep.materials.plasticity.Hardening.yield_stress`:
    linear (no curve rows), or the curve (rows ``eps``, ``sig``, its slopes, 0 beyond the last row)."""
    m = eps.size
    if m == 0:
        return sigma_y0 + isotropic * p, isotropic
    if p <= eps[0]:
        R = 0.0
    elif p >= eps[m - 1]:
        R = sig[m - 1] - sig[0]
    else:
        i = 0
        while eps[i + 1] <= p:
            i += 1
        R = (sig[i + 1] - sig[i]) / (eps[i + 1] - eps[i]) * (p - eps[i]) + sig[i] - sig[0]
    j = 0  # the last row with eps <= p (searchsorted right, minus one, clipped)
    while j + 1 < m and eps[j + 1] <= p:
        j += 1
    return sigma_y0 + R, slope[j]


@njit(cache=True)
def principal(a: FloatArray, values: FloatArray, axes: FloatArray) -> None:
    """Eigenvalues of the symmetric 3 × 3 ``a`` (overwritten) in descending order, and the unit
    eigenvectors as the columns of ``axes``: cyclic Jacobi rotations until the off-diagonal
    part is zero to round-off."""
    for i in range(3):
        for j in range(3):
            axes[i, j] = 1.0 if i == j else 0.0
    for _ in range(_JACOBI_SWEEPS):
        off = a[0, 1] ** 2 + a[0, 2] ** 2 + a[1, 2] ** 2
        scale = a[0, 0] ** 2 + a[1, 1] ** 2 + a[2, 2] ** 2 + off
        if off <= 1e-36 * scale:
            break
        for p, q in ((0, 1), (0, 2), (1, 2)):
            apq = a[p, q]
            if apq == 0.0:
                continue
            theta = (a[q, q] - a[p, p]) / (2.0 * apq)
            t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
            if theta < 0.0:
                t = -t
            c = 1.0 / math.sqrt(t * t + 1.0)
            s = t * c
            a[p, p] -= t * apq
            a[q, q] += t * apq
            a[p, q] = a[q, p] = 0.0
            r = 3 - p - q
            arp, arq = a[r, p], a[r, q]
            a[r, p] = a[p, r] = c * arp - s * arq
            a[r, q] = a[q, r] = s * arp + c * arq
            for k in range(3):
                vkp, vkq = axes[k, p], axes[k, q]
                axes[k, p] = c * vkp - s * vkq
                axes[k, q] = s * vkp + c * vkq
    for i in range(3):
        values[i] = a[i, i]
    for i in range(2):  # selection sort, descending, with the columns
        k = i
        for j in range(i + 1, 3):
            if values[j] > values[k]:
                k = j
        if k != i:
            values[i], values[k] = values[k], values[i]
            for r in range(3):
                axes[r, i], axes[r, k] = axes[r, k], axes[r, i]


@njit(cache=True)
def _active_return(
    trial: FloatArray,
    p_n: float,
    G: float,
    sigma_y0: float,
    isotropic: float,
    eps: FloatArray,
    sig: FloatArray,
    slope: FloatArray,
    normals: FloatArray,
    m: int,
    values: FloatArray,
    dsigma: FloatArray,
    work: FloatArray,
) -> tuple[float, bool]:
    """Newton on the m active faces (the columns of ``normals``): the returned principal
    stresses ``values``, ∂σ/∂σ_tr in principal space ``dsigma``; returns (Δp, converged).
    ``work``: 6 × 2 scratch."""
    NtN, rhs0, x, inv = work[:2], work[2], work[3], work[4:]
    x[:] = 0.0
    for a in range(m):
        rhs0[a] = trial[0] * normals[0, a] + trial[1] * normals[1, a] + trial[2] * normals[2, a]
        for b in range(m):
            NtN[a, b] = normals[0, a] * normals[0, b] + normals[1, a] * normals[1, b] + normals[2, a] * normals[2, b]
    converged = False
    for _ in range(_NEWTON_MAX):
        sy, H = yield_stress(p_n + x[0] + x[1], sigma_y0, isotropic, eps, sig, slope)
        f0 = rhs0[0] - 2.0 * G * (NtN[0, 0] * x[0] + (NtN[0, 1] * x[1] if m == 2 else 0.0)) - sy
        f1 = rhs0[1] - 2.0 * G * (NtN[1, 0] * x[0] + NtN[1, 1] * x[1]) - sy if m == 2 else 0.0
        if abs(f0) <= _NEWTON_RTOL * max(sy, abs(rhs0[0])) and (
            m == 1 or abs(f1) <= _NEWTON_RTOL * max(sy, abs(rhs0[1]))
        ):
            converged = True
            break
        if m == 1:
            x[0] += f0 / (2.0 * G * NtN[0, 0] + H)
        else:
            a00, a01 = 2.0 * G * NtN[0, 0] + H, 2.0 * G * NtN[0, 1] + H
            a10, a11 = 2.0 * G * NtN[1, 0] + H, 2.0 * G * NtN[1, 1] + H
            det = a00 * a11 - a01 * a10
            x[0] += (a11 * f0 - a01 * f1) / det
            x[1] += (a00 * f1 - a10 * f0) / det
    H = yield_stress(p_n + x[0] + x[1], sigma_y0, isotropic, eps, sig, slope)[1]
    if m == 1:  # inv = (2G NᵀN + H 11ᵀ)⁻¹
        inv[0, 0] = 1.0 / (2.0 * G * NtN[0, 0] + H)
    else:
        a00, a01 = 2.0 * G * NtN[0, 0] + H, 2.0 * G * NtN[0, 1] + H
        a10, a11 = 2.0 * G * NtN[1, 0] + H, 2.0 * G * NtN[1, 1] + H
        det = a00 * a11 - a01 * a10
        inv[0, 0], inv[0, 1], inv[1, 0], inv[1, 1] = a11 / det, -a01 / det, -a10 / det, a00 / det
    for i in range(3):
        values[i] = trial[i] - 2.0 * G * (normals[i, 0] * x[0] + (normals[i, 1] * x[1] if m == 2 else 0.0))
        for j in range(3):
            acc = 0.0
            for a in range(m):
                for b in range(m):
                    acc += normals[i, a] * inv[a, b] * normals[j, b]
            dsigma[i, j] = (1.0 if i == j else 0.0) - 2.0 * G * acc
    return x[0] + x[1], converged


@njit(
    int64(_A2, _V, _V, _V, _V, float64, _V, _V, _V, int64[:, ::1], _A3, _A2, _V, _A2, _A3, boolean[::1]),
    cache=True,
)
def tresca_points(
    sigma_tr: FloatArray,
    p_n: FloatArray,
    G: FloatArray,
    K: FloatArray,
    sigma_y0: FloatArray,
    isotropic: float,
    eps: FloatArray,
    sig: FloatArray,
    slope: FloatArray,
    pairs: IndexArray,
    normals: FloatArray,
    stress: FloatArray,
    p: FloatArray,
    deps_p: FloatArray,
    tangent: FloatArray,
    yielding: BoolArray,
) -> int64:
    """The Tresca return at every point (module docstring) into the preallocated ``stress``,
    ``p``, ``deps_p`` (engineering shears), ``tangent`` and ``yielding``; ``pairs`` are the
    tensor indices of the layout's components, ``normals`` the face, the σ2 = σ3 edge and the
    σ1 = σ2 edge (3 × 2 each). Returns −1, or the first point whose Newton did not converge."""
    N, nc = sigma_tr.shape
    mat, axes, dsig, a = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    values, trial, back = np.empty(3), np.empty(3), np.empty(3)
    vE, v, work = np.empty((3, nc)), np.empty(nc), np.empty((6, 2))
    for n in range(N):
        g, lam = G[n], K[n] - 2.0 * G[n] / 3.0
        mat[:] = 0.0  # the components a 2-D layout leaves out are zero
        for c in range(nc):
            i, j = pairs[c, 0], pairs[c, 1]
            mat[i, j] = mat[j, i] = sigma_tr[n, c]
        principal(mat, trial, axes)
        sy = yield_stress(p_n[n], sigma_y0[n], isotropic, eps, sig, slope)[0]
        yielding[n] = trial[0] - trial[2] - sy > _NEWTON_RTOL * sy
        for i in range(3):
            values[i] = trial[i]
            for j in range(3):
                dsig[i, j] = 1.0 if i == j else 0.0
        dp = 0.0
        if yielding[n]:
            dp, ok = _active_return(
                trial, p_n[n], g, sigma_y0[n], isotropic, eps, sig, slope, normals[0], 1, values, dsig, work
            )
            ordered = values[0] >= values[1] and values[1] >= values[2]
            if ok and not ordered:
                edge = 1 if values[2] > values[1] else 2  # σ3 overtook σ2: the σ2 = σ3 edge
                dp, ok = _active_return(
                    trial, p_n[n], g, sigma_y0[n], isotropic, eps, sig, slope, normals[edge], 2, values, dsig, work
                )
            if not ok:
                return n
        p[n] = p_n[n] + dp
        # ∂σ_a/∂ε_b in principal space: dsigma (λ 11ᵀ + 2G I)
        for i in range(3):
            row = dsig[i, 0] + dsig[i, 1] + dsig[i, 2]
            for j in range(3):
                a[i, j] = lam * row + 2.0 * g * dsig[i, j]
        # back to the layout: σ = Σ σ_a e_a⊗e_a, D = Σ a_ab E_a⊗E_b + Σ_{i<j} 2 c_ij S_ij⊗S_ij
        for c in range(nc):
            k, m = pairs[c, 0], pairs[c, 1]
            for b in range(3):
                vE[b, c] = axes[k, b] * axes[m, b]
            stress[n, c] = values[0] * vE[0, c] + values[1] * vE[1, c] + values[2] * vE[2, c]
        for c in range(nc):
            for b in range(3):
                back[b] = a[b, 0] * vE[0, c] + a[b, 1] * vE[1, c] + a[b, 2] * vE[2, c]
            for d in range(nc):
                tangent[n, d, c] = vE[0, d] * back[0] + vE[1, d] * back[1] + vE[2, d] * back[2]
        top = max(abs(trial[0]), abs(trial[1]), abs(trial[2]), 1.0)
        for i, j in ((0, 1), (0, 2), (1, 2)):
            gap = trial[i] - trial[j]
            if abs(gap) <= 1e-12 * top:
                cij = a[i, i] - a[i, j]  # the limit where two trial values coincide
            else:
                cij = 2.0 * g * (values[i] - values[j]) / gap
            for c in range(nc):
                k, m = pairs[c, 0], pairs[c, 1]
                v[c] = 0.5 * (axes[k, i] * axes[m, j] + axes[m, i] * axes[k, j])
            for c in range(nc):
                for d in range(nc):
                    tangent[n, c, d] += 2.0 * cij * v[c] * v[d]
        # Δε_p = D⁻¹ (σ_tr − σ): dev/(2G) + tr/(9K) 1, engineering shears
        tr = 0.0
        for c in range(nc):
            if pairs[c, 0] == pairs[c, 1]:
                tr += sigma_tr[n, c] - stress[n, c]
        for c in range(nc):
            relaxed = sigma_tr[n, c] - stress[n, c]
            if pairs[c, 0] == pairs[c, 1]:
                deps_p[n, c] = (relaxed - tr / 3.0) / (2.0 * g) + tr / (9.0 * K[n])
            else:
                deps_p[n, c] = relaxed / g  # 2 × relaxed / (2G)
    return -1
