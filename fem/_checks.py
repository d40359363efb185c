"""Input validation shared by the :mod:`pykolm.fem` modules.

Every check raises ``ValueError`` (``TypeError`` for a value of the wrong type)
naming the parameter, the offending value and what is accepted, so that a
caller sees at once which argument to fix. The scalar checks are pykolm's own
(:mod:`pykolm._validate`); the array and grid checks here are specific to the
profiles the models take.
"""

import numpy as np

from .._validate import elements, positive_int, real  # noqa: F401  (re-exported)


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


def covering_grid(name, y, L, minimum=4):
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
