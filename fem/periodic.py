"""Periodic 1D finite-element spaces on [0, L).

scikit-fem's own periodic line mesh (``MeshLine1DG.periodic``) gives wrong
answers with Hermite elements (kinnala/scikit-fem#902) and
``skfem.utils.mpc`` mishandles periodic data. What is done here instead:
assemble on an ordinary ``MeshLine`` with nodes ``0 = y_0 < ... < y_n = L``,
and identify the DOFs of the last node (value and derivative) with those of
the first through a sparse map ``P`` (full DOFs x periodic DOFs, one 1 per
row). A periodic problem ``A x = b`` is solved as ``P^T A P z = P^T b``,
``x = P z``.

scikit-fem builds ``ElementLineHermite``'s shape functions from the global
monomials 1, y, y^2, y^3 and an inverted Vandermonde matrix per element,
which loses about 3 log10(y/h) digits (element matrices wrong by 3e-6 at
y ~ L = 20 with 1600 elements, 5e-4 with 6400). ``local_basis=True`` uses
:class:`LocalHermite` instead (same space and DOFs, exact to round-off); the
local model needs it (:mod:`.local_balance`). The non-local operator keeps
the scikit-fem element: its fourth-order system is at the round-off floor of
double precision on such meshes either way (errors growing as ~n^3 from
5e-10 at 250 elements), and there LocalHermite's floor measured 1.5-4x higher.

Lengths are in units of d0 (the mean disk diameter), like everywhere in
pykolm.
"""

import functools

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementLineHermite, MeshLine
from skfem.element.discrete_field import DiscreteField

from . import _checks


# a mesh beyond this (~1e6 elements) needs GBs to assemble: refused before it is built
MAX_ELEMENTS = 2 ** 20


class LocalHermite(ElementLineHermite):
    """``ElementLineHermite`` with its shape functions in element-local coordinates.

    Same DOFs (value and d/dy at each vertex, in that order) and the same
    space; the cubic Hermite polynomials are evaluated in s = (y - y_0) / h
    instead of scikit-fem's global monomials, so they are exact to round-off
    on any element, however far from the origin and however small.
    """

    def gbasis(self, mapping, X, i, tind=None):
        if tind is None:
            tind = np.arange(mapping.mesh.t.shape[1])
        ends = mapping.mesh.p[0, mapping.mesh.t[:, tind]]
        h = (ends[1] - ends[0])[:, None]
        # X holds reference coordinates in [0, 1] (as for scikit-fem's affine
        # mapping y = y_0 + h X): shared points (1, n_points) for quadrature,
        # or per-element points (1, n_elements, n_points) for probes
        s = np.broadcast_to(X[0], (h.shape[0], X.shape[-1]))
        if i == 0:
            f, d, dd = 1 - s * s * (3 - 2 * s), 6 * s * (s - 1) / h, (12 * s - 6) / h ** 2
        elif i == 1:
            f, d, dd = h * s * (1 - s) ** 2, (1 - s) * (1 - 3 * s), (6 * s - 4) / h
        elif i == 2:
            f, d, dd = s * s * (3 - 2 * s), 6 * s * (1 - s) / h, (6 - 12 * s) / h ** 2
        elif i == 3:
            f, d, dd = h * s * s * (s - 1), s * (3 * s - 2), (6 * s - 2) / h
        else:
            self._index_error()
        return (DiscreteField(value=f, grad=d[None], hess=dd[None, None]),)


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
    local_basis : bool
        Use :class:`LocalHermite` (shape functions exact to round-off) rather
        than ``skfem.ElementLineHermite`` (see the module docstring).

    Attributes
    ----------
    mesh : skfem.MeshLine
        Nodes ``y_i = i h``, i = 0..n_elements (node n_elements is y = L).
    basis : skfem.Basis
        Cubic Hermite basis: DOFs are u and du/dy at each node.
    P : scipy.sparse.csr_matrix
        Periodic map, see :func:`periodic_map`.
    nodes : ndarray
        The n_elements distinct node positions in [0, L).
    """

    def __init__(self, L, n_elements, local_basis=False):
        self.L = _checks.positive_float("L", L)
        self.n_elements = _checks.positive_int("n_elements", n_elements, minimum=2,
                                               maximum=MAX_ELEMENTS)
        self.mesh = MeshLine(np.linspace(0.0, self.L, self.n_elements + 1))
        self.basis = Basis(self.mesh, LocalHermite() if local_basis else ElementLineHermite())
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
def periodic_line(L, n_elements, local_basis=False):
    """Cached :class:`PeriodicLine` (one per ``(L, n_elements, local_basis)``; treat it as read-only)."""
    return PeriodicLine(L, n_elements, local_basis)
