"""GSD snapshots (HOOMD schema, 2D) that OVITO and freud read."""
import numpy as np

from .atomic import atomic_path


def hoomd_positions(state):
    """Positions (N, 2) in float32 inside HOOMD's tilted box [L, L, 0, xy] with
    xy = offset / L: -L/2 <= y < L/2 and -L/2 <= x - xy y < L/2 (the box
    vectors (L, 0) and (offset, L) are pykolm's images)."""
    L, xy = state.L, state.shear_offset / state.L
    c = state.positions - L / 2   # a translation: distances and images unchanged
    c[:, 0] -= L * np.floor((c[:, 0] - xy * c[:, 1]) / L + 0.5)
    pos = c.astype(np.float32)
    # float32 rounding (of the positions, and of L and xy as the file stores
    # them) can put a disk on an upper edge or just outside a lower one: move
    # it the few ulps (~1e-7 L) back in
    Lf, xyf = float(np.float32(L)), float(np.float32(xy))
    for _ in range(16):
        x, y = pos[:, 0].astype(np.float64), pos[:, 1].astype(np.float64)
        frac = (x - xyf * y) / Lf
        moves = ((1, y >= Lf / 2, -np.inf), (1, y < -Lf / 2, np.inf),
                 (0, frac >= 0.5, -np.inf), (0, frac < -0.5, np.inf))
        if not any(out.any() for _, out, _ in moves):
            return pos
        for axis, out, towards in moves:
            pos[out, axis] = np.nextafter(pos[out, axis], np.float32(towards))
    raise RuntimeError("could not place the disks inside the GSD box in float32")


def write_snapshot(path, state, velocities, step=0):
    """One-frame GSD file: box [L, L, 0, xy, 0, 0] with xy = offset / L, z = 0,
    positions inside that (tilted) box centred on 0 (hoomd_positions), types
    'L' (large) and 'S' (small), diameters, velocities; written atomically."""
    import gsd.hoomd

    L = state.L
    frame = gsd.hoomd.Frame()
    frame.configuration.step = int(step)
    frame.configuration.dimensions = 2
    frame.configuration.box = [L, L, 0.0, state.shear_offset / L, 0.0, 0.0]
    n = state.N
    pos = np.zeros((n, 3), dtype=np.float32)
    pos[:, :2] = hoomd_positions(state)
    frame.particles.N = n
    frame.particles.position = pos
    large = state.radii >= state.radii.max() - 1e-12
    frame.particles.types = ["L", "S"]
    frame.particles.typeid = np.where(large, 0, 1).astype(np.uint32)
    frame.particles.diameter = (2 * state.radii).astype(np.float32)
    vel = np.zeros((n, 3), dtype=np.float32)
    vel[:, :2] = velocities
    frame.particles.velocity = vel
    with atomic_path(path) as tmp:
        with gsd.hoomd.open(str(tmp), "w") as traj:
            traj.append(frame)
