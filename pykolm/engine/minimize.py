"""FIRE 2.0 relaxation of a configuration to a force-balanced state."""
from dataclasses import dataclass

from .. import _validate
from .core import DEFAULT_SKIN, engine_state, make_engine
from .state import State

# FIRE's skin for "auto": the adaptive rule assumes steps of a fixed dt, and
# FIRE's grow and reset; 0.3 d0 is what its timings (benchmarks/RESULTS.md)
# were taken with
FIRE_SKIN = 0.3

@dataclass(frozen=True)
class FireResult:
    """Outcome of fire_minimize.

    state: the relaxed configuration (a new State; the input is not modified).
    converged: max_force < ftol was reached within max_steps.
    steps: FIRE iterations; max_force: max_i |F_i| of `state`; energy: U of `state`.
    """

    state: State
    converged: bool
    steps: int
    max_force: float
    energy: float


def fire_minimize(state, *, ftol=1e-12, max_steps=1_000_000, dt_init=0.1, dt_max=0.5,
                  dt_min=2e-3, n_min=5, f_inc=1.1, f_dec=0.5, alpha0=0.1, f_alpha=0.99,
                  n_negative_max=2000, initial_delay=True, skin=DEFAULT_SKIN):
    """Relax `state` with FIRE 2.0 (Guenole et al. 2020; semi-implicit Euler,
    unit masses) until the largest per-disk force is below ftol.

    Parameters (mixing and step factors from Bitzek et al. 2006; dt_max = 0.5
    because steps near 1 sit at the stability edge of this model and make FIRE
    reset often: 6-15x more steps to 1e-12 at phi 0.82-0.90): dt_init, dt_max,
    dt_min (time steps in t0); n_min (N_delay: steps with P = F.v > 0 before dt grows and
    alpha shrinks); f_inc, f_dec (dt factors); alpha0, f_alpha (velocity
    mixing); n_negative_max (give up after that many consecutive P <= 0);
    initial_delay (no dt decrease during the first n_min steps). skin: the
    Verlet skin in d0; "auto" is FIRE_SKIN (the adaptive rule is the run
    loop's, for steps of a fixed dt).

    Returns a FireResult with a new State. Non-convergence is reported by
    `converged=False`, never raised or hidden.
    """
    params = dict(
        ftol=_validate.real("ftol", ftol, low=0.0, low_open=True),
        max_steps=_validate.positive_int("max_steps", max_steps, minimum=0),
        dt_init=_validate.real("dt_init", dt_init, low=0.0, low_open=True),
        dt_max=_validate.real("dt_max", dt_max, low=dt_init),
        dt_min=_validate.real("dt_min", dt_min, low=0.0, high=dt_init, low_open=True),
        n_min=_validate.positive_int("n_min", n_min, minimum=0),
        f_inc=_validate.real("f_inc", f_inc, low=1.0, low_open=True),
        f_dec=_validate.real("f_dec", f_dec, low=0.0, high=1.0, low_open=True, high_open=True),
        alpha0=_validate.real("alpha0", alpha0, low=0.0, high=1.0, low_open=True, high_open=True),
        f_alpha=_validate.real("f_alpha", f_alpha, low=0.0, high=1.0, low_open=True),
        n_negative_max=_validate.positive_int("n_negative_max", n_negative_max),
        initial_delay=_validate.flag("initial_delay", initial_delay),
    )
    # FIRE never adapts the skin ("auto" is FIRE_SKIN): the rule is the run loop's
    engine = make_engine(state, skin, auto_start=FIRE_SKIN)
    report = engine.fire(params)
    return FireResult(state=engine_state(engine), converged=report["converged"],
                      steps=report["steps"], max_force=report["max_force"],
                      energy=report["energy"])
