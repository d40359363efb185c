"""Input validation for the :mod:`pykolm.fem` modules, and the generic checks
that :mod:`pykolm._validate` offers the rest of pykolm.

Every check raises ``ValueError`` (``TypeError`` for a value of the wrong type)
naming the parameter, the offending value and what is accepted, so that a
caller sees at once which argument to fix. The first group (integers, reals,
arrays, flags, elements) is generic; the second holds the array and grid
checks of the profiles the models take.
"""
import numbers
import reprlib

import numpy as np


# integers are bounded by the signed 64-bit range that numpy arrays and
# compiled callers hold them in
INT64_MAX = 2 ** 63 - 1

# fewest samples of the period a profile the models fit may have
MIN_SAMPLES = 4


def positive_int(name, value, minimum=1, maximum=INT64_MAX):
    """An integer (not a bool) in [minimum, maximum]."""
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


def positive_float(name, value):
    """Return ``value`` as a float, requiring it to be finite and > 0."""
    return real(name, value, low=0.0, low_open=True)


def nonnegative_float(name, value):
    """Return ``value`` as a float, requiring it to be finite and >= 0."""
    return real(name, value, low=0.0)


def fraction(name, value):
    """Return ``value`` as a float in the open interval (0, 1)."""
    return real(name, value, low=0.0, high=1.0, low_open=True, high_open=True)


def finite_float(name, value):
    """Return ``value`` as a finite float."""
    return real(name, value)


def numeric(name, value, accepted="a number or an array of numbers"):
    """Return ``value`` as a float array of any shape, NaN and inf kept."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name}={reprlib.repr(value)} is invalid: expected {accepted}") from None


def finite_array(name, value, size=None):
    """Return ``value`` as a 1D float array of finite numbers (of length ``size`` if given)."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} is not accepted: it must be a 1D array of numbers") from None
    if a.ndim != 1:
        raise ValueError(f"{name} has shape {a.shape}: a 1D array is required")
    if size is not None and a.size != size:
        raise ValueError(
            f"{name} has length {a.size}: it must have the same length as y ({size})")
    bad = ~np.isfinite(a)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name}[{i}]={float(a[i])!r} is not accepted: all values must be finite "
            f"({int(bad.sum())} non-finite value(s))")
    return a


def points_in_period(name, y, L):
    """Return ``y`` as a finite 1D array with every point in [0, L)."""
    a = finite_array(name, y)
    if a.size == 0:
        raise ValueError(f"{name} is empty: at least one point in [0, L) is required")
    out = (a < 0.0) | (a >= L)
    if out.any():
        i = int(np.flatnonzero(out)[0])
        raise ValueError(
            f"{name}[{i}]={a[i]!r} is not accepted: points must lie in [0, L) = [0, {L!r}) "
            "(the point L is the periodic image of 0)")
    return a


def grid_tolerance(L, spacing):
    """How far a grid of the period L may be off from closing it or from
    uniform spacing: the rounding of stored data, 1e-5 L (float32 boxes and
    positions, text with 6 digits), and at most an eighth of the spacing."""
    return min(1e-5 * L, spacing / 8)


def is_uniform(gaps, tol):
    """Whether all spacings equal their mean to within tol."""
    return bool(np.all(np.abs(gaps - gaps.mean()) <= tol))


def covering_grid(name, y, L, minimum=MIN_SAMPLES):
    """Return ``y`` as a sample grid of the period: increasing, in [0, L), covering it.

    Covering means the periodic wrap-around gap ``L - y[-1] + y[0]`` is no
    larger than the largest interior spacing, and equal to the spacing of a
    uniform grid (bins): a profile sampled on only part of the period, or
    given with an L a bin too long or short, is refused (either would shift
    or stretch the fitted period). Both to within :func:`grid_tolerance`.
    """
    a = points_in_period(name, y, L)
    if a.size < minimum:
        raise ValueError(
            f"{name} has {a.size} point(s): at least {minimum} samples of the period are required")
    gaps = np.diff(a)
    if not (gaps > 0.0).all():
        i = int(np.flatnonzero(gaps <= 0.0)[0])
        raise ValueError(
            f"{name} is not accepted: it must be strictly increasing "
            f"({name}[{i}]={a[i]!r}, {name}[{i + 1}]={a[i + 1]!r})")
    wrap, widest, spacing = float(L - a[-1] + a[0]), float(gaps.max()), float(gaps.mean())
    tol = grid_tolerance(L, spacing)
    if wrap > widest + tol:
        raise ValueError(
            f"{name} does not cover [0, L) = [0, {L!r}): it spans [{float(a[0])!r}, {float(a[-1])!r}] and the "
            f"periodic gap L - {name}[-1] + {name}[0] = {wrap!r} exceeds the largest "
            f"spacing ({widest!r}); sample the whole period or give the right L")
    if is_uniform(gaps, tol) and abs(wrap - spacing) > tol:
        raise ValueError(
            f"{name} does not cover [0, L) = [0, {L!r}): its {a.size} points are spaced "
            f"{spacing!r}, a period of {a.size * spacing!r}, but the periodic gap "
            f"L - {name}[-1] + {name}[0] is {wrap!r}; give the right L")
    return a
