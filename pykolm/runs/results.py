"""result.h5: the averaged profiles, block profiles, Fourier coefficients,
time series and final snapshot of a Kolmogorov run (HDF5, h5py), with the
units and meaning of every dataset as its attributes.

write_result writes a KolmogorovResult atomically; add_profiles adds
profiles (such as the local stress of the analysis, with attributes naming
the law that made it) to an existing result, atomically too, and
profile_attributes reads a profile's attributes back; load_result reads one back after checking that the datasets a result needs are there, of the
shapes they must have, and finite (one ValueError line naming the file and
the dataset otherwise). The parts every pykolm result file shares (the
run's attributes, described datasets, the final state, ResultReader's
checks on load) are here for the simple-shear result too (pykolm.runs.shear).
"""
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .atomic import atomic_path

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
# (units, meaning) of the final configuration in snapshot/
SNAPSHOT_FIELDS = {
    "positions": ("d0", "disk centres (x, y) in [0, L), in tag order"),
    "radii": ("d0", "disk radii"),
    "velocities": ("d0/t0", "v = u + F / eta of these positions"),
    "contact_i": ("1", "tag of the first disk of each contact"),
    "contact_j": ("1", "tag of the second disk of each contact"),
    "contact_overlap": ("d0", "Ri + Rj - r_ij of each contact"),
}
PROFILES = ("y", "y_edges", "v_x", "u", "shear_rate", "sigma_xy", "sigma_yy", "sigma_xx",
            "sigma_xy_mop", "phi", "number_density", "drag")
# mean velocities of the disks in a bin: NaN where a bin held no disk (in some block)
VELOCITIES = ("v_x", "u", "shear_rate")
FOURIER = ("v_x", "shear_rate", "sigma_xy", "sigma_yy", "phi")
SERIES = ("step", "time", "strain", "sigma_xx", "sigma_xy", "sigma_yy", "energy", "n_contacts")
ATTRIBUTES = ("config_json", "steady", "steady_details", "momentum_residual", "momentum_residual_mop")
HARMONICS_TEXT = ("rows m = 1, 2, 3 of c_m = (2/n) sum f(y) exp(-i m q_n y); columns real, imag; "
                  "NAME_err: the block standard error of |c_m| (blocks/ has the profiles to "
                  "propagate any other); NaN where the bins cannot resolve m q_n")


def describe(dataset, units, meaning):
    """Give an HDF5 dataset its `units` and `description` attributes."""
    dataset.attrs["units"] = units
    dataset.attrs["description"] = meaning


def _describe(dataset, name, kind="", table=FIELDS):
    """The units and meaning of a dataset of `table` (`kind`: what it is of it)."""
    if name in table:
        units, meaning = table[name]
        describe(dataset, units, kind + meaning)


def write_attributes(f, result, parameters, **more):
    """The file attributes of a run's result: `parameters` (name -> value),
    result.metadata (a key that repeats a config key is refused), the
    pykolm version, units, config_json (the config's to_dict), the steady
    verdict (steady, steady_details) and `more`."""
    from .._version import __version__
    clash = set(result.config.__dataclass_fields__) & set(result.metadata)
    if clash:  # a metadata key would overwrite a parameter in the file's attributes
        raise ValueError(f"result metadata repeats config keys {sorted(clash)}")
    for k, v in parameters.items():
        f.attrs[k] = v
    for k, v in result.metadata.items():
        f.attrs[k] = v
    f.attrs.setdefault("pykolm_version", __version__)
    f.attrs["units"] = UNITS
    f.attrs["config_json"] = json.dumps(result.config.to_dict())
    f.attrs["steady"] = bool(result.steady["steady"])
    f.attrs["steady_details"] = result.steady["details"]
    for k, v in more.items():
        f.attrs[k] = v


def write_state(group, state, **arrays):
    """The State `state` (positions, radii; attributes L, shear_offset) and
    `arrays` (name -> array, of SNAPSHOT_FIELDS) into the HDF5 group, each
    dataset described."""
    group.attrs["L"] = state.L
    group.attrs["shear_offset"] = state.shear_offset
    group.attrs["units"] = "L, shear_offset: d0"
    for k, v in dict(positions=state.positions, radii=state.radii, **arrays).items():
        group[k] = v
        _describe(group[k], k, table=SNAPSHOT_FIELDS)


@dataclass
class KolmogorovResult:
    """Averaged profiles and diagnostics of a Kolmogorov-flow run.

    profiles / errors: dicts of arrays on the bin centres `profiles['y']`
    (standard errors from block averages); 'y_edges' and 'sigma_xy_mop' are on
    the lower bin edges. fourier: name -> complex coefficients c_m at m q_n,
    m = 1..3 (A sin(q y) gives c_1 = -i A). series: global time series
    ('step' integer). steady: {'steady': bool, 'details': str}.
    momentum_residual(_mop): see pykolm.runs.profiles.momentum_residual. metadata:
    version, seed, timings...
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
    # Fourier errors and the steady check are made of (None for results
    # that do not hold blocks/)
    blocks: dict = None


def write_result(path, result):
    """result.h5 of `result`, written atomically. File attributes: every
    parameter whose value is set (a parameter left at its default None, such
    as bin_width, has no attribute: the values it led to, such as n_bins, are
    metadata), the metadata, units, the steady verdict and the residuals."""
    import h5py

    config = result.config.to_dict()   # without the keys left at None
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        write_attributes(f, result, config, momentum_residual=result.momentum_residual,
                         momentum_residual_mop=result.momentum_residual_mop)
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
        g.attrs["harmonics"] = HARMONICS_TEXT
        for k, v in result.fourier.items():
            g[k] = np.column_stack([v.real, v.imag])
            _describe(g[k], k, "Fourier coefficients c_m of: ")
            g[k + "_err"] = result.fourier_err[k]
            _describe(g[k + "_err"], k, "block standard error of |c_m| of: ")
        g = f.create_group("series")
        for k, v in result.series.items():
            g[k] = v
            _describe(g[k], k, "" if k in ("step", "time", "strain") else "of the whole box: ")
        if result.final_state is not None:
            ci, cj, ov = result.contacts
            write_state(f.create_group("snapshot"), result.final_state, velocities=result.final_velocities,
                        contact_i=ci, contact_j=cj, contact_overlap=ov)


def add_profiles(path, profiles, attributes=None):
    """Add the profiles `profiles` (name -> (values, units, description), one
    value per bin) to the result file at `path`, replacing those of the same
    names and keeping everything else; `attributes` (name -> {attribute:
    value}, names of `profiles`) gives those datasets more attributes (such
    as what made them). The file is rebuilt under a temporary name and
    renamed into place, so an interrupted call leaves the old file, and the
    same profiles added again give the same file. A name of the profiles
    every result holds (PROFILES, with or without _err) is refused, as is a
    profile of another length than profiles/y."""
    import h5py

    path = Path(path)
    refusal = f"cannot add profiles to {str(path)!r}"
    attributes = {} if attributes is None else dict(attributes)
    for name in profiles:
        if not isinstance(name, str) or not name or "/" in name:
            raise ValueError(f"{refusal}: profile name {name!r} is invalid: expected a dataset name")
        if name.removesuffix("_err") in PROFILES:
            raise ValueError(f"{refusal}: {name!r} is a measured profile of every result: expected "
                             "the name of a profile to add")
    for name in attributes:
        if name not in profiles:
            raise ValueError(f"{refusal}: attributes of {name!r}, which is not a profile added: "
                             f"expected one of {sorted(profiles)}")
    with open_result(path, refusal) as src:
        check = ResultReader(refusal)
        n_bins = len(check.dataset(src, "profiles/y", (None,)))
        arrays = {}
        for name, (values, units, meaning) in profiles.items():
            v = np.asarray(values, dtype=float)
            if v.shape != (n_bins,):
                raise ValueError(f"{refusal}: profile {name!r} has shape {v.shape}, expected "
                                 f"({n_bins},) (one value per bin)")
            arrays[name] = (v, units, meaning)
        with atomic_path(path) as tmp, h5py.File(tmp, "w") as dst:
            dst.attrs.update(src.attrs)
            for key in src:
                if key != "profiles":
                    src.copy(src[key], dst, key)
            g = dst.create_group("profiles")
            g.attrs.update(src["profiles"].attrs)
            for key in src["profiles"]:
                if key not in arrays:
                    src.copy(src["profiles"][key], g, key)
            for name, (v, units, meaning) in arrays.items():
                g[name] = v
                describe(g[name], units, meaning)
                g[name].attrs.update(attributes.get(name, {}))


def profile_attributes(path, name):
    """The attributes of dataset profiles/NAME of the result file at `path`
    as plain Python values ({} where the file has no such profile)."""
    refusal = f"cannot read {str(Path(path))!r} as a pykolm result"
    with open_result(path, refusal) as f:
        if f"profiles/{name}" not in f:
            return {}
        return plain_attributes(f[f"profiles/{name}"].attrs)


def plain_attributes(attrs, skip=()):
    """HDF5 attributes as plain Python values (arrays as lists, numpy scalars
    as numbers), but the names in `skip`."""
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v.item() if isinstance(v, np.generic) else v)
            for k, v in attrs.items() if k not in skip}


def load_result(path):
    """Read a result.h5 written by run_kolmogorov into a KolmogorovResult.

    A file that is not HDF5, an HDF5 file that is not a pykolm result, a
    missing or misshapen dataset and non-finite values where a result has
    none are refused with one ValueError line naming the file and the
    dataset. Profiles of mean velocities (v_x, u, shear_rate) are NaN where a
    bin held no disk in some block, and accepted so only when the blocks
    show such a bin (or the file holds no blocks/).
    """
    refusal = f"cannot read {str(Path(path))!r} as a pykolm result"
    with open_result(path, refusal) as f:
        return _read(f, ResultReader(refusal))


def open_result(path, refusal):
    """The HDF5 file at `path`, open for reading: FileNotFoundError where
    there is none, a ValueError line `refusal: ...` where it is not HDF5."""
    import h5py

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"result file {str(path)!r} does not exist")
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"{refusal}: it is not an HDF5 file ({' '.join(str(exc).split())})") from None


class ResultReader:
    """Reads the datasets and attributes of one result file, refusing damage
    by name: each failure is one ValueError line `refusal: what`."""

    def __init__(self, refusal):
        self.refusal = refusal

    def fail(self, what):
        raise ValueError(f"{self.refusal}: {what}")

    def dataset(self, f, name, shape=None, nan_ok=False):
        """The numbers of dataset `name`, of `shape` (None: any length on that
        axis) where given, finite (but NaN where nan_ok)."""
        import h5py
        if name not in f:
            self.fail(f"dataset '{name}' is missing (a damaged result)")
        d = f[name]
        if not isinstance(d, h5py.Dataset):
            self.fail(f"'{name}' is not a dataset (a damaged result)")
        v = d[()]
        if isinstance(v, np.generic):   # a scalar dataset
            v = np.asarray(v)
        if not isinstance(v, np.ndarray) or v.dtype.kind not in "biuf":
            self.fail(f"dataset '{name}' does not hold numbers")
        if shape is not None and (v.ndim != len(shape) or any(s is not None and s != n
                                                              for s, n in zip(shape, v.shape))):
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            self.fail(f"dataset '{name}' has shape {v.shape}, expected {want}")
        bad = np.isinf(v) if nan_ok else ~np.isfinite(v)
        if v.dtype.kind == "f" and bad.any():
            index = tuple(int(i) for i in np.argwhere(bad)[0])
            where = index if len(index) > 1 else index[0] if index else "()"
            self.fail(f"dataset '{name}' holds {float(v[index])!r} at {where} (a damaged result)")
        return v

    def attribute(self, f, name):
        """File attribute `name`; missing, it is refused."""
        if name not in f.attrs:
            self.fail(f"attribute '{name}' is missing (not a pykolm result, or a damaged one)")
        return f.attrs[name]

    def config(self, f, cls):
        """The run config (of class `cls`) of the file's config_json attribute."""
        from .config import ConfigError
        try:
            return cls.from_dict(json.loads(self.attribute(f, "config_json")))
        except (TypeError, ValueError) as exc:   # ConfigError and JSONDecodeError are ValueErrors
            kind = "a config that is not valid" if isinstance(exc, ConfigError) else "no JSON config"
            self.fail(f"attribute 'config_json' holds {kind} ({' '.join(str(exc).split())})")

    def steady(self, f):
        """The steady verdict of write_attributes: {'steady': bool, 'details': str}."""
        return dict(steady=bool(self.attribute(f, "steady")), details=str(self.attribute(f, "steady_details")))

    def metadata(self, f, skip):
        """The file attributes but the names in `skip`, as plain Python values."""
        return plain_attributes(f.attrs, skip)

    def state(self, f, group="snapshot"):
        """The State of write_state in `group`."""
        from ..engine.state import State
        positions = self.dataset(f, group + "/positions", (None, 2))
        g = f[group]
        return State(positions, self.dataset(f, group + "/radii", (len(positions),)),
                     g.attrs["L"], g.attrs["shear_offset"])


def _read(f, check):
    from .config import KolmogorovConfig
    if "profiles" not in f:
        check.fail("not a pykolm result: it has no 'profiles' group")
    config = check.config(f, KolmogorovConfig)
    blocks = None
    if "blocks" in f:
        blocks = {k: check.dataset(f, f"blocks/{k}", (None, None), nan_ok=k in VELOCITIES)
                  for k in f["blocks"]}
    n_bins = len(check.dataset(f, "profiles/y", (None,)))
    # NaN velocities need a bin without disks (in some block)
    empty = (blocks is None or "number_density" not in blocks
             or bool((blocks["number_density"] == 0).any()))
    prof, err = {}, {}
    for k in PROFILES:
        prof[k] = check.dataset(f, f"profiles/{k}", (n_bins,), nan_ok=empty and k in VELOCITIES)
        err[k] = check.dataset(f, f"profiles/{k}_err", (n_bins,), nan_ok=empty and k in VELOCITIES)
    for k in f["profiles"]:   # profiles added to the file (e.g. sigma_local for pykolm fit)
        base = k[:-4] if k.endswith("_err") else k
        if base not in PROFILES:
            (err if k.endswith("_err") else prof)[base] = check.dataset(f, f"profiles/{k}", (n_bins,),
                                                                        nan_ok=True)
    if blocks is not None:
        for k, v in blocks.items():
            if v.shape[1] != n_bins:
                check.fail(f"dataset 'blocks/{k}' has shape {v.shape}, expected (n_blocks, {n_bins})")
    fourier, fourier_err = {}, {}
    for k in FOURIER:   # NaN: a harmonic the bins cannot resolve
        c = check.dataset(f, f"fourier/{k}", (None, 2), nan_ok=True)
        fourier[k] = c[:, 0] + 1j * c[:, 1]
        fourier_err[k] = check.dataset(f, f"fourier/{k}_err", (len(c),), nan_ok=True)
    n_samples = len(check.dataset(f, "series/step", (None,)))
    series = {k: check.dataset(f, f"series/{k}", (n_samples,)) for k in SERIES}
    # files of pykolm 0.1.0 may store the steps as floats
    series["step"] = series["step"].astype(np.int64)
    for k in ATTRIBUTES:
        check.attribute(f, k)
    meta = check.metadata(f, set(config.__dataclass_fields__) | set(ATTRIBUTES))
    state = velocities = contacts = None
    if "snapshot" in f:
        g = "snapshot/"
        state = check.state(f)
        n = len(state.positions)
        velocities = check.dataset(f, g + "velocities", (n, 2))
        ci = check.dataset(f, g + "contact_i", (None,))
        contacts = (ci, check.dataset(f, g + "contact_j", (len(ci),)),
                    check.dataset(f, g + "contact_overlap", (len(ci),)))
    return KolmogorovResult(
        config=config, profiles=prof, errors=err, fourier=fourier, fourier_err=fourier_err,
        series=series, steady=check.steady(f),
        momentum_residual=float(f.attrs["momentum_residual"]),
        momentum_residual_mop=float(f.attrs["momentum_residual_mop"]), metadata=meta,
        final_state=state, final_velocities=velocities, contacts=contacts, blocks=blocks)
