"""Input checks shared by the public API: each error names the parameter,
the value and what is accepted.

The generic checks live in :mod:`pykolm.fem._checks`, the lowest layer, so
that the continuum package uses the same ones without importing pykolm; the
checks of pykolm's own parameters (threads, Verlet skin) are here.
"""
from .fem._checks import INT64_MAX, array, elements, flag, positive_int, real

__all__ = ["INT64_MAX", "MAX_THREADS", "array", "elements", "flag", "positive_int", "real", "skin"]

# most OpenMP threads the core is asked for (set_num_threads, the config's threads)
MAX_THREADS = 1 << 16


def skin(value):
    """A Verlet skin: "auto" (adapted by the run loop, csrc/neighbors.h) or a
    finite number > 0 in d0."""
    accepted = f"skin={value!r} is invalid: expected 'auto' or a finite number > 0 (d0)"
    if isinstance(value, str):
        if value == "auto":
            return value
        raise ValueError(accepted)
    try:
        return real("skin", value, low=0.0, low_open=True)
    except TypeError:
        raise TypeError(accepted) from None
    except ValueError:
        raise ValueError(accepted) from None
