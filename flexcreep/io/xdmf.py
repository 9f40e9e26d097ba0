"""XDMF time series of a body for ParaView.

Two P1 vector fields per output time on the (linear) mesh of the body:
``displacement`` (u in the body frame) and ``motion`` (r − X = A (X + u) − X in the
inertial frame). In ParaView, *Warp By Vector* with ``motion`` shows the link swinging;
with ``displacement`` (scaled up) its deformation.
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

    def __init__(self, body: FlexibleBody, path: Path):
        self.body = body
        self.path = Path(path)
        self._file = XDMFFile(body.comm, str(self.path), "w")
        self._file.write_mesh(body.mesh)
        V1 = _compat.vector_space(body.mesh, 1)
        d = body.dim
        self._u = fem.Function(body.V)
        self._u1 = fem.Function(V1, name="displacement")
        self._r1 = fem.Function(V1, name="motion")
        self._X = V1.tabulate_dof_coordinates()[:, :d]  # one row per block (node)

    def write(self, t: float, eta: np.ndarray, rotation: np.ndarray) -> None:
        d = self.body.dim
        self.body.displacement(eta, self._u)
        self._u1.interpolate(self._u)
        u = self._u1.x.array.reshape(-1, d)
        w = self._X + u
        self._r1.x.array[:] = (w @ rotation[:d, :d].T - self._X).ravel()
        self._file.write_function(self._u1, t)
        self._file.write_function(self._r1, t)

    def close(self) -> None:
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
