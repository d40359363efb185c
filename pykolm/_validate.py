"""Input checks shared by the public API: each error names the parameter,
the value and what is accepted."""
import numbers

import numpy as np


# the core counts steps, samples and seeds in 64-bit integers
INT64_MAX = 2 ** 63 - 1
# most OpenMP threads the core is asked for (set_num_threads, the config's threads)
MAX_THREADS = 1 << 16


def positive_int(name, value, minimum=1, maximum=INT64_MAX):
    accepted = f"an integer in [{minimum}, {maximum}]" if maximum != INT64_MAX else f"an integer >= {minimum} (below 2^63)"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}={value!r} is invalid: expected {accepted}")
    if not minimum <= value <= maximum:
        raise ValueError(f"{name}={value!r} is invalid: expected {accepted}")
    return int(value)


def real(name, value, *, low=None, high=None, low_open=False, high_open=False):
    """A finite real number in [low, high] (open ends where asked)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}={value!r} is invalid: expected a real number")
    v = float(value)
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    # unbounded ends as "(-inf" and "inf)": a finite number never reaches them
    lo, hi = ("(" if low is None else lo), (")" if high is None else hi)
    accepted = f"a finite number in {lo}{'-inf' if low is None else low}, {'inf' if high is None else high}{hi}"
    bad = not np.isfinite(v)
    if low is not None and (v < low or (low_open and v == low)):
        bad = True
    if high is not None and (v > high or (high_open and v == high)):
        bad = True
    if bad:
        raise ValueError(f"{name}={value!r} is invalid: expected {accepted}")
    return v


def array(name, value, shape):
    """A finite float64 array; shape entries of None match any length."""
    if np.iscomplexobj(value):  # float64() would drop the imaginary parts with only a warning
        raise TypeError(f"{name} is invalid: expected a real numeric array of shape {shape}, not complex")
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} is invalid: expected a numeric array of shape {shape}") from None
    if a.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, a.shape)):
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{name} has shape {a.shape}: expected {want}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values: expected finite numbers")
    return a


def flag(name, value):
    """A bool (an int or a string would be taken as true by bool())."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}={value!r} is invalid: expected True or False")
    return bool(value)


def elements(name, a, ok, accepted):
    """Raise ValueError naming the first element of array `a` where `ok` is
    false, its value and what is `accepted` (e.g. "> 0")."""
    if not np.all(ok):
        i = int(np.argmin(ok))
        raise ValueError(f"{name}[{i}]={float(a[i])!r} is not accepted: expected {accepted}")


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
