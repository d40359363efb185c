"""A small numpy/scipy reference of the pykolm model (DESIGN.md section 1).

Used by check_lammps_model.py to show, independently of pykolm, that the LAMMPS input of
lammps_driver.py computes the same equations (forcing sign, sin argument, the k = 0.5
harmonic/cut convention), and by bench_throughput.py for the minimum-image comparison.
Not fast: pairs from scipy's periodic cKDTree each step.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

D_LARGE = 2.8 / 2.4
D_SMALL = 2.0 / 2.4


def box_length(n: int, phi: float) -> float:
    """L = sqrt(pi (dL^2 + dS^2) N / (8 phi)) (50:50 mixture, mean diameter 1)."""
    return float(np.sqrt(np.pi * (D_LARGE**2 + D_SMALL**2) * n / (8.0 * phi)))


def random_config(n: int, phi: float, seed: int = 0):
    """Uniform random positions in [0, L)^2, half small / half large (alternating)."""
    rng = np.random.default_rng(seed)
    L = box_length(n, phi)
    radii = np.where(np.arange(n) % 2 == 0, D_SMALL / 2, D_LARGE / 2)
    pos = rng.uniform(0.0, L, size=(n, 2))
    return pos, radii, L


def min_image(d: np.ndarray, L: float) -> np.ndarray:
    return d - L * np.round(d / L)


def forces(pos: np.ndarray, radii: np.ndarray, L: float, k: float = 1.0):
    """Harmonic contact forces f_ij = k (Ri + Rj - r_ij) n_ij, and the energy."""
    p = np.mod(pos, L)
    p[p >= L] -= L  # np.mod can return L for tiny negatives
    tree = cKDTree(p, boxsize=L)
    pairs = tree.query_pairs(2.0 * radii.max(), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = min_image(p[i] - p[j], L)
    r = np.sqrt((d * d).sum(axis=1))
    ov = radii[i] + radii[j] - r
    m = ov > 0
    i, j, d, r, ov = i[m], j[m], d[m], r[m], ov[m]
    fp = k * ov / r
    fij = d * fp[:, None]
    f = np.zeros_like(p)
    for c in range(2):
        f[:, c] = np.bincount(i, fij[:, c], minlength=len(p)) - np.bincount(j, fij[:, c], minlength=len(p))
    return f, 0.5 * k * float((ov * ov).sum())


def euler(pos, radii, L, steps, *, amplitude=1e-3, mode=2, dt=0.1, eta=1.0):
    """x(t+dt) = x + dt (u(x) + F(x)/eta), u = (A sin(2 pi n y / L), 0). Unwrapped output."""
    x = np.array(pos, dtype=np.float64)
    q = 2.0 * np.pi * mode / L
    for _ in range(steps):
        f, _ = forces(x, radii, L)
        v = f / eta
        v[:, 0] += amplitude * np.sin(q * x[:, 1])
        x += dt * v
    return x


def relax(pos, radii, L, steps=2000, dt=0.1):
    """Crude steepest descent (the Euler step with A = 0): enough for a test configuration."""
    x = euler(pos, radii, L, steps, amplitude=0.0, dt=dt)
    return np.mod(x, L)


def max_min_image_diff(a: np.ndarray, b: np.ndarray, L: float) -> float:
    return float(np.abs(min_image(np.asarray(a) - np.asarray(b), L)).max())
