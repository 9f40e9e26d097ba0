"""XDMF time series of a body for ParaView.

Two P1 vector fields per output time on the (linear) mesh of the body:
``displacement`` (u in the body frame) and ``motion`` (r − X = A (X + u) − X in the
inertial frame), plus scalar cell fields (DG0: cell means of quadrature-point values,
such as ``von_mises`` and ``temperature``). In ParaView, *Warp By Vector* with ``motion``
shows the link swinging; with ``displacement`` (scaled up) its deformation. Both dolfinx
versions write exactly these (P1 vectors and DG0 scalars are the fields whose XDMF form
0.5 and 0.9 agree on).

The file is closed after every output time and reopened to append the next: HDF5 keeps
an open file's metadata in memory, so a run killed with the file open would leave the
whole series unreadable; closed, it is readable up to the last output time (the cost is
measured in docs/reliability.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from dolfinx import fem
from dolfinx.io import XDMFFile

from flexcreep.fem import _compat
from flexcreep.fem.body import FlexibleBody


class BodyXDMF:
    """Context manager writing one body's fields at chosen times (collective)."""

    def __init__(self, body: FlexibleBody, path: Path, bridge=None, cell_fields=()):
        """``cell_fields``: names of per-point scalar fields (written as DG0 cell means
        through the quadrature ``bridge``, e.g. von Mises stress, temperature)."""
        self.body = body
        self.bridge = bridge
        self.path = Path(path)
        with XDMFFile(body.comm, str(self.path), "w") as file:
            file.write_mesh(body.mesh)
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
        with XDMFFile(self.body.comm, str(self.path), "a") as file:
            for function in (self._u1, self._r1, *self._cell.values()):
                file.write_function(function, t)

    def close(self) -> None:
        """Nothing is held open between writes (kept so that callers need not know)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
