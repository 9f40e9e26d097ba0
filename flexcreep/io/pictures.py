"""Pictures of the bodies from a run's XDMF (pyvista, offscreen): each body deformed at the
output time of its largest deflection, coloured by its cell fields.

vtk draws in a Python process of its own (``python -m flexcreep.io.pictures``, class PeakPictures),
which imports neither dolfinx nor MPI: dolfinx 0.5 leaves ``sys.setdlopenflags`` at
RTLD_GLOBAL, and vtk's wheels loaded after it bind to the C++ library symbols of Debian's
stack and abort (std::bad_alloc in the scalar bar). A process of its own also means that a
missing pyvista or a failing renderer costs the run its pictures, never its results. The renderer
draws the run's probe plot too (probes.png, from probes.csv): pyvista has imported matplotlib
there, so the run's own process imports no matplotlib (0.4 s) and spends no time drawing.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import traceback
from pathlib import Path

import numpy as np

if not os.environ.get("DISPLAY"):  # headless: vtk's EGL window, without trying an X server first
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

TITLES = {
    "von_mises": "von Mises [Pa]",
    "temperature": "T [K]",
    "creep_strain": "creep strain p",
    "damage": "damage ω",
    "plastic_strain": "plastic strain p",
    "back_stress": "back stress [Pa]",
    "displacement": "|u| [m]",
}


def pyvista_missing() -> str | None:
    """Why pictures cannot be drawn here, or None."""
    try:
        import pyvista  # noqa: F401
    except ImportError as err:
        return f"pyvista cannot be imported ({err}): pip install pyvista (scripts/setup.sh does)"
    return None


def magnification(deflection: float, size: float) -> float:
    """The 1-2-5 factor (at least 1) that draws a ``deflection`` as about a tenth of ``size``."""
    if deflection <= 0:
        return 1.0
    target = 0.1 * size / deflection
    if target <= 1:
        return 1.0
    decade = 10 ** math.floor(math.log10(target))
    return max(f * decade for f in (1, 2, 5) if f * decade <= target)


WIDTH, HEIGHT = 1400, 360  # pixels of one panel
BAR = {
    "vertical": True,
    "position_x": 0.86,
    "position_y": 0.1,
    "height": 0.75,
    "width": 0.05,
    "color": "black",
    "title_font_size": 14,
    "label_font_size": 12,
}


def _grid(cells: np.ndarray, positions: np.ndarray, nodes: dict, cell_fields: dict):
    """A pyvista grid of the cells at ``positions``, carrying |u| and the cell fields."""
    import pyvista

    cell_type = pyvista.CellType.TRIANGLE if cells.shape[1] == 3 else pyvista.CellType.TETRA
    grid = pyvista.UnstructuredGrid({cell_type: cells}, positions)
    grid.point_data["displacement"] = np.linalg.norm(nodes["displacement"], axis=1)
    for field, values in cell_fields.items():
        grid.cell_data[field] = values
    return grid


def _frame(plotter, lower: np.ndarray, upper: np.ndarray, flat: bool, aspect: float) -> None:
    """Camera on the box [lower, upper]: seen from +z and filling the panel (height/width
    ``aspect``) left of the colour bar for a plane body, isometric otherwise."""
    if flat:
        plotter.view_xy()
        plotter.enable_parallel_projection()
        center, extent = 0.5 * (lower + upper), upper - lower
        plotter.camera.focal_point = center
        plotter.camera.position = center + np.array([0.0, 0.0, 1.0])
        plotter.camera.parallel_scale = 0.6 * max(extent[1], extent[0] * aspect / 0.8)
    else:
        plotter.view_isometric()
        plotter.reset_camera(bounds=np.column_stack([lower, upper]).ravel())
        plotter.camera.zoom(1.3)


def peak_picture(xdmf: Path, png: Path, name: str) -> dict:
    """Draw body ``name`` of ``xdmf`` at the output time of its largest |u| into ``png``:
    in the body frame, the displacement magnified (stated on the picture), over the
    undeformed outline in grey; one panel per cell field (|u| where there is none)."""
    import pyvista

    points, cells, steps = read_series(xdmf)
    deflections = [float(np.linalg.norm(nodes["displacement"], axis=1).max()) for _, nodes, _ in steps]
    k = int(np.argmax(deflections))
    t, nodes, cell_fields = steps[k]
    factor = magnification(deflections[k], float(np.ptp(points, axis=0).max()))
    deformed = _grid(cells, points + factor * nodes["displacement"], nodes, cell_fields)
    outline = _grid(cells, points, nodes, {}).extract_surface().extract_feature_edges()
    fields = list(cell_fields) or ["displacement"]
    lower = np.minimum(points.min(axis=0), deformed.points.min(axis=0))
    upper = np.maximum(points.max(axis=0), deformed.points.max(axis=0))
    plotter = pyvista.Plotter(
        off_screen=True, shape=(len(fields), 1), window_size=(WIDTH, HEIGHT * len(fields)), border=False
    )
    for row, field in enumerate(fields):
        plotter.subplot(row, 0)
        plotter.set_background("white")
        plotter.add_mesh(deformed, scalars=field, cmap="viridis", scalar_bar_args={**BAR, "title": TITLES[field]})
        plotter.add_mesh(outline, color="grey", line_width=1.5)
        plotter.add_text(
            f"{name} at t = {t:.4g} s, largest deflection {deflections[k]:.3g} m; "
            f"displacement x{factor:g} (body frame), undeformed in grey",
            font_size=9,
            color="black",
        )
        _frame(plotter, lower, upper, np.ptp(points[:, 2]) == 0, HEIGHT / WIDTH)
    plotter.screenshot(str(png))
    plotter.close()
    return {"file": png.name, "t": t, "deflection_m": deflections[k], "magnification": factor, "fields": fields}


def render(out: Path, field: str | None = None, gif: bool = False) -> Path:
    """The whole tree of a run's output folder in the inertial frame (X + motion, true
    scale), coloured by ``field`` (default von Mises where every body has it, else |u|):
    ``render.png`` at the last output time, or with ``gif`` ``render.gif``, one frame per
    output time. Reads only the folder's XDMF files; call it where dolfinx is not imported
    (the module's docstring says why), as ``flexcreep render`` does."""
    import pyvista
    from PIL import Image

    paths = sorted(out.glob("*.xdmf"))
    if not paths:
        raise ValueError(f"{out}: no XDMF files to render (was the run made with output.xdmf = false?)")
    bodies = [read_series(path) for path in paths]
    available = set.intersection(*({"displacement", *steps[0][2]} for _, _, steps in bodies))
    field = field or ("von_mises" if "von_mises" in available else "displacement")
    if field not in available:
        raise ValueError(f"--field {field!r}: not a field of every body here; allowed: {', '.join(sorted(available))}")
    n_steps = min(len(steps) for _, _, steps in bodies)
    positions = [[points + steps[k][1]["motion"] for k in range(n_steps)] for points, _, steps in bodies]
    everywhere = np.concatenate([np.concatenate(body) for body in positions])
    grids = [
        [_grid(cells, body[k], *steps[k][1:]) for k in range(n_steps)]
        for (_, cells, steps), body in zip(bodies, positions)
    ]
    values = np.concatenate([grid[field] for body in grids for grid in body])
    bar = {**BAR, "title": TITLES.get(field, field)}
    flat = np.ptp(everywhere[:, 2]) == 0
    size = (WIDTH, 2 * HEIGHT)
    plotter = pyvista.Plotter(off_screen=True, window_size=size)
    images = []
    for k in range(n_steps) if gif else [n_steps - 1]:
        plotter.clear()
        plotter.set_background("white")
        for body in grids:
            plotter.add_mesh(
                body[k], scalars=field, cmap="viridis", clim=(values.min(), values.max()), scalar_bar_args=bar
            )
        plotter.add_text(
            f"{out.name}: t = {bodies[0][2][k][0]:.4g} s (inertial frame, true scale)", font_size=10, color="black"
        )
        _frame(plotter, everywhere.min(axis=0), everywhere.max(axis=0), flat, size[1] / size[0])
        images.append(Image.fromarray(plotter.screenshot(return_img=True)))
    plotter.close()
    if not gif:
        images[0].save(out / "render.png")
        return out / "render.png"
    images[0].save(out / "render.gif", save_all=True, append_images=images[1:], duration=100, loop=0)
    return out / "render.gif"


def read_series(path: Path):
    """(points, cells, steps) of a body's XDMF (flexcreep.io.xdmf) through meshio: points
    (n, 3), cells (c, vertices), and per step (t, point fields, cell fields)."""
    import meshio

    with meshio.xdmf.TimeSeriesReader(path) as reader:
        points, (block,) = reader.read_points_cells()
        steps = []
        for k in range(reader.num_steps):
            t, nodes, cells = reader.read_data(k)
            steps.append((t, nodes, {name: values[0] for name, values in cells.items()}))
    return points, block.data, steps


def draw_peaks(out: Path, bodies: list[str]) -> dict:
    """``BODY_peak.png`` in ``out`` for each body with an XDMF there (this process)."""
    missing = pyvista_missing()
    if missing is not None:
        return {"skipped": missing}
    return {
        name: peak_picture(out / f"{name}.xdmf", out / f"{name}_peak.png", name)
        for name in bodies
        if (out / f"{name}.xdmf").exists()
    }


def draw_probe_plot(out: Path, title: str) -> None:
    """``probes.png`` in ``out`` from its ``probes.csv`` (flexcreep.io.plots; full-precision
    values, so the plot of the series the run recorded)."""
    from flexcreep.io import atomic
    from flexcreep.io.plots import plot_probes
    from flexcreep.io.probes import ProbeSeries, read_csv

    header, rows = read_csv(out / "probes.csv")
    series = ProbeSeries(header[1:])
    series.restore(rows)
    with atomic.replacing(out / "probes.png") as partial:
        plot_probes(series, partial, title)


class PeakPictures:
    """The renderer of ``BODY_peak.png`` and of the probe plot, started ahead of the drawing: its
    process (see the module doc) imports pyvista, vtk and matplotlib, most of its time, while the
    run computes, then waits for :meth:`request`; :meth:`result` waits for the pictures. A context
    manager: leaving it ends a renderer that was never asked (a run that failed before its outputs)."""

    def __init__(self, timeout: float = 600.0):
        import flexcreep

        self.timeout = timeout
        self.probe_plot_drawn = False  # by the renderer, in the last result
        source = str(Path(flexcreep.__file__).parents[1])  # this flexcreep, installed or not
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [source, os.environ.get("PYTHONPATH")]))}
        self._process = subprocess.Popen(  # -P: not the working directory's flexcreep, if it holds one
            [sys.executable, "-P", "-m", "flexcreep.io.pictures"],
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,  # the terminal's Ctrl-C is the run's (io.interrupt): it then asks for pictures
        )

    def draw(self, out: Path, bodies: list[str], probe_title: str | None = None) -> dict:
        """:meth:`request`, then :meth:`result`; the probe plot that the renderer did not draw
        (it failed) is drawn here."""
        self.request(out, bodies, probe_title)
        result = self.result()
        if probe_title is not None and not self.probe_plot_drawn:
            draw_probe_plot(out, probe_title)
        return result

    def request(self, out: Path, bodies: list[str], probe_title: str | None = None) -> None:
        """Start drawing each body's picture of the XDMF files in ``out`` (they are complete), and
        with ``probe_title`` the probe plot of its probes.csv (written)."""
        stdin = self._process.stdin
        assert stdin is not None  # a pipe (Popen's stdin=PIPE)
        if self._process.poll() is not None:  # it has ended (result() says how): with PETSc loaded,
            return  # a write to its pipe is SIGPIPE, which PETSc's handler turns into an abort
        try:
            stdin.write(json.dumps([str(out), bodies, probe_title]) + "\n")
            stdin.flush()
        except BrokenPipeError:  # the renderer has ended: result() says how
            pass

    def result(self) -> dict:
        """Per body what was drawn (time, deflection, magnification, fields), or ``{"skipped": why}``."""
        try:
            stdout, stderr = self._process.communicate(timeout=self.timeout)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.communicate()
            return {"skipped": f"the renderer did not finish in {self.timeout:g} s"}
        if self._process.returncode != 0:
            return {"skipped": f"the renderer failed (exit {self._process.returncode}): {stderr.strip()[-500:]}"}
        answer = json.loads(stdout.strip().splitlines()[-1])
        self.probe_plot_drawn = answer["probe_plot_drawn"]
        return answer["pictures"]

    def __enter__(self) -> PeakPictures:
        return self

    def __exit__(self, *error) -> None:
        if self._process.poll() is None:  # never asked, or still drawing after an error
            self._process.kill()
        self._process.communicate()


def _serve() -> None:
    """The renderer's process: the imports of the drawing, then one request from standard input
    (``[folder, [body, ...], probe plot title or null]``; none when the run ended without asking),
    its result as JSON (the pictures, and whether the probe plot was drawn)."""
    if pyvista_missing() is None:
        import meshio  # noqa: F401
        import pyvista.plotting  # noqa: F401  (pyvista imports its plotting, vtk's rendering, on first use)
    import flexcreep.io.plots  # noqa: F401  (matplotlib: pyvista has imported most of it)

    line = sys.stdin.readline()
    if line:
        out, bodies, probe_title = json.loads(line)
        # the probe plot in a child forked now (the imports done, no window opened yet), so that
        # it is drawn beside the pictures; its exit status says whether it was
        plotter = _forked(draw_probe_plot, Path(out), probe_title) if probe_title is not None else None
        try:
            pictures = draw_peaks(Path(out), bodies)
        finally:
            drawn = plotter is not None and os.waitpid(plotter, 0)[1] == 0
        print(json.dumps({"pictures": pictures, "probe_plot_drawn": drawn}))


def _forked(draw, *args) -> int:
    """The pid of a child process that calls ``draw(*args)`` and exits, with status 0 if it returned."""
    pid = os.fork()
    if pid == 0:
        status = 1
        try:
            draw(*args)
            status = 0
        except BaseException:
            traceback.print_exc()
        finally:
            os._exit(status)
    return pid


if __name__ == "__main__":
    _serve()
