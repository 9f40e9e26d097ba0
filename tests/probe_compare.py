"""Comparing two probe series (serial vs MPI, dolfinx 0.5 vs 0.9), and a plastic run serially
and on 2 ranks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from cli_runs import serial_and_two_ranks

from flexcreep.io.probes import read_csv

#: the probe columns that are terms of the energy balance besides energy_* (coupling.plausibility)
ENERGY_TERMS = ("_work", "_energy_damping")


def probe_deviation(header: list[str], a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """Per column: max |a − b| over the steps, relative to the column's peak in a. The tip
    displacement of each body (BODY_tip_u*) and its joint force (BODY_joint_F*) are vectors, so
    their components are measured against the vector's peak magnitude: the axial tip component
    of bending modes is a ~1e-9 m Poisson coupling, and the axial joint force of a cantilever
    held across gravity ~1e-14 N, both carrying the round-off of the solver, not physics. The
    energies and the work and dissipation probes are terms of one energy balance, so each is
    measured against the largest of them."""
    assert a.shape == b.shape, (a.shape, b.shape)
    peak = np.abs(a).max(axis=0)
    for vector in ("tip_u", "joint_F"):
        bodies = {name[: -len(vector) - 1] for name in header if name.endswith(f"{vector}x")}  # "BODY_"
        for body in bodies:
            columns = [i for i, name in enumerate(header) if name.startswith(f"{body}{vector}")]
            peak[columns] = np.linalg.norm(a[:, columns], axis=1).max()
    energies = [i for i, name in enumerate(header) if name.startswith("energy_") or name.endswith(ENERGY_TERMS)]
    if energies:  # terms of one energy balance [J]: measured on its scale (a creep load's work is 1e-8 J)
        peak[energies] = peak[energies].max()
    return dict(zip(header, (np.abs(a - b).max(axis=0) / np.maximum(peak, 1e-300)).tolist()))


def plastic_run_on_two_ranks_is_serial(tmp_path: Path, scene: Path, sets: list[str], also=(), body="link") -> list:
    """`flexcreep run SCENE --set SETS` of a scene with an elastic–plastic body, serially and on
    2 ranks (cli_runs.serial_and_two_ranks, into tmp_path/serial and tmp_path/mpi), asserted to
    give the same run. Reference: the serial run. Tolerance: every probe column to 1e-8 of its
    peak (probe_deviation), the same number of plastic cells of the body (> 0: it yields), its
    p_max and the summary's plasticity entries ``also`` to 1e-8 relative. Returns the two
    summaries' bodies.BODY.plasticity (serial, 2 ranks)."""
    args = [a for o in sets for a in ("--set", o)] + ["--quiet"]
    serial_and_two_ranks(tmp_path, [str(scene), *args])
    header, serial = read_csv(tmp_path / "serial" / "probes.csv")
    _, parallel = read_csv(tmp_path / "mpi" / "probes.csv")
    deviation = probe_deviation(header, serial, parallel)
    print(deviation)
    assert max(deviation.values()) < 1e-8, deviation
    zones = [
        json.loads((tmp_path / name / "summary.json").read_text())["bodies"][body]["plasticity"]
        for name in ("serial", "mpi")
    ]
    assert zones[0]["plastic_cells"] == zones[1]["plastic_cells"] > 0
    for key in ("p_max", *also):
        assert zones[1][key] == pytest.approx(zones[0][key], rel=1e-8), key
    return zones
