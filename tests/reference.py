"""Independent numpy references for the tests: all-pairs contacts summed over
every periodic / Lees-Edwards image, and an explicit Euler step."""
import numpy as np


def image_shifts(L, offset, reach=1):
    """(sx, sy) of the images of j: (x_j + kx L + ky offset, y_j + ky L)."""
    k = np.arange(-reach, reach + 1)
    kx, ky = np.meshgrid(k, k, indexing="ij")
    return (kx * L + ky * offset).ravel(), (ky * L).ravel()


def all_pairs(positions, radii, L, offset=0.0):
    """Forces (N,2), energy, n_contacts and the 2x2 stress (DESIGN.md signs)
    by brute force over all pairs and all images within one box."""
    pos = np.asarray(positions, dtype=float)
    n = len(pos)
    forces = np.zeros((n, 2))
    energy = 0.0
    contacts = 0
    sxx = sxy = syy = 0.0
    sx, sy = image_shifts(L, offset)
    for i in range(n):
        dx = pos[i, 0] - (pos[:, 0][:, None] + sx[None, :])
        dy = pos[i, 1] - (pos[:, 1][:, None] + sy[None, :])
        r = np.hypot(dx, dy)
        s = (radii[i] + radii)[:, None] * np.ones_like(r)
        mask = (r < s) & (r > 0)
        ov = np.where(mask, s - r, 0.0)
        fr = np.where(mask, ov / np.where(mask, r, 1.0), 0.0)
        forces[i, 0] = np.sum(fr * dx)
        forces[i, 1] = np.sum(fr * dy)
        energy += 0.25 * np.sum(ov ** 2)
        contacts += np.count_nonzero(mask)
        sxx += 0.5 * np.sum(fr * dx * dx)
        sxy -= 0.5 * np.sum(fr * dx * dy)
        syy += 0.5 * np.sum(fr * dy * dy)
    stress = np.array([[sxx, sxy], [sxy, syy]]) / L ** 2
    return forces, energy, contacts // 2, stress


def euler_step(positions, radii, L, ux, dt, offset=0.0):
    """One explicit Euler step r += dt (u(r) + F), unwrapped."""
    forces = all_pairs(positions, radii, L, offset)[0]
    v = forces.copy()
    v[:, 0] += ux(positions[:, 1])
    return positions + dt * v, v
