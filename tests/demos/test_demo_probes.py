"""Every demo scene, shortened, gives the probes stored before the one-body pipeline (issue 14).

Reference: tests/references/demo_probes/NAME.npz, written by tests/references/demo_probes.py
from the code as it was before the change (commit ea5853a, Newton to rtol 1e-12; a demo added
since, hot_plastic_arm, from the commit that added it).
Tolerance: every stored column to 1e-10 of its peak |value|; a vector component below 1e-2
of its vector's peak (the axial tip displacement of a bending link, eigenvector round-off of
its transverse modes: 6e-8 of the vector in spin_up) to 1e-12 of the vector's peak
(column_scales). The stiffness's factorisation (LU, then MUMPS LDLᵀ) changes that round-off
by 1.6e-13 of the vector's peak and the main columns by 2e-12 of theirs. The
references were computed with dolfinx 0.5.2 (Debian 12); on another stack (Debian 13's
0.9) every column is held to the cross-version tolerance of tests/project/test_cross_version.py,
1e-8 of the peak of its vector.
Columns renamed since are mapped by RENAMED; a column that is new is not compared.
"""

from __future__ import annotations

import numpy as np
import pytest
from references.demo_probes import STORE, column_scales, demo_names, run_demo

from flexcreep.fem._compat import DOLFINX_VERSION

SAME_STACK = DOLFINX_VERSION.startswith("0.5.")  # the references' own
RTOL = 1e-10 if SAME_STACK else 1e-8
# The single-link demos' columns took the tree's names, prefixed by the body (issue 14).
_LINK = {
    c: f"link_{c}" for c in ("tip_ux", "tip_uy", "joint_torque", "joint_Fx", "joint_Fy", "joint_work", "creep_p_max")
}
_BEAM = {c: f"beam_{c}" for c in _LINK}
RENAMED: dict[str, dict[str, str]] = {  # demo -> {stored column: current column}
    **{
        name: _LINK
        for name in (
            "creep_sag",
            "hot_arm",
            "paper_arm",
            "paper_arm_p1mesh",
            "paper_arm_static",
            "paper_sim1",
            "paper_sim2",
            "paper_sim2_calibrated",
        )
    },
    "spin_up": _BEAM,
    "spin_up_linear": _BEAM,
}


@pytest.mark.parametrize("name", demo_names())
def test_demo_probes_equal_the_stored_references(name, tmp_path):
    """The demo's probes at the stored rows equal the stored ones (module docstring)."""
    stored = np.load(STORE / f"{name}.npz")
    columns, data = list(stored["columns"]), stored["data"]
    header, now = run_demo(name, tmp_path)
    assert now.shape[0] == data.shape[0], f"{name}: {now.shape[0]} rows, stored {data.shape[0]}"
    rename = RENAMED.get(name, {})
    scales = column_scales(columns, data, floor=1e-2 if SAME_STACK else 1.0)
    for i, column in enumerate(columns):
        current = rename.get(column, column)
        assert current in header, f"{name}: stored column {column!r} is missing (now {header})"
        scale = scales[i]
        error = np.abs(now[:, header.index(current)] - data[:, i]).max()
        assert error <= RTOL * scale + 1e-300, f"{name}.{column}: max deviation {error:.3e}, peak {scale:.3e}"
