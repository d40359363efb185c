"""Files: HDF5 results, GSD snapshots, checkpoints. Every file is written to a
temporary name in its directory and renamed into place, so a crash never
leaves a truncated file behind."""
import contextlib
import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

UNITS = "lengths d0 = (dL + dS)/2; times t0 = eta/k; stresses k (2D, force per length); eta = k = 1"
# (units, meaning) of each profile and series, written as the datasets' attributes
FIELDS = {
    "y": ("d0", "bin centres"),
    "y_edges": ("d0", "lower bin edges (where sigma_xy_mop is)"),
    "v_x": ("d0/t0", "mean v_x of the disks whose centres are in the bin"),
    "u": ("d0/t0", "mean imposed flow u(y_i) at those disks"),
    "shear_rate": ("1/t0", "d v_x / d y"),
    "sigma_xy": ("k", "shear stress, Irving-Kirkwood (Cauchy sign: > 0 where the shear rate is)"),
    "sigma_yy": ("k", "normal stress (pressure-like, > 0), Irving-Kirkwood"),
    "sigma_xx": ("k", "normal stress, Irving-Kirkwood"),
    "sigma_xy_mop": ("k", "shear stress on the plane y_edges by the method of planes"),
    "phi": ("1", "area fraction: disk area inside the bin / bin area"),
    "number_density": ("1/d0^2", "disk centres per area"),
    "drag": ("k/d0", "contact force density eta n (v_x - u) = d sigma_xy / dy; minus the reservoir drag"),
    "step": ("1", "step of the sample"),
    "time": ("t0", "time of the sample"),
    "strain": ("1", "A t / d0 of the sample"),
    "energy": ("k d0^2", "contact energy"),
    "n_contacts": ("1", "number of contacts"),
}


def _describe(dataset, name, kind=""):
    """The units and meaning of a profile or series (`kind`: what it is of it)."""
    if name in FIELDS:
        units, meaning = FIELDS[name]
        dataset.attrs["units"] = units
        dataset.attrs["description"] = kind + meaning


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path next to `path`; on success flush it to disk and
    rename it to `path` (with the permissions the umask gives a new file, not
    mkstemp's 0600), so that neither a crash nor a power loss leaves a
    truncated `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=_TEMPORARY.format(name=path.name, random=""),
                               suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        _fsync(tmp, os.O_RDONLY)
        os.replace(tmp, path)
        with contextlib.suppress(OSError):   # not every file system syncs directories
            _fsync(path.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


# atomic_path's temporary names, {random} made by mkstemp
_TEMPORARY = ".{name}.{random}"


def remove_leftovers(path):
    """Remove the temporary files of atomic_path(path) that a killed writer
    (SIGKILL, a power loss) left behind; nothing else may write `path`."""
    path = Path(path)
    for stale in path.parent.glob(_TEMPORARY.format(name=path.name, random="*") + ".tmp"):
        stale.unlink(missing_ok=True)


def _umask():
    """The process's umask, read without setting it where Linux tells it (the
    set-and-restore fallback briefly changes it for every thread)."""
    with contextlib.suppress(OSError, ValueError):
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    umask = os.umask(0o022)
    os.umask(umask)
    return umask


def _fsync(path, flags):
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@dataclass
class KolmogorovResult:
    """Averaged profiles and diagnostics of a Kolmogorov-flow run.

    profiles / errors: dicts of arrays on the bin centres `profiles['y']`
    (standard errors from block averages); 'y_edges' and 'sigma_xy_mop' are on
    the lower bin edges. fourier: name -> complex coefficients c_m at m q_n,
    m = 1..3 (A sin(q y) gives c_1 = -i A). series: global time series.
    steady: {'steady': bool, 'details': str}. momentum_residual(_mop): see
    pykolm.profiles.momentum_residual. metadata: version, seed, timings...
    """

    config: object
    profiles: dict
    errors: dict
    fourier: dict
    fourier_err: dict
    series: dict
    steady: dict
    momentum_residual: float
    momentum_residual_mop: float
    metadata: dict
    final_state: object = None
    final_velocities: np.ndarray = None
    contacts: tuple = field(default=None)
    # name -> (n_blocks, n_bins): each block's profile, what the errors,
    # Fourier errors and the steady check are made of (None before 0.1.0's
    # results recorded them)
    blocks: dict = None


def write_result(path, result):
    import h5py

    from ._version import __version__
    config = result.config.to_dict()
    clash = set(result.config.__dataclass_fields__) & set(result.metadata)
    if clash:  # a metadata key would overwrite a parameter in the file's attributes
        raise ValueError(f"result metadata repeats config keys {sorted(clash)}")
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        # every parameter, those left at their default None too (as "none"; the
        # values they led to, such as n_bins and threads_used, are metadata)
        for k in result.config.__dataclass_fields__:
            f.attrs[k] = config.get(k, "none")
        for k, v in result.metadata.items():
            f.attrs[k] = v
        f.attrs.setdefault("pykolm_version", __version__)
        f.attrs["units"] = UNITS
        f.attrs["steady"] = bool(result.steady["steady"])
        f.attrs["steady_details"] = result.steady["details"]
        f.attrs["momentum_residual"] = result.momentum_residual
        f.attrs["momentum_residual_mop"] = result.momentum_residual_mop
        f.attrs["config_json"] = json.dumps(config)
        g = f.create_group("profiles")
        for k, v in result.profiles.items():
            g[k] = v
            _describe(g[k], k)
        for k, v in result.errors.items():
            g[k + "_err"] = v
            _describe(g[k + "_err"], k, "zero, exact: " if k in ("y", "y_edges")
                      else "block standard error of: ")
        if result.blocks is not None:
            g = f.create_group("blocks")
            g.attrs["layout"] = "(n_blocks, n_bins): the profiles of each block of the window, in order"
            for k, v in result.blocks.items():
                g[k] = v
                _describe(g[k], k, "per block: ")
        g = f.create_group("fourier")
        g.attrs["harmonics"] = ("rows m = 1, 2, 3 of c_m = (2/n) sum f(y) exp(-i m q_n y); columns real, "
                                "imag; NAME_err: the block standard error of |c_m| (blocks/ has the "
                                "profiles to propagate any other)")
        for k, v in result.fourier.items():
            g[k] = np.column_stack([v.real, v.imag])
            g[k + "_err"] = result.fourier_err[k]
        g = f.create_group("series")
        for k, v in result.series.items():
            g[k] = v
            _describe(g[k], k, "" if k in ("step", "time", "strain") else "of the whole box: ")
        if result.final_state is not None:
            g = f.create_group("snapshot")
            g["positions"] = result.final_state.positions
            g["radii"] = result.final_state.radii
            g["velocities"] = result.final_velocities
            g.attrs["L"] = result.final_state.L
            g.attrs["shear_offset"] = result.final_state.shear_offset
            ci, cj, ov = result.contacts
            g["contact_i"], g["contact_j"], g["contact_overlap"] = ci, cj, ov


def load_result(path):
    """Read a result.h5 written by run_kolmogorov into a KolmogorovResult."""
    import h5py

    from .config import KolmogorovConfig
    from .state import State
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"result file {str(path)!r} does not exist")
    with h5py.File(path, "r") as f:
        if "profiles" not in f:
            raise ValueError(f"{str(path)!r} is not a pykolm result: no 'profiles' group")
        config = KolmogorovConfig.from_dict(json.loads(f.attrs["config_json"]))
        prof = {k: f["profiles"][k][()] for k in f["profiles"] if not k.endswith("_err")}
        err = {k[:-4]: f["profiles"][k][()] for k in f["profiles"] if k.endswith("_err")}
        fourier = {k: f["fourier"][k][:, 0] + 1j * f["fourier"][k][:, 1]
                   for k in f["fourier"] if not k.endswith("_err")}
        fourier_err = {k[:-4]: f["fourier"][k][()] for k in f["fourier"] if k.endswith("_err")}
        series = {k: f["series"][k][()] for k in f["series"]}
        blocks = {k: f["blocks"][k][()] for k in f["blocks"]} if "blocks" in f else None
        skip = set(config.__dataclass_fields__) | {"config_json", "steady", "steady_details", "momentum_residual",
                                        "momentum_residual_mop"}
        meta = {k: (v.tolist() if isinstance(v, np.ndarray) else v.item() if isinstance(v, np.generic) else v)
                for k, v in f.attrs.items() if k not in skip}
        state = velocities = contacts = None
        if "snapshot" in f:
            g = f["snapshot"]
            state = State(g["positions"][()], g["radii"][()], g.attrs["L"], g.attrs["shear_offset"])
            velocities = g["velocities"][()]
            contacts = (g["contact_i"][()], g["contact_j"][()], g["contact_overlap"][()])
        return KolmogorovResult(
            config=config, profiles=prof, errors=err, fourier=fourier, fourier_err=fourier_err,
            series=series, steady=dict(steady=bool(f.attrs["steady"]), details=str(f.attrs["steady_details"])),
            momentum_residual=float(f.attrs["momentum_residual"]),
            momentum_residual_mop=float(f.attrs["momentum_residual_mop"]), metadata=meta,
            final_state=state, final_velocities=velocities, contacts=contacts, blocks=blocks)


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
    """One-frame GSD file (HOOMD schema, 2D) that OVITO and freud read:
    box [L, L, 0, xy, 0, 0] with xy = offset / L, z = 0, positions inside that
    (tilted) box centred on 0 (hoomd_positions), types 'L' (large) and 'S'
    (small), diameters, velocities."""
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


def write_checkpoint(path, arrays):
    """np.savez of a dict of arrays/scalars, atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)


def read_checkpoint(path):
    """The arrays of a checkpoint written by write_checkpoint; a damaged or
    foreign file raises ValueError naming it."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{str(path)!r} is not a readable checkpoint ({type(exc).__name__}: "
                         f"{exc})") from exc


def require_keys(data, keys, what):
    """ValueError naming the keys of `keys` that the checkpoint dict lacks."""
    missing = [k for k in keys if k not in data]
    if missing:
        raise ValueError(f"{what} lacks {', '.join(missing)} (not a pykolm checkpoint, or a "
                         "damaged one)")
