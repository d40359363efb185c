"""Parameters of a run, from TOML or a dict, validated: RunConfig, what
every run's config shares (pykolm.runs.shear_config builds on it), and
KolmogorovConfig, a Kolmogorov-flow run's.

Every error is a ConfigError whose message is one line naming the key and
what is accepted (the CLI prints it and exits with status 2).
"""
import copy
import dataclasses
import functools
import json
import math
import numbers
import os
import tomllib
from dataclasses import dataclass, field

from .. import _validate
from ..engine.flows import check_wavelength


class ConfigError(ValueError):
    """A configuration key is unknown, of the wrong type or out of range."""


# what a run holds per disk, rounded up: the engine and its list (~175 B,
# benchmarks/RESULTS.md), the State copies and FIRE's work arrays
RUN_BYTES_PER_DISK = 512


def _physical_memory():
    """Bytes of physical memory, or None where the system does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return None


def config_key(default, unit, meaning):
    """A field of a run config: its default, unit and meaning (the rows of
    config_keys: the commands' --help and the docs' key tables)."""
    return field(default=default, metadata=dict(unit=unit, meaning=meaning))


# unit and meaning of the keys every run has (run_key)
RUN_KEYS = {
    "N": ("1", "number of disks, a 50:50 mixture of large and small"),
    "phi": ("1", "area fraction pi (dL^2 + dS^2) N / (8 L^2), 0 < phi < 1"),
    "ratio": ("1", "diameter ratio dL/dS >= 1"),
    "seed": ("1", "seed of the random packing (>= 0)"),
    "fire_ftol": ("k d0", "FIRE tolerance on the largest force on a disk"),
    "threads": ("1", "OpenMP threads (unset: OMP_NUM_THREADS or all cores; --threads overrides it)"),
    "skin": ("d0", 'Verlet-list skin, or "auto" (adapted to the flow); the trajectory does not depend on it'),
    "checkpoint_every": ("steps", "steps between checkpoints (unset: about 1% of the run)"),
    "output": ("path", "output directory (~ expanded; --output overrides it)"),
}


def run_key(name, default):
    """A field of a run config for a key every run has (RUN_KEYS), with
    this run's default."""
    return config_key(default, *RUN_KEYS[name])


class RunConfig:
    """What the config dataclasses of every run (frozen, fields made by
    config_key) share: each value is checked as it is set (check_value, the
    class's rule per key, then _check_together, the rules between keys); the
    keys N, phi and ratio of a random packing; the dict and TOML forms.

    A subclass defines check_value(key, value) as a staticmethod (the value
    checked, or a ConfigError naming the key) and may extend _check_together.
    """

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, self.check_value(f.name, getattr(self, f.name)))
        self._check_together()

    def replace(self, **changes):
        """A copy with `changes`, of which only these values (and the rules
        between keys) are checked: the others were checked when this config
        was made."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ConfigError(f"unknown config key {unknown[0]!r}: accepted keys are {', '.join(sorted(names))}")
        new = copy.copy(self)
        if changes.keys() & {"N", "phi", "ratio"}:   # the cached lengths are of other values
            for cached in ("box_length", "largest_diameter"):
                new.__dict__.pop(cached, None)
        for k, v in changes.items():
            object.__setattr__(new, k, self.check_value(k, v))
        new._check_together()
        return new

    def _check_together(self):
        """The box of N disks at phi and ratio must exceed twice the largest
        diameter (the minimum-image convention of the neighbour list)."""
        L = self.box_length
        largest = self.largest_diameter
        if not L > 2 * largest:
            raise ConfigError(
                f"N={self.N}: too few disks at phi={self.phi} (the box, L={L:.4g}, must exceed twice "
                f"the largest diameter, {2 * largest:.4g}, for the minimum-image convention): "
                f"expected N >= {self.smallest_N()}")

    def check_new_run(self):
        """What a new run needs beyond a readable config: n_blocks >= 4 (the
        steady-state check's trend needs its error; readable configs may
        hold 2, of runs that still resume)."""
        if self.n_blocks < 4:
            raise ConfigError(f"n_blocks={self.n_blocks}: expected at least 4 (the steady-state "
                              "check fits a trend over the blocks and needs its error)")

    @functools.cached_property
    def box_length(self):
        """L of the packing (pykolm.engine.packing.box_length), computed once per config."""
        from ..engine.packing import box_length
        return box_length(self.N, self.phi, self.ratio)

    def relaxed_packing(self):
        """The run's starting configuration: a random packing of (N, phi,
        ratio, seed) relaxed by FIRE to fire_ftol with the run's skin. Returns
        (State, FIRE's record: fire_converged, fire_steps, fire_max_force,
        fire_energy)."""
        from ..engine.minimize import fire_minimize
        from ..engine.packing import random_packing
        fire = fire_minimize(random_packing(self.N, self.phi, ratio=self.ratio, seed=self.seed),
                             ftol=self.fire_ftol, skin=self.skin)
        return fire.state, dict(fire_converged=fire.converged, fire_steps=fire.steps,
                                fire_max_force=fire.max_force, fire_energy=fire.energy)

    @functools.cached_property
    def largest_diameter(self):
        """dL, or dS for a single disk (the first N // 2 disks are large)."""
        from ..engine.packing import diameters
        large, small = diameters(self.ratio)
        return large if self.N >= 2 else small

    def smallest_N(self):
        """The fewest disks (at least 2) whose box at this phi and ratio exceeds
        twice the large diameter, as the neighbour list needs."""
        from ..engine.packing import box_length, diameters
        large, small = diameters(self.ratio)
        n = max(2, math.floor(32 * self.phi * large ** 2 / (math.pi * (large ** 2 + small ** 2))))
        while not box_length(n, self.phi, self.ratio) > 2 * large:
            n += 1
        return n

    def to_dict(self, without=()):
        """The keys whose value is set (not None), but those in `without`."""
        d = dataclasses.asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v   # windows as TOML arrays
                for k, v in d.items() if v is not None and k not in without}

    @classmethod
    def from_dict(cls, data):
        """The config of a table of keys (a dict); an unknown key or a bad
        value raises ConfigError."""
        if not isinstance(data, dict):
            raise ConfigError(f"config must be a table of keys, got {type(data).__name__}")
        names = {f.name for f in dataclasses.fields(cls)}
        for key in data:
            if key not in names:
                raise ConfigError(f"unknown config key {key!r}: accepted keys are {', '.join(sorted(names))}")
        return cls(**data)

    @classmethod
    def from_toml(cls, path):
        """The config of the TOML file at `path` (read_toml, then from_dict)."""
        return cls.from_dict(read_toml(path))

    def to_toml(self, without=()):
        """to_dict as TOML text, one `key = value` line a key."""
        return "".join(f"{k} = {toml_value(v)}\n" for k, v in self.to_dict(without).items())


@dataclass(frozen=True)
class KolmogorovConfig(RunConfig):
    """A Kolmogorov-flow run (units d0, t0 = eta/k). Each key's meaning,
    unit and default: config_keys(KolmogorovConfig) (docs/config.md). Keys left at None
    take the default the table describes."""

    N: int = run_key("N", 4096)
    phi: float = run_key("phi", 0.82)
    ratio: float = run_key("ratio", 1.4)
    amplitude: float = config_key(1e-3, "d0/t0", "forcing amplitude A > 0 of u = A sin(q_n y)")
    mode: int = config_key(2, "1", "wave number index n >= 1 of q_n = 2 pi n / L (the wavelength L/n "
                           "must be at least two disk diameters)")
    dt: float = config_key(0.1, "t0", "Euler time step")
    seed: int = run_key("seed", 0)
    window: tuple = config_key((20.0, 50.0), "A t / d0",
                               "averaging window [start, end]: the transient before start is discarded; "
                               "its edges round to whole blocks of n_blocks * sample_every steps (by at "
                               "most 5% of the window)")
    bin_width: float | None = config_key(None, "d0", "profile bin width (unset: min(1, wavelength/16)); "
                                         "at most wavelength/4")
    output: str = run_key("output", "kolmogorov-run")
    sample_every: int = config_key(10, "steps", "steps between samples of the profiles and time series")
    checkpoint_every: int | None = run_key("checkpoint_every", None)
    n_blocks: int = config_key(10, "1", "blocks of the window, for standard errors and the steady-state "
                               "check's trend (>= 4 for a new run; each should outlast the "
                               "correlation time)")
    fire_ftol: float = run_key("fire_ftol", 1e-12)
    threads: int | None = run_key("threads", None)
    skin: float | str = run_key("skin", "auto")
    derivative: str = config_key("spectral", "-", 'how shear_rate = dv_x/dy is taken: "spectral" (FFT '
                                 'of the periodic profile) or "central" (second-order '
                                 "finite differences)")

    @staticmethod
    def check_value(key, value):
        """`value` of `key` checked by a Kolmogorov run's rules (check_value)."""
        return check_value(key, value)

    def _check_together(self):
        """The rules between keys."""
        if self.window[1] <= self.window[0]:
            raise ConfigError(f"window={list(self.window)}: expected [start, end] with end > start >= 0")
        super()._check_together()
        L = self.box_length
        if self.bin_width is not None and self.bin_width > L / 2:
            raise ConfigError(f"bin_width={self.bin_width}: expected a number in (0, L/2 = {L / 2:.4g}]")

    def check_new_run(self):
        """What a new run needs beyond a readable config (results and
        checkpoints of runs outside these limits still load and resume)."""
        super().check_new_run()
        L = self.box_length
        try:
            check_wavelength(self.mode, L)
        except ValueError as exc:
            raise ConfigError(f"{exc} at N={self.N}") from None
        if self.n_bins > self.N:
            width = (f"bin_width={self.bin_width}" if self.bin_width is not None
                     else f"N={self.N} (the default bin width, {L / self.n_bins:.4g} at mode={self.mode})")
            raise ConfigError(f"{width}: {self.n_bins} bins for {self.N} disks: expected at most one "
                              f"bin per disk (bin_width >= {L / self.N:.4g}, or more disks)")
        memory = _physical_memory()
        if memory and RUN_BYTES_PER_DISK * self.N > memory:
            raise ConfigError(f"N={self.N}: a run needs about {RUN_BYTES_PER_DISK * self.N / 2**30:.3g} "
                              f"GiB, more than this machine's {memory / 2**30:.3g} GiB")
        self._check_series(memory)
        # the profiles' Fourier amplitudes at q_n and the shear rate need at
        # least 4 bins per wavelength (2 give c_n = 0 and a residual of 1)
        widest = L / self.mode / 4
        if self.bin_width is not None and self.bin_width > widest:
            raise ConfigError(f"bin_width={self.bin_width}: expected a number in (0, L/(4 mode) = "
                              f"{widest:.4g}]: at least 4 bins per wavelength")
        # the blocks tile the window in whole units of n_blocks * sample_every
        # steps, so its edges round to those; by more than 5% of the window the
        # profiles would average over other times than asked (a start rounded
        # to 0 takes in the transient)
        asked = [w * self.steps_per_strain for w in self.window]
        start, end = self.window_steps
        unit = self.n_blocks * self.sample_every
        if max(abs(start - asked[0]), abs(end - asked[1])) > 0.05 * (asked[1] - asked[0]):
            raise ConfigError(
                f"window={list(self.window)}: steps {asked[0]:.6g} .. {asked[1]:.6g}, which blocks "
                f"of n_blocks * sample_every = {unit} steps cover only as {start} .. {end}: "
                "expected a window of many such units, its edges within 5% (a longer window, "
                "or a smaller sample_every or n_blocks)")

    def _check_series(self, memory):
        """The time series of the whole run is kept in memory (and written to
        result.h5): one row of SERIES_COLUMNS every sample_every steps."""
        from .._core import SERIES_COLUMNS
        end = self.window[1] * self.steps_per_strain
        rows = end / self.sample_every + 2
        need = 8.0 * len(SERIES_COLUMNS) * rows + RUN_BYTES_PER_DISK * self.N
        if not end < 2 ** 62:
            raise ConfigError(f"window={list(self.window)}, amplitude={self.amplitude}, dt={self.dt}: "
                              f"the run would take {end:.3g} steps, more than 2^62")
        if memory and need > memory:
            raise ConfigError(
                f"window={list(self.window)}: the run's time-series buffer ({rows:.3g} samples of "
                f"{len(SERIES_COLUMNS)} numbers, one every sample_every={self.sample_every} steps "
                f"over {end:.3g} steps) needs {need / 2**30:.3g} GiB with the disks, more than this "
                f"machine's {memory / 2**30:.3g} GiB: expected a shorter window or a larger "
                "sample_every, amplitude or dt")

    @property
    def n_bins(self):
        """Bins along y: width bin_width, or min(1, wavelength/16) by default."""
        L = self.box_length
        width = self.bin_width if self.bin_width is not None else min(1.0, L / self.mode / 16.0)
        return max(2, int(round(L / width)))

    @property
    def steps_per_strain(self):
        """Steps per unit of A t / d0."""
        return 1.0 / (self.amplitude * self.dt)

    @property
    def window_steps(self):
        """(first, last) step of the averaging window, multiples of n_blocks * sample_every."""
        unit = self.n_blocks * self.sample_every
        start = int(round(self.window[0] * self.steps_per_strain / unit)) * unit
        end = int(round(self.window[1] * self.steps_per_strain / unit)) * unit
        return start, max(end, start + unit)

    @property
    def checkpoint_interval(self):
        """Steps between checkpoints: checkpoint_every, or about 1% of the run
        in whole sample intervals."""
        if self.checkpoint_every is not None:
            return self.checkpoint_every
        total = self.window_steps[1]
        return max(self.sample_every, int(math.ceil(total / 100 / self.sample_every)) * self.sample_every)


def read_toml(path):
    """The table of a TOML config file; a missing, undecodable or invalid
    file is a ConfigError naming it."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config file {str(path)!r} does not exist") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"config file {str(path)!r} is not UTF-8 text ({exc.reason} at byte "
                          f"{exc.start}): TOML files are UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {str(path)!r} is not valid TOML: {exc}") from None


def toml_value(v):
    """A config value as TOML: strings quoted and escaped (JSON's escapes are
    TOML's; characters beyond ASCII as themselves, since JSON would write those
    outside the BMP as surrogate pairs, which TOML refuses; DEL, which JSON
    leaves alone, escaped), windows as arrays of floats, numbers as Python
    writes them."""
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"
    return repr(v)


# key: (kind, low, high, low_open, nullable); high ends are open
_RULES = {
    "N": ("int", 1, None, False, False),
    "phi": ("real", 0.0, 1.0, True, False),
    "ratio": ("real", 1.0, None, False, False),
    "amplitude": ("real", 0.0, None, True, False),
    "mode": ("int", 1, None, False, False),
    "dt": ("real", 0.0, None, True, False),
    "seed": ("int", 0, None, False, False),
    "bin_width": ("real", 0.0, None, True, True),
    "sample_every": ("int", 1, None, False, False),
    "checkpoint_every": ("int", 1, None, False, True),
    "n_blocks": ("int", 2, None, False, False),
    "fire_ftol": ("real", 0.0, None, True, False),
    "threads": ("int", 1, _validate.MAX_THREADS, False, True),
    "skin": ("skin", None, None, False, False),
}


def check_value(key, value):
    """`value` of config key `key` checked by the rules of a Kolmogorov run's
    keys, which every run shares for the keys it has (N, phi, ..., output,
    window as [start, end] numbers >= 0); a bad value raises a one-line
    ConfigError naming the key, the value and what is accepted."""
    if key == "output":
        if not isinstance(value, str) or not value or "\0" in value:
            raise ConfigError(f"output={value!r}: expected a non-empty directory path string "
                              "(without NUL characters)")
        return os.path.expanduser(value)  # "~/runs/a" as a shell would take it
    if key == "derivative":
        if value not in ("spectral", "central"):
            raise ConfigError(f"derivative={value!r}: expected 'spectral' or 'central'")
        return value
    if key == "window":
        ok = (isinstance(value, (list, tuple)) and len(value) == 2
              and all(isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and v >= 0
                      for v in value))
        if not ok:
            raise ConfigError(f"window={value!r}: expected two numbers [start, end] (units A t / d0), 0 <= start < end")
        return (float(value[0]), float(value[1]))
    kind, low, high, low_open, nullable = _RULES[key]
    if value is None and nullable:
        return None
    try:
        if kind == "int":
            return _validate.positive_int(key, value, minimum=low,
                                          maximum=_validate.INT64_MAX if high is None else high)
        if kind == "skin":
            return _validate.skin(value)
        return _validate.real(key, value, low=low, high=high, low_open=low_open, high_open=True)
    except (TypeError, ValueError) as exc:
        raise ConfigError(str(exc)) from None


def config_keys(cls):
    """(key, default as TOML or "unset", unit, meaning) of every key of the
    run config class `cls` (KolmogorovConfig, ShearConfig), from its fields."""
    return [(f.name, "unset" if f.default is None else toml_value(f.default), f.metadata["unit"],
             f.metadata["meaning"]) for f in dataclasses.fields(cls)]


def config_reference():
    """docs/config.md: the table of every config key, made from the
    KolmogorovConfig class (tests/test_cli.py checks that the page equals it)."""
    rows = [f"| `{k}` | `{d}` | {u} | {m} |" for k, d, u, m in config_keys(KolmogorovConfig)]
    return "\n".join([
        "# Configuration keys",
        "",
        "A Kolmogorov run (`pykolm run CONFIG.toml`, `pykolm.run_kolmogorov(config)`) takes these",
        "keys, all optional, from a TOML file or a dict; a key left out takes its default (`unset`:",
        "the rule the meaning gives). Units: d0 = (dL + dS)/2, t0 = eta/k, k = eta = 1",
        "(see [running.md](running.md)). Bad keys and values are refused by name before",
        "anything is written.",
        "",
        "| key | default | unit | meaning |",
        "|---|---|---|---|",
        *rows,
        "",
        "This page is generated from the `KolmogorovConfig` class (its fields' metadata), as is",
        "the key list of `pykolm run --help`; after changing a key, regenerate it with",
        "",
        "```text",
        "python -c \"import pykolm.runs.config as c; print(c.config_reference(), end='')\" > docs/config.md",
        "```",
        "",
    ])
