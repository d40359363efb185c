"""Profiles as a meshio line mesh (pykolm.fem.profiles_mesh): a VTU file VTK reads back."""
import meshio
import numpy as np
import pytest

from pykolm.fem import profiles_mesh


def test_vtu_round_trip(tmp_path):
    y = np.linspace(0.25, 9.75, 20)
    sigma = np.sin(y)
    profiles_mesh(y, {"sigma_xy": sigma}).write(tmp_path / "p.vtu")
    mesh = meshio.read(tmp_path / "p.vtu")
    np.testing.assert_array_equal(mesh.points, np.column_stack([y, 0 * y, 0 * y]))
    np.testing.assert_array_equal(mesh.cells_dict["line"], np.column_stack([np.arange(19), np.arange(1, 20)]))
    np.testing.assert_array_equal(mesh.point_data["sigma_xy"], sigma)


def test_point_data_of_another_length_is_refused_by_name():
    with pytest.raises(ValueError, match=r"point data 'phi' has shape \(3,\), expected \(4,\)"):
        profiles_mesh(np.arange(4.0), {"phi": np.zeros(3)})
