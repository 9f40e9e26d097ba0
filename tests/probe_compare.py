"""Comparing two probe series (serial vs MPI, dolfinx 0.5 vs 0.9)."""

from __future__ import annotations

import numpy as np


def probe_deviation(header: list[str], a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """Per column: max |a − b| over the steps, relative to the column's peak in a. The tip
    displacement of each body (BODY_tip_u*) is a vector, so its components are measured against
    its peak magnitude:
    the axial tip component of bending modes is a ~1e-9 m Poisson coupling that carries
    the round-off of the solver, not physics."""
    assert a.shape == b.shape, (a.shape, b.shape)
    peak = np.abs(a).max(axis=0)
    bodies = {name[: -len("tip_ux")] for name in header if name.endswith("tip_ux")}  # "BODY_"
    for body in bodies:
        tip = [i for i, name in enumerate(header) if name.startswith(f"{body}tip_u")]
        peak[tip] = np.linalg.norm(a[:, tip], axis=1).max()
    return dict(zip(header, (np.abs(a - b).max(axis=0) / np.maximum(peak, 1e-300)).tolist()))
