"""Rotating uniform Euler–Bernoulli cantilever (no hub): an independent spectral solution.

Flapwise (out of the plane of rotation) bending obeys, with ξ = x/L, the speed parameter
λ = Ω √(ρAL⁴/EI) and the frequency parameter μ = ω √(ρAL⁴/EI),

    w'''' − (λ²/2) [(1 − ξ²) w']' = μ² w,   w(0) = w'(0) = 0,  w''(1) = w'''(1) = 0,

the centrifugal tension being ρAΩ²(L² − x²)/2. In-plane (chordwise) bending adds the
spin softening −Ω² w, so μ_chord² = μ_flap² − λ² (axial extension and Coriolis coupling
neglected, as in the published tables). Solved by Chebyshev collocation (boundary rows
replace the equations at the end points), exponentially convergent in N.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg


def _chebyshev(N: int):
    """Chebyshev–Gauss–Lobatto points on [0, 1] (ascending) and the first-derivative matrix."""
    k = np.arange(N + 1)
    x = -np.cos(np.pi * k / N)  # ascending on [-1, 1]
    c = np.where((k == 0) | (k == N), 2.0, 1.0) * (-1.0) ** k
    X = np.tile(x, (N + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return (x + 1) / 2, 2.0 * D  # map to [0, 1]


def flapwise_mu(lam: float, n: int, N: int = 60) -> np.ndarray:
    """First n flapwise frequency parameters μ at speed parameter λ."""
    xi, D1 = _chebyshev(N)
    D2, D3 = D1 @ D1, D1 @ D1 @ D1
    D4 = D2 @ D2
    A = D4 - 0.5 * lam**2 * (np.diag(1 - xi**2) @ D2 - np.diag(2 * xi) @ D1)
    B = np.eye(N + 1)
    rows = {0: np.eye(N + 1)[0], 1: D1[0], N - 1: D2[N], N: D3[N]}  # w, w' at 0; w'', w''' at 1
    for r, row in rows.items():
        A[r], B[r] = row, 0.0
    values = scipy.linalg.eigvals(A, B)
    values = values[np.isfinite(values)]
    values = np.sort(values[(np.abs(values.imag) < 1e-6 * np.abs(values)) & (values.real > 0)].real)
    return np.sqrt(values[:n])


def chordwise_mu(lam: float, n: int, N: int = 60) -> np.ndarray:
    """First n in-plane frequency parameters: μ_flap² − λ² (spin softening)."""
    return np.sqrt(flapwise_mu(lam, n, N) ** 2 - lam**2)
