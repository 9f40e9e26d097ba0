"""XDMF time series of a body for ParaView.

Two P1 vector fields per output time on the (linear) mesh of the body:
``displacement`` (u in the body frame) and ``motion`` (r − X = A (X + u) − X in the
inertial frame), plus scalar cell fields (DG0: cell means of quadrature-point values,
such as ``von_mises`` and ``temperature``). In ParaView, *Warp By Vector* with ``motion``
shows the link swinging; with ``displacement`` (scaled up) its deformation. Both dolfinx
versions write exactly these (P1 vectors and DG0 scalars are the fields whose XDMF form
0.5 and 0.9 agree on).

A run killed at any moment leaves ``BODY.xdmf`` + ``BODY.h5`` readable up to the last
output time (the cost is measured in docs/reliability.md):

* the HDF5 file is closed after every output time and reopened to append the next (HDF5
  keeps an open file's metadata in memory: killed open, the whole series is unreadable);
* dolfinx rewrites its XML in place at every write, so it writes a hidden working copy
  ``.BODY.part.xdmf`` (its data ``.BODY.part.h5``, of which ``BODY.h5`` is a hard link),
  and after every output time rank 0 publishes it as ``BODY.xdmf``, replaced atomically
  (io.atomic), naming ``BODY.h5``. Closing the writer removes the working names.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from dolfinx import fem
from dolfinx.io import XDMFFile

from flexcreep.fem import _compat
from flexcreep.fem.body import FlexibleBody
from flexcreep.io import atomic


class BodyXDMF:
    """Context manager writing one body's fields at chosen times (collective)."""

    def __init__(self, body: FlexibleBody, path: Path, bridge=None, cell_fields=()):
        """``cell_fields``: names of per-point scalar fields (written as DG0 cell means
        through the quadrature ``bridge``, e.g. von Mises stress, temperature)."""
        self.body = body
        self.bridge = bridge
        self.path = Path(path)
        self._work = self.path.with_name(f".{self.path.stem}.part.xdmf")  # dolfinx's XML and its .h5
        with XDMFFile(body.comm, str(self._work), "w") as file:
            file.write_mesh(body.mesh)
        if body.comm.rank == 0:
            self.path.with_suffix(".h5").unlink(missing_ok=True)
            os.link(self._work.with_suffix(".h5"), self.path.with_suffix(".h5"))
            self._publish()
        V1 = _compat.vector_space(body.mesh, 1)
        d = body.dim
        self._u = fem.Function(body.V)
        self._u1 = fem.Function(V1, name="displacement")
        self._r1 = fem.Function(V1, name="motion")
        self._X = V1.tabulate_dof_coordinates()[:, :d]  # one row per block (node)
        if cell_fields:
            V0 = _compat.cell_space(body.mesh)
            self._cell = {name: fem.Function(V0, name=name) for name in cell_fields}
            self._cell_dofs = _compat.cell_dofs(V0, bridge.cells)
        else:
            self._cell = {}

    def write(self, t: float, eta: np.ndarray, rotation: np.ndarray, point_fields=None, origin=None) -> None:
        """Fields at time t for a body frame at ``origin`` (default: the inertial origin)
        rotated by ``rotation``; ``point_fields`` maps each cell-field name to (N,) values."""
        d = self.body.dim
        self.body.displacement(eta, self._u)
        self._u1.interpolate(self._u)
        u = self._u1.x.array.reshape(-1, d)
        w = self._X + u
        shift = np.zeros(d) if origin is None else np.asarray(origin)[:d]
        self._r1.x.array[:] = (w @ rotation[:d, :d].T + shift - self._X).ravel()
        for name, function in self._cell.items():
            function.x.array[self._cell_dofs] = self.bridge.cell_average(point_fields[name])
            function.x.scatter_forward()
        with XDMFFile(self.body.comm, str(self._work), "a") as file:
            for function in (self._u1, self._r1, *self._cell.values()):
                file.write_function(function, t)
        if self.body.comm.rank == 0:
            self._publish()

    def _publish(self) -> None:
        """``BODY.xdmf``: the working XML, naming ``BODY.h5`` (the same file by a hard link)."""
        xml = self._work.read_text().replace(f">{self._work.with_suffix('.h5').name}:",
                                             f">{self.path.with_suffix('.h5').name}:")
        atomic.write_text(self.path, xml)

    def close(self) -> None:
        """Remove the working names (BODY.xdmf and BODY.h5 stay); nothing is held open."""
        if self.body.comm.rank == 0:
            self._work.unlink(missing_ok=True)
            self._work.with_suffix(".h5").unlink(missing_ok=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
