"""Every demo scene, shortened, gives the probes stored before the one-body pipeline (issue 14).

Reference: tests/references/demo_probes/NAME.npz, written by tests/references/demo_probes.py
from the code as it was before the change (commit "Demo probe references"). Tolerance:
every stored column to 1e-10 of its peak |value| (an all-zero column to 1e-10 of the
largest peak of the same kind of quantity, so round-off noise does not fail it).
Columns renamed since are mapped by RENAMED; a column that is new is not compared.
"""

from __future__ import annotations

import numpy as np
import pytest
from references.demo_probes import STORE, demo_names, run_demo

RTOL = 1e-10
RENAMED: dict[str, dict[str, str]] = {}  # demo -> {stored column: current column}


@pytest.mark.parametrize("name", demo_names())
def test_demo_probes_equal_the_stored_references(name, tmp_path):
    """The demo's probes at the stored rows equal the stored ones (module docstring)."""
    stored = np.load(STORE / f"{name}.npz")
    columns, data = list(stored["columns"]), stored["data"]
    header, now = run_demo(name, tmp_path)
    assert now.shape[0] == data.shape[0], f"{name}: {now.shape[0]} rows, stored {data.shape[0]}"
    rename = RENAMED.get(name, {})
    peaks = np.abs(data).max(axis=0)
    for i, column in enumerate(columns):
        current = rename.get(column, column)
        assert current in header, f"{name}: stored column {column!r} is missing (now {header})"
        kind = [j for j, c in enumerate(columns) if c.rsplit("_", 1)[0] == column.rsplit("_", 1)[0]]
        scale = peaks[i] if peaks[i] > 0 else peaks[kind].max()
        error = np.abs(now[:, header.index(current)] - data[:, i]).max()
        assert error <= RTOL * scale + 1e-300, f"{name}.{column}: max deviation {error:.3e}, peak {scale:.3e}"
