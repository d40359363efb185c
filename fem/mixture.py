"""Geometry of the paper's 50:50 bidisperse mixture of disks.

Lengths are in d0 = (dL + dS) / 2, the mean diameter. A 50:50 mixture has a
mean disk area pi (dL^2 + dS^2) / 8, so an area fraction phi holds

    n = 8 phi / (pi (dL^2 + dS^2))

disk centres per unit area (3.892 phi / (pi d0^2) at dL/dS = 1.4, not the
4 phi / (pi d0^2) of equal disks of diameter d0). Every conversion between
phi and n of the mixture goes through :func:`mean_disk_area`: n here, and the
packings' box of an even number N of disks, L^2 = N mean_disk_area / phi (an
odd N holds one small disk more than large ones, so its box is of those
disks' own area, pi (N//2 dL^2 + (N - N//2) dS^2) / (4 phi)).
"""
import numpy as np

from . import _checks

#: The paper's diameter ratio dL / dS.
RATIO = 1.4


def diameters(ratio=RATIO):
    """(dL, dS) with dL / dS = ratio and mean diameter (dL + dS) / 2 = 1."""
    ratio = _checks.real("ratio", ratio, low=1.0)
    small = 2.0 / (1.0 + ratio)
    return ratio * small, small


def mean_disk_area(ratio=RATIO):
    """Mean disk area (d0^2) of the 50:50 mixture: pi (dL^2 + dS^2) / 8."""
    large, small = diameters(ratio)
    return np.pi * (large ** 2 + small ** 2) / 8.0


def number_density(phi, ratio=RATIO):
    """Disk centres per area (1/d0^2) of a 50:50 mixture at area fraction
    ``phi`` (a number or an array): phi / :func:`mean_disk_area`, that is
    8 phi / (pi (dL^2 + dS^2))."""
    area = mean_disk_area(ratio)
    phi = _checks.numeric("phi", phi)
    return phi / area if phi.ndim else float(phi) / area
