"""Periodic Hermite space (pykolm.fem.periodic_line): the element matrices are exact."""

import numpy as np
import pytest
import scipy.sparse as sp
from skfem import BilinearForm, asm

from pykolm.fem import periodic_line


@BilinearForm
def _mass(u, v, w):
    return u * v


@BilinearForm
def _stiffness(u, v, w):
    return u.grad[0] * v.grad[0]


@BilinearForm
def _bending(u, v, w):
    return u.hess[0, 0] * v.hess[0, 0]


def exact_element_matrices(h):
    """Cubic Hermite mass, stiffness and bending matrices, DOFs (u0, u0', u1, u1')."""
    m = h / 420 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                            [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
    k = 1 / (30 * h) * np.array([[36, 3 * h, -36, 3 * h], [3 * h, 4 * h * h, -3 * h, -h * h],
                                 [-36, -3 * h, 36, -3 * h], [3 * h, -h * h, -3 * h, 4 * h * h]])
    b = 1 / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                             [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
    return m, k, b


@pytest.mark.parametrize("n", [200, 1600, 6400])
def test_element_matrices_exact_on_fine_meshes(n):
    """scikit-fem's ElementLineHermite builds its shape functions from the global
    monomials 1, y, y^2, y^3 and an inverted Vandermonde matrix per element; near
    y = L = 20 that lost ~3 log10(y/h) digits: element matrices off by 3e-6 (mass)
    at 1600 elements and 5e-4 at 6400."""
    L = 20.0
    basis = periodic_line(L, n, local_basis=True).basis
    dofs = np.asarray(basis.element_dofs)  # (4, n_elements), local order u0, u0', u1, u1'
    rows, cols = np.repeat(dofs, 4, axis=0), np.tile(dofs, (4, 1))
    for form, exact in zip((_mass, _stiffness, _bending), exact_element_matrices(L / n)):
        expected = sp.coo_matrix((np.repeat(exact.ravel()[:, None], n, axis=1).ravel(),
                                  (rows.ravel(), cols.ravel())), shape=(basis.N, basis.N)).tocsr()
        got = asm(form, basis).tocsr()
        assert abs(got - expected).max() <= 1e-11 * abs(expected).max(), form
