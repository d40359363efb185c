"""Periodic 1D finite-element spaces on [0, L).

scikit-fem's own periodic line mesh (``MeshLine1DG.periodic``) gives wrong
answers with Hermite elements (kinnala/scikit-fem#902) and
``skfem.utils.mpc`` mishandles periodic data. What is done here instead:
assemble on an ordinary ``MeshLine`` with nodes ``0 = y_0 < ... < y_n = L``,
and identify the DOFs of the last node (value and derivative) with those of
the first through a sparse map ``P`` (full DOFs x periodic DOFs, one 1 per
row). A periodic problem ``A x = b`` is solved as ``P^T A P z = P^T b``,
``x = P z``.

Lengths are in units of d0 (the mean disk diameter), like everywhere in
pykolm.
"""

import functools

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementLineHermite, MeshLine

from . import _checks


def periodic_map(basis):
    """Sparse map ``P`` from periodic DOFs to the DOFs of ``basis``.

    ``basis`` must live on a ``MeshLine`` whose first node is at y = 0 and
    last node at y = L (the periodic image of 0). Every nodal DOF of the last
    node (for Hermite elements: the value and the derivative d/dy) is
    identified with the same DOF of the first node; all other DOFs are kept.

    Returns a CSR matrix of shape ``(basis.N, basis.N - k)``, k the number of
    DOFs per node, with exactly one 1 in every row, so ``x = P @ z`` expands
    a periodic coefficient vector ``z`` to the full one.
    """
    p = basis.mesh.p[0]
    first, last = int(np.argmin(p)), int(np.argmax(p))
    nodal = np.asarray(basis.nodal_dofs)
    drop = nodal[:, last]
    keep = np.ones(basis.N, dtype=bool)
    keep[drop] = False
    column = np.full(basis.N, -1, dtype=np.int64)
    column[keep] = np.arange(int(keep.sum()))
    column[drop] = column[nodal[:, first]]
    return sp.csr_matrix(
        (np.ones(basis.N), (np.arange(basis.N), column)), shape=(basis.N, int(keep.sum())))


class PeriodicLine:
    """Uniform periodic mesh of [0, L) with C1 cubic Hermite elements.

    Parameters
    ----------
    L : float
        Period (box length) in units of d0, > 0.
    n_elements : int
        Number of elements (>= 2); the element size is h = L / n_elements.

    Attributes
    ----------
    mesh : skfem.MeshLine
        Nodes ``y_i = i h``, i = 0..n_elements (node n_elements is y = L).
    basis : skfem.Basis
        ``ElementLineHermite`` basis: DOFs are u and du/dy at each node.
    P : scipy.sparse.csr_matrix
        Periodic map, see :func:`periodic_map`.
    nodes : ndarray
        The n_elements distinct node positions in [0, L).
    """

    def __init__(self, L, n_elements):
        self.L = _checks.positive_float("L", L)
        self.n_elements = _checks.positive_int("n_elements", n_elements, minimum=2)
        self.mesh = MeshLine(np.linspace(0.0, self.L, self.n_elements + 1))
        self.basis = Basis(self.mesh, ElementLineHermite())
        self.P = periodic_map(self.basis)
        self.nodes = self.mesh.p[0, :-1].copy()
        nodal = np.asarray(self.basis.nodal_dofs)[:, :-1]
        # Columns of P that carry each node's value and derivative.
        self._value_columns = self.P[nodal[0]].indices
        self._slope_columns = self.P[nodal[1]].indices

    @property
    def n_dofs(self):
        """Number of periodic DOFs (2 per distinct node)."""
        return self.P.shape[1]

    def reduce(self, matrix):
        """Return ``P^T K P`` (CSC) for a matrix ``K`` assembled on :attr:`basis`."""
        return (self.P.T @ matrix @ self.P).tocsc()

    def expand(self, z):
        """Full DOF vector ``P z`` (for scikit-fem post-processing on :attr:`basis`)."""
        return self.P @ z

    def probes(self, y):
        """Sparse matrix mapping periodic DOFs to function values at points ``y`` in [0, L)."""
        pts = np.atleast_1d(np.asarray(y, dtype=float))
        return (self.basis.probes(pts[None, :]) @ self.P).tocsr()

    def from_nodes(self, values, slopes):
        """Periodic DOFs of the Hermite interpolant with given values and d/dy at :attr:`nodes`."""
        z = np.zeros(self.n_dofs)
        z[self._value_columns] = values
        z[self._slope_columns] = slopes
        return z

    def node_values(self, z):
        """Function values at :attr:`nodes` from periodic DOFs ``z``."""
        return np.asarray(z)[self._value_columns]

    def node_slopes(self, z):
        """Derivatives d/dy at :attr:`nodes` from periodic DOFs ``z``."""
        return np.asarray(z)[self._slope_columns]


@functools.lru_cache(maxsize=32)
def periodic_line(L, n_elements):
    """Cached :class:`PeriodicLine` (one per ``(L, n_elements)``; treat it as read-only)."""
    return PeriodicLine(L, n_elements)
