"""1D profiles as a meshio line mesh, for VTU files that ParaView/VTK read.

Points are padded to three columns (x = y, 0, 0): one-column points give
files VTK cannot read. Consecutive points are joined by line cells.
"""
import meshio
import numpy as np

from . import _checks


def profiles_mesh(y, point_data):
    """A :class:`meshio.Mesh` of the profiles sampled at ``y`` (d0).

    ``point_data`` maps names to arrays of ``len(y)`` values. Write it with
    ``mesh.write("profiles.vtu")`` (meshio picks the format from the suffix).
    """
    y = _checks.finite_array("y", y)
    points = np.column_stack([y, np.zeros_like(y), np.zeros_like(y)])
    idx = np.arange(y.size - 1)
    cells = [("line", np.column_stack([idx, idx + 1]))]
    data = {name: np.asarray(v, dtype=float) for name, v in point_data.items()}
    for name, v in data.items():
        if v.shape != y.shape:
            raise ValueError(f"point data {name!r} has shape {v.shape}, expected {y.shape}")
    return meshio.Mesh(points, cells, point_data=data)
