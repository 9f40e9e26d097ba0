"""Point fields from files (meshio: Gmsh .msh, XDMF, VTU, ...), e.g. a measured temperature."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def read_point_field(path: str | Path, name: str, field: str = "temperature.file") -> tuple[np.ndarray, np.ndarray]:
    """The points (N, 3) and the scalar point data ``name`` (N,) of a mesh file; errors name
    ``field`` and say what the file holds."""
    import meshio

    path = Path(path)
    if not path.exists():
        raise ValueError(f"{field} = {str(path)!r} does not exist")
    try:
        mesh = meshio.read(path)
    except Exception as err:  # meshio raises many kinds for unreadable files
        raise ValueError(f"{field} = {str(path)!r} cannot be read by meshio: {err}") from None
    if name not in mesh.point_data:
        raise ValueError(f"{field} = {str(path)!r} has no point data {name!r}; it has "
                         f"{sorted(mesh.point_data) or 'none'}")
    values = np.asarray(mesh.point_data[name], dtype=float).reshape(len(mesh.points), -1)
    if values.shape[1] != 1:
        raise ValueError(f"{field}: point data {name!r} has {values.shape[1]} components; need a scalar")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{field}: point data {name!r} is not finite everywhere")
    return np.asarray(mesh.points, dtype=float), values[:, 0]
