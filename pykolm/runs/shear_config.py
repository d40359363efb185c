"""Parameters of a simple-shear run, from TOML or a dict, validated.

The keys shared with a Kolmogorov run (N, phi, ratio, dt, seed, n_blocks,
fire_ftol, threads, skin, checkpoint_every, output) are checked by
:mod:`pykolm.runs.config`'s rules, so both runs accept and refuse the same
values with the same messages; every error is a one-line ConfigError.
"""
import math
import numbers
from dataclasses import dataclass

from .. import _validate
from .config import ConfigError, RunConfig, check_value, config_key, run_key


@dataclass(frozen=True)
class ShearConfig(RunConfig):
    """A simple-shear run (units d0, t0 = eta/k). Each key's meaning, unit
    and default: pykolm.runs.config.config_keys(ShearConfig) (docs/shear.md).

    The flow u = (rate y, 0) with Lees-Edwards images shears a FIRE-relaxed
    random packing; the strain window [start, end] of rate * t is sampled at
    `samples` steps spread evenly over it, in n_blocks blocks of equal size.
    """

    N: int = run_key("N", 1024)
    phi: float = run_key("phi", 0.82)
    ratio: float = run_key("ratio", 1.4)
    rate: float = config_key(1e-3, "1/t0", "shear rate gdot > 0 of u = (gdot y, 0) with Lees-Edwards images")
    window: tuple = config_key((3.0, 6.0), "gdot t", "averaging window [start, end] in strain: the transient "
                               "before start is discarded; its edges round to steps")
    dt: float = config_key(0.1, "t0", "Euler time step (gdot dt <= 1/4)")
    seed: int = run_key("seed", 0)
    samples: int = config_key(200, "1", "samples spread evenly over the window, a multiple of n_blocks and "
                              "at most its steps")
    n_blocks: int = config_key(10, "1", "blocks of the window, for standard errors and the steady-state "
                               "check's trend (>= 4 for a new run)")
    fire_ftol: float = run_key("fire_ftol", 1e-12)
    threads: int | None = run_key("threads", None)
    skin: float | str = run_key("skin", "auto")
    checkpoint_every: int | None = run_key("checkpoint_every", None)
    output: str = run_key("output", "shear-run")

    @staticmethod
    def check_value(key, value):
        """`value` of `key` checked: window, rate and samples by the rules of
        a shear run, the other keys by pykolm.runs.config.check_value."""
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
        return check_value(key, value)

    def _check_together(self):
        """The rules between keys: samples, rate and dt fit the window, and
        the box rule of every run (RunConfig)."""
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
        super()._check_together()

    @property
    def window_steps(self):
        """(first, last) step of the window: its strains / (rate dt), rounded."""
        return tuple(int(round(w / (self.rate * self.dt))) for w in self.window)

    @property
    def checkpoint_interval(self):
        """Steps between checkpoints: checkpoint_every, or about 1% of the run."""
        if self.checkpoint_every is not None:
            return self.checkpoint_every
        return max(1, math.ceil(self.window_steps[1] / 100))
