"""Parameters of a simple-shear run, from TOML or a dict, validated.

The keys shared with a Kolmogorov run (N, phi, ratio, dt, seed, n_blocks,
fire_ftol, threads, skin, checkpoint_every, output) are checked by
:mod:`pykolm.config`'s rules, so both runs accept and refuse the same
values with the same messages; every error is a one-line ConfigError.
"""
import dataclasses
import math
import numbers
from dataclasses import dataclass

from . import _validate
from .config import ConfigError, KolmogorovConfig, _check, _key, toml_value


@dataclass(frozen=True)
class ShearConfig:
    """A simple-shear run (units d0, t0 = eta/k). Each key's meaning, unit
    and default: config_keys() (docs/shear.md).

    The flow u = (rate y, 0) with Lees-Edwards images shears a FIRE-relaxed
    random packing; the strain window [start, end] of rate * t is sampled at
    `samples` steps spread evenly over it, in n_blocks blocks of equal size.
    """

    N: int = _key(1024, "1", "number of disks, a 50:50 mixture of large and small")
    phi: float = _key(0.82, "1", "area fraction pi (dL^2 + dS^2) N / (8 L^2), 0 < phi < 1")
    ratio: float = _key(1.4, "1", "diameter ratio dL/dS >= 1")
    rate: float = _key(1e-3, "1/t0", "shear rate gdot > 0 of u = (gdot y, 0) with Lees-Edwards images")
    window: tuple = _key((3.0, 6.0), "gdot t", "averaging window [start, end] in strain: the transient "
                                               "before start is discarded; its edges round to steps")
    dt: float = _key(0.1, "t0", "Euler time step (gdot dt <= 1/4)")
    seed: int = _key(0, "1", "seed of the random packing (>= 0)")
    samples: int = _key(200, "1", "samples spread evenly over the window, a multiple of n_blocks and "
                                  "at most its steps")
    n_blocks: int = _key(10, "1", "blocks of the window, for standard errors and the steady-state "
                                  "check's trend (>= 4 for a new run)")
    fire_ftol: float = _key(1e-12, "k d0", "FIRE tolerance on the largest force on a disk")
    threads: int | None = _key(None, "1", "OpenMP threads (unset: OMP_NUM_THREADS or all cores; "
                                          "--threads overrides it)")
    skin: float | str = _key("auto", "d0", 'Verlet-list skin, or "auto" (adapted to the flow); '
                                           "the trajectory does not depend on it")
    checkpoint_every: int | None = _key(None, "steps", "steps between checkpoints (unset: about 1% "
                                                       "of the run)")
    output: str = _key("shear-run", "path", "output directory (~ expanded; --output overrides it)")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _check_key(f.name, getattr(self, f.name)))
        if self.samples % self.n_blocks:
            raise ConfigError(f"samples={self.samples} is not accepted: expected a multiple of "
                              f"n_blocks={self.n_blocks}")
        if self.rate * self.dt > 0.25:
            raise ConfigError(f"rate={self.rate!r}, dt={self.dt!r}: the flow carries a disk "
                              f"gdot dt = {self.rate * self.dt:.3g} L per step: expected at most 1/4")
        if not self.window[1] / (self.rate * self.dt) < 2 ** 62:
            raise ConfigError(f"window={list(self.window)}, rate={self.rate!r}, dt={self.dt!r}: the run "
                              f"would take {self.window[1] / (self.rate * self.dt):.3g} steps, more than 2^62")
        start, end = self.window_steps
        if end - start < self.samples:
            raise ConfigError(f"samples={self.samples} is not accepted: the window has {end - start} "
                              f"steps at rate={self.rate!r}, dt={self.dt!r}: expected at most that many samples")
        # the box rule of a Kolmogorov run (L > twice the large diameter)
        KolmogorovConfig(N=self.N, phi=self.phi, ratio=self.ratio)

    def check_new_run(self):
        """What a new run needs beyond a readable config: n_blocks >= 4 (the
        steady-state check's trend needs its error)."""
        if self.n_blocks < 4:
            raise ConfigError(f"n_blocks={self.n_blocks}: expected at least 4 (the steady-state "
                              "check fits a trend over the blocks and needs its error)")

    @property
    def window_steps(self):
        """(first, last) step of the window: its strains / (rate dt), rounded."""
        return tuple(int(round(w / (self.rate * self.dt))) for w in self.window)

    @property
    def checkpoint_interval(self):
        if self.checkpoint_every is not None:
            return self.checkpoint_every
        return max(1, math.ceil(self.window_steps[1] / 100))

    # a run config's generic parts, KolmogorovConfig's: they read only the
    # dataclass fields (and the window, a tuple in both)
    to_dict = KolmogorovConfig.to_dict
    from_dict = classmethod(KolmogorovConfig.from_dict.__func__)
    from_toml = classmethod(KolmogorovConfig.from_toml.__func__)
    to_toml = KolmogorovConfig.to_toml


def _check_key(key, value):
    if key == "window":
        ok = (isinstance(value, (list, tuple)) and len(value) == 2
              and all(isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
                      for v in value) and 0 <= value[0] < value[1])
        if not ok:
            shown = list(value) if isinstance(value, (list, tuple)) else value
            raise ConfigError(f"window={shown!r} is invalid: expected [start, end] in strain gdot t "
                              "with end > start >= 0")
        return (float(value[0]), float(value[1]))
    try:
        if key == "rate":
            return _validate.real("rate", value, low=0.0, low_open=True)
        if key == "samples":
            return _validate.positive_int("samples", value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(str(exc)) from None
    return _check(key, value)


def config_keys():
    """(key, default as TOML or "unset", unit, meaning) of every ShearConfig key."""
    return [(f.name, "unset" if f.default is None else toml_value(f.default), f.metadata["unit"],
             f.metadata["meaning"]) for f in dataclasses.fields(ShearConfig)]
