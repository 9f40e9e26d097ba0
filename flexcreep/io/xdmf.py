"""XDMF time series of a body for ParaView.

Two P1 vector fields per output time on the (linear) mesh of the body:
``displacement`` (u in the body frame) and ``motion`` (r − X = A (X + u) − X in the
inertial frame), plus scalar cell fields (DG0: cell means of quadrature-point values,
such as ``von_mises`` and ``temperature``). In ParaView, *Warp By Vector* with ``motion``
shows the link swinging; with ``displacement`` (scaled up) its deformation. Both dolfinx
versions write exactly these (P1 vectors and DG0 scalars are the fields whose XDMF form
0.5 and 0.9 agree on).

A run killed at any moment leaves ``BODY.xdmf`` readable up to its last closed segment
(docs/reliability.md): a killed HDF5 file is unreadable if it was open for writing (HDF5
keeps metadata in memory and rewrites it in place), and dolfinx rewrites its XML in place
at every write. So the series is written in segments: dolfinx writes one at a time to the
hidden ``.BODY.part.xdmf`` + ``.h5``; when it holds :data:`SEGMENT` output times, or a
quarter of those written so far if more, it is closed, its data renamed ``BODY.K.h5``
(K = 0, 1, ...), and rank 0 publishes ``BODY.xdmf``, replaced atomically (io.atomic): one
series in ParaView over every closed segment, the mesh from the first. A kill loses at
most the open segment's output times.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from dolfinx import fem
from dolfinx.io import XDMFFile

from flexcreep.fem import _compat
from flexcreep.fem.body import FlexibleBody
from flexcreep.io import atomic

#: Output times of the first segments (later ones hold a quarter of the series so far).
SEGMENT = 4
ET.register_namespace("xi", "http://www.w3.org/2001/XInclude")


class BodyXDMF:
    """Context manager writing one body's fields at chosen times (collective)."""

    def __init__(self, body: FlexibleBody, path: Path, bridge=None, cell_fields=()):
        """``cell_fields``: names of per-point scalar fields (written as DG0 cell means
        through the quadrature ``bridge``, e.g. von Mises stress, temperature)."""
        self.body = body
        self.bridge = bridge
        self.path = Path(path)
        self._work = self.path.with_name(f".{self.path.stem}.part.xdmf")  # the open segment (and its .h5)
        self._segments, self._in_segment, self._written = 0, 0, 0
        self._series = None  # rank 0: the published XML's root
        self._file = None
        self._open_segment()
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
        for function in (self._u1, self._r1, *self._cell.values()):
            self._file.write_function(function, t)
        self._in_segment += 1
        self._written += 1
        if self._in_segment >= max(SEGMENT, self._written // 4):
            self._close_segment()
            self._open_segment()

    def _open_segment(self) -> None:
        self._file = XDMFFile(self.body.comm, str(self._work), "w")
        self._file.write_mesh(self.body.mesh)
        self._in_segment = 0

    def _close_segment(self) -> None:
        """Close the open segment, name its data BODY.K.h5 and publish BODY.xdmf (rank 0)."""
        self._file.close()
        self._file = None
        if self.body.comm.rank == 0:
            data = self.path.with_name(f"{self.path.stem}.{self._segments}.h5")
            os.replace(self._work.with_suffix(".h5"), data)
            self._merge(ET.parse(self._work).getroot(), data.name)
            self._work.unlink()
            atomic.write_text(self.path, '<?xml version="1.0"?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n'
                              + ET.tostring(self._series, encoding="unicode"))
        self._segments += 1

    def _merge(self, segment: ET.Element, data: str) -> None:
        """Add a closed segment's time steps (its DataItems naming ``data``) to the series."""
        for item in segment.iter("DataItem"):
            item.text = f"{data}:{item.text.strip().split(':', 1)[1]}"
        if self._series is None:
            self._series = segment
            return
        domain = self._series.find("Domain")
        for collection in segment.find("Domain").findall("Grid[@GridType='Collection']"):
            name = collection.get("Name")
            target = domain.find(f"Grid[@Name='{name}'][@GridType='Collection']")
            if target is None:
                domain.append(collection)
            else:
                target.extend(collection.findall("Grid"))

    def close(self) -> None:
        """Close the open segment (collective): BODY.xdmf then holds every output time."""
        if self._file is None:
            return
        if self._in_segment:
            self._close_segment()
            return
        self._file.close()  # a segment without output times: nothing to publish
        self._file = None
        if self.body.comm.rank == 0:
            self._work.unlink()
            self._work.with_suffix(".h5").unlink()

    def __enter__(self):
        return self

    def __exit__(self, kind, *exc):
        if kind is None:  # closing is collective: not while an error unwinds some ranks only
            self.close()
        return False
