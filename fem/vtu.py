"""VTU output of 1D profiles (meshio), readable by ParaView/VTK.

Points are padded to three columns (x = y, 0, 0): one-column points give
files VTK cannot read. Consecutive points are joined by line cells.
"""

from pathlib import Path

import meshio
import numpy as np

from ..io import atomic_path


def write_profiles_vtu(path, y, point_data):
    """Write profiles sampled at ``y`` (d0) as a VTU line mesh, atomically.

    ``point_data`` maps names to arrays of ``len(y)`` values. The file is
    written to a temporary name beside ``path`` and renamed into place.
    Returns the path.
    """
    y = np.asarray(y, dtype=float)
    points = np.column_stack([y, np.zeros_like(y), np.zeros_like(y)])
    idx = np.arange(y.size - 1)
    cells = [("line", np.column_stack([idx, idx + 1]))]
    data = {name: np.asarray(v, dtype=float) for name, v in point_data.items()}
    for name, v in data.items():
        if v.shape != y.shape:
            raise ValueError(f"point data {name!r} has shape {v.shape}, expected {y.shape}")
    path = Path(path)
    with atomic_path(path) as tmp:
        meshio.write(tmp, meshio.Mesh(points, cells, point_data=data), file_format="vtu")
    return path
