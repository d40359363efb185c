"""Independent numpy references for the tests: all-pairs contacts summed over
every periodic / Lees-Edwards image, and an explicit Euler step."""
import numpy as np

import pykolm


def assert_close_rel(got, want, rtol=1e-12, what=""):
    """max |got - want| <= rtol * max |want| (a relative error on the whole array)."""
    got, want = np.asarray(got, float), np.asarray(want, float)
    assert got.shape == want.shape, (what, got.shape, want.shape)
    scale = np.max(np.abs(want)) if want.size else 0.0
    err = np.max(np.abs(got - want)) if want.size else 0.0
    assert err <= rtol * scale, f"{what}: max error {err:.3e} > {rtol:.0e} * {scale:.3e}"


def image_shifts(L, offset, reach=1):
    """(sx, sy) of the images of j: (x_j + kx L + ky offset, y_j + ky L)."""
    k = np.arange(-reach, reach + 1)
    kx, ky = np.meshgrid(k, k, indexing="ij")
    return (kx * L + ky * offset).ravel(), (ky * L).ravel()


def all_pairs(positions, radii, L, offset=0.0, rows=None):
    """Forces (N,2), energy, n_contacts and the 2x2 stress (DESIGN.md signs)
    by brute force over all pairs and all images within one box. With `rows`
    (indices) only those disks' forces are computed (the others stay 0, and
    the sums cover those disks' pairs only): a cheap check of a big system."""
    pos = np.asarray(positions, dtype=float)
    n = len(pos)
    forces = np.zeros((n, 2))
    energy = 0.0
    contacts = 0
    sxx = sxy = syy = 0.0
    sx, sy = image_shifts(L, offset)
    for i in range(n) if rows is None else rows:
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


def ux_of(flow, L):
    """The imposed velocity u_x(y) of a pykolm flow, written out."""
    if isinstance(flow, pykolm.KolmogorovFlow):
        return lambda y: flow.amplitude * np.sin(2 * np.pi * flow.mode * y / L)
    if isinstance(flow, pykolm.SimpleShear):
        return lambda y: flow.rate * y
    return lambda y: np.zeros_like(y)


def le_wrap(pos, L, off):
    """Wrap into [0, L)^2; each box crossed in y shifts x by -/+ off."""
    p = np.array(pos, dtype=float)
    ky = np.floor(p[:, 1] / L)
    p[:, 1] -= ky * L
    p[:, 0] -= ky * off
    p[:, 0] = np.mod(p[:, 0], L)
    p[p >= L] -= L
    return p


# --------------------------------------------------- neighbour-list checks
def last_step_velocities(sim):
    """The velocities the engine's last step moved by (v = u + F of the
    positions before it, from the step's own neighbour list), in user order."""
    e = sim._engine
    return np.column_stack(pykolm.engine.core.to_user_order(e, e.vx, e.vy))


def le_wrap_point(x, y, L, offset):
    return tuple(le_wrap([[x, y]], L, offset)[0])


def check_velocities(sim, before, velocities, what):
    """The velocities of a step from `before` must be those of brute-force
    contact forces there (v = u + F with eta = 1): a pair missing from the
    neighbour list would leave its force out. Returns the contact count."""
    f, _, nc, _ = all_pairs(before.positions, before.radii, before.L, before.shear_offset)
    u = ux_of(sim.flow, before.L)(before.positions[:, 1])
    want = f + np.column_stack([u, np.zeros(len(f))])
    # rounding of u + F and of the positions: ~1e-15 of the force scale; a
    # missed contact's force is its overlap, orders of magnitude above
    scale = max(np.max(np.abs(f)), 1e-3)
    np.testing.assert_allclose(velocities, want, rtol=0, atol=1e-9 * scale, err_msg=what)
    return nc


def step_and_check(sim, what):
    """One step, checked against brute force (check_velocities)."""
    before = sim.state
    sim.run(1)
    return check_velocities(sim, before, last_step_velocities(sim), what)


def check_before_rebuilds(sim, steps):
    """Run `steps` single steps and check, against brute force, the last step
    taken on each list before it was rebuilt (the list at its oldest).
    Returns the number of steps checked."""
    checked, last = 0, None
    for _ in range(steps):
        before, rebuilds = sim.state, sim.n_rebuilds
        sim.run(1)
        if sim.n_rebuilds > rebuilds and last is not None:
            check_velocities(sim, *last, f"step {sim.step - 1}, before a rebuild")
            checked += 1
        last = (before, last_step_velocities(sim))
    return checked


def rebuild_steps(sim, steps):
    """Run `steps` single steps; the (step, skin of the new list) of each one
    that rebuilt the list, steps counted from 0."""
    got = []
    for step in range(steps):
        rebuilds = sim.n_rebuilds
        sim.run(1)
        if sim.n_rebuilds > rebuilds:
            got.append((step, sim._engine.list_skin))
    return got
