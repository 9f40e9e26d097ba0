"""Each body's XDMF: per output time one grid carrying every field, for meshio and ParaView,
the same from 2 ranks as serially."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from cli_runs import serial_and_two_ranks

from flexcreep.io.pictures import read_series  # meshio's time-series reader
from flexcreep.io.probes import read_csv

ROOT = Path(__file__).parents[2]
pytestmark = pytest.mark.slow
DT, EVERY, T_END = 1e-4, 20, 0.01
# creep phase (creep_strain), a temperature field (temperature) and the dynamics (von_mises)
SCENE = [
    str(ROOT / "demos" / "paper_sim1.toml"),
    "--quiet",
    "--set",
    "creep_phase.duration=1e4",
    "--set",
    f"simulation.t_end={T_END}",
    "--set",
    f"simulation.dt={DT}",
    "--set",
    f"output.every={EVERY}",
    "--set",
    "bodies.0.temperature.kind=linear",
    "--set",
    "bodies.0.temperature.value=500",
    "--set",
    "bodies.0.temperature.gradient=[-100.0,0.0,0.0]",
    "--set",
    "bodies.0.material.alpha=1.2e-5",
]
POINT_FIELDS = {"displacement", "motion"}
CELL_FIELDS = {"von_mises", "temperature", "creep_strain"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    if shutil.which("mpirun") is None:
        pytest.skip("mpirun not installed")
    tmp = tmp_path_factory.mktemp("xdmf")
    serial_and_two_ranks(tmp, SCENE)
    return tmp


def test_meshio_reads_every_field_at_every_step(runs):
    """One grid per output time (t = k·every·dt, k = 0 … t_end/(every·dt)) with all five
    fields, finite. Independent checks of the values: the link turns about its joint at the
    origin, so |X + motion| = |X + displacement| (a rotation keeps lengths) to 1e-12 m; the
    mean displacement over the tip edge of the written vertex values (trapezoidal, three
    vertices) equals the tip probe of probes.csv (the exact mean of the P2 field over the
    tip face) to 1 % of the run's peak tip displacement: the vertices miss the P2 mid-side
    values, which here (thermal expansion, u_x quadratic across the height) shift the mean
    by up to 0.3 %; a wrong frame, sign or step would be off by the whole deflection (it
    changes by 50-100 % between outputs)."""
    points, cells, steps = read_series(runs / "serial" / "link.xdmf")
    assert cells.shape[1] == 3 and cells.min() >= 0 and cells.max() == len(points) - 1
    n_out = round(T_END / (DT * EVERY))
    np.testing.assert_allclose([t for t, _, _ in steps], DT * EVERY * np.arange(n_out + 1), atol=1e-12)
    header, probes = read_csv(runs / "serial" / "probes.csv")
    tip_columns = [header.index("link_tip_ux"), header.index("link_tip_uy")]
    peak = np.abs(probes[:, tip_columns]).max()
    tip = np.flatnonzero(np.isclose(points[:, 0], points[:, 0].max()))
    tip = tip[np.argsort(points[tip, 1])]
    assert len(tip) == 3
    for k, (t, point_data, cell_data) in enumerate(steps):
        assert set(point_data) == POINT_FIELDS and set(cell_data) == CELL_FIELDS
        for values in point_data.values():
            assert values.shape == (len(points), 3) and np.isfinite(values).all()
        for values in cell_data.values():
            assert values.shape == (len(cells),) and np.isfinite(values).all()
        X, u, motion = points, point_data["displacement"], point_data["motion"]
        np.testing.assert_allclose(np.linalg.norm(X + motion, axis=1), np.linalg.norm(X + u, axis=1), atol=1e-12)
        probe = probes[k * EVERY][tip_columns]
        assert np.isclose(probes[k * EVERY, 0], t)
        y, values = points[tip, 1], u[tip, :2]
        face_mean = (0.5 * (values[1:] + values[:-1]) * np.diff(y)[:, None]).sum(axis=0) / np.ptp(y)  # trapezoidal
        np.testing.assert_allclose(face_mean, probe, atol=1e-2 * peak)
    assert np.ptp(steps[-1][2]["temperature"]) > 50  # 500 K at the joint, 400 K at the tip
    assert steps[-1][2]["creep_strain"].max() > 0
    assert steps[-1][2]["von_mises"].max() > 0


def test_two_ranks_write_the_serial_series(runs):
    """The 2-rank file holds the serial one's points, cells and every field at every step,
    to 1e-8 of each field's peak (points matched by their coordinates, cells by their
    centroids: the global numbering follows the partition)."""
    points, cells, steps = read_series(runs / "serial" / "link.xdmf")
    points2, cells2, steps2 = read_series(runs / "mpi" / "link.xdmf")
    assert points2.shape == points.shape and cells2.shape == cells.shape and len(steps2) == len(steps)

    def order(coordinates):
        return np.lexsort(np.round(coordinates, 9).T[::-1])

    p, p2 = order(points), order(points2)
    np.testing.assert_allclose(points2[p2], points[p], atol=1e-12)
    c, c2 = order(points[cells].mean(axis=1)), order(points2[cells2].mean(axis=1))
    for (t, nodes, cell_data), (t2, nodes2, cell_data2) in zip(steps, steps2):
        assert t2 == pytest.approx(t, abs=1e-12)
        for name, values in nodes.items():
            np.testing.assert_allclose(nodes2[name][p2], values[p], atol=1e-8 * np.abs(values).max())
        for name, values in cell_data.items():
            np.testing.assert_allclose(cell_data2[name][c2], values[c], atol=1e-8 * np.abs(values).max())


PARAVIEW_SCRIPT = """
import json, sys
from paraview import servermanager, simple
reader = simple.OpenDataFile(sys.argv[1])
steps = []
for t in reader.TimestepValues:
    reader.UpdatePipeline(t)
    data = servermanager.Fetch(reader)
    arrays = {}
    for kind, attributes in (("point", data.GetPointData()), ("cell", data.GetCellData())):
        for i in range(attributes.GetNumberOfArrays()):
            array = attributes.GetArray(i)
            finite = all(abs(v) < 1e300 for j in range(array.GetNumberOfTuples()) for v in array.GetTuple(j))
            arrays[array.GetName()] = [kind, array.GetNumberOfComponents(), finite]
    steps.append({"t": t, "class": data.GetClassName(), "points": data.GetNumberOfPoints(),
                  "cells": data.GetNumberOfCells(), "arrays": arrays})
print(json.dumps(steps))
"""


@pytest.mark.skipif(shutil.which("pvpython") is None, reason="pvpython (Debian's python3-paraview) not installed")
def test_paraview_opens_one_dataset_per_step(runs, tmp_path):
    """ParaView's own reader (whichever OpenDataFile picks for .xdmf) sees one unstructured
    grid per step, not a multiblock: the meshio step count and times, the mesh's points and
    cells, and all five arrays (point vectors of 3 components, cell scalars), finite."""
    points, cells, steps = read_series(runs / "serial" / "link.xdmf")
    script = tmp_path / "read.py"
    script.write_text(PARAVIEW_SCRIPT)
    command = ["pvpython", "--force-offscreen-rendering", str(script), str(runs / "serial" / "link.xdmf")]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    seen = json.loads(result.stdout.strip().splitlines()[-1])
    assert len(seen) == len(steps)
    expected = {name: ["point", 3, True] for name in POINT_FIELDS} | {name: ["cell", 1, True] for name in CELL_FIELDS}
    for step, (t, _, _) in zip(seen, steps):
        assert step["t"] == pytest.approx(t, abs=1e-12)
        assert step["class"] == "vtkUnstructuredGrid"
        assert (step["points"], step["cells"]) == (len(points), len(cells))
        assert step["arrays"] == expected
