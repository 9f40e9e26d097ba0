"""probes.png: every body's tip deflection, joint angle, torque and reaction, and the energies;
drawn by the pictures' renderer, or by the run where there is none."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cli_runs import flexcreep
from matplotlib import image

from flexcreep.io.pictures import PeakPictures, pyvista_missing
from flexcreep.io.plots import plot_probes, probe_figure
from flexcreep.io.probes import ProbeSeries

ROOT = Path(__file__).parents[2]


def test_probe_figure_has_a_row_per_body_with_its_columns():
    """A two-body schema (a flexible 2-D body on a driven joint, creeping; a rigid body on a
    free joint): one row per body whose panels hold exactly that body's tip, angle, torque
    and reaction columns (the rigid body's tip panel empty), and a last row with the energy
    changes (E − E(0): each curve starts at 0), the joint work and the creep strain."""
    columns = [
        "arm_tip_ux",
        "arm_tip_uy",
        "arm_angle",
        "arm_joint_torque",
        "arm_joint_Fx",
        "arm_joint_Fy",
        "stub_angle",
        "stub_joint_torque",
        "stub_joint_Fx",
        "stub_joint_Fy",
        "energy_kinetic",
        "energy_strain",
        "energy_gravity",
        "energy_springs",
        "energy_total",
        "arm_joint_work",
        "arm_creep_p_max",
    ]
    series = ProbeSeries(columns)
    rng = np.random.default_rng(1)
    for t in np.linspace(0.0, 1.0, 11):
        series.record(t, rng.normal(size=len(columns)) + 5.0)
    fig = probe_figure(series, "test")
    axes = np.array(fig.axes).reshape(3, 4)
    labels = [[[line.get_label() for line in ax.get_lines()] for ax in row] for row in axes]
    assert labels[0] == [["tip_ux", "tip_uy"], ["angle"], ["joint_torque"], ["joint_Fx", "joint_Fy"]]
    assert labels[1] == [[], ["angle"], ["joint_torque"], ["joint_Fx", "joint_Fy"]]
    assert not axes[1, 0].axison and "rigid" in axes[1, 0].get_title()
    assert labels[2][:3] == [[c for c in columns if c.startswith("energy_")], ["arm_joint_work"], ["arm_creep_p_max"]]
    for line in axes[2, 0].get_lines():
        assert line.get_ydata()[0] == 0.0
    np.testing.assert_array_equal(axes[0, 1].get_lines()[0].get_ydata(), series.column("arm_angle"))


def _series_csv(folder: Path) -> ProbeSeries:
    """A one-body probe series (a damped swing, 201 rows) written to ``folder``/probes.csv."""
    columns = ["link_tip_ux", "link_tip_uy", "link_angle", "link_joint_torque", "link_joint_Fx", "link_joint_Fy"]
    columns += ["energy_kinetic", "energy_total", "link_joint_work"]
    series = ProbeSeries(columns)
    for t in np.linspace(0.0, 0.2, 201):
        series.record(t, np.exp(-t) * np.sin(np.arange(1, len(columns) + 1) * 30.0 * t))
    series.write_csv(folder / "probes.csv")
    return series


def test_the_renderer_draws_the_probe_plot_the_run_would(tmp_path):
    """The pictures' renderer (its own process) draws probes.png from probes.csv: the same
    pixels (exact) as plot_probes of the recorded series drawn in this process, and the
    result says so; asked for no body's picture, it draws none."""
    series = _series_csv(tmp_path)
    plot_probes(series, tmp_path / "here.png", "arm: 1 body, 6 modes, dt = 0.001 s")
    with PeakPictures() as renderer:
        pictures = renderer.draw(tmp_path, [], "arm: 1 body, 6 modes, dt = 0.001 s")
        assert pictures == ({} if pyvista_missing() is None else {"skipped": pyvista_missing()})
        assert renderer.probe_plot_drawn
    np.testing.assert_array_equal(image.imread(tmp_path / "probes.png"), image.imread(tmp_path / "here.png"))


def test_a_failed_renderer_leaves_the_probe_plot_to_the_run(tmp_path):
    """A renderer that has died (killed before the request), in a process with PETSc loaded (as a
    run's is: PETSc's SIGPIPE handler aborts on a write to a closed pipe): the pictures are skipped
    with the reason, and probes.png is drawn in this process instead (the same pixels as
    plot_probes)."""
    from petsc4py import PETSc  # noqa: F401

    series = _series_csv(tmp_path)
    plot_probes(series, tmp_path / "here.png", "arm")
    with PeakPictures() as renderer:
        renderer._process.kill()
        renderer._process.wait()
        result = renderer.draw(tmp_path, ["link"], "arm")
    assert "renderer failed" in result["skipped"] and not renderer.probe_plot_drawn
    np.testing.assert_array_equal(image.imread(tmp_path / "probes.png"), image.imread(tmp_path / "here.png"))


@pytest.mark.slow
def test_a_run_draws_its_plot_without_matplotlib_in_its_process(tmp_path):
    """`flexcreep run` (default arm, 0.02 s, XDMF and plots on) imports no matplotlib in its own
    process (the renderer draws probes.png), and its probes.png has the pixels (exact) of the
    same run with output.xdmf = false, which has no renderer and draws the plot itself."""
    short = ["--set", "simulation.t_end=0.02", "--set", "output.every=20", "--quiet"]
    audit = (
        "import sys\nfrom flexcreep.cli import main\nrc = main(sys.argv[1:])\n"
        "print('matplotlib loaded:', 'matplotlib' in sys.modules)\nsys.exit(rc)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    args = [sys.executable, "-c", audit, "run", *short, "--out", str(tmp_path / "renderer")]
    result = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "matplotlib loaded: False" in result.stdout
    flexcreep("run", *short, "--set", "output.xdmf=false", "--out", str(tmp_path / "here"))
    drawn = [image.imread(tmp_path / folder / "probes.png") for folder in ("renderer", "here")]
    np.testing.assert_array_equal(*drawn)
