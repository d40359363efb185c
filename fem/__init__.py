"""pykolm.fem: scikit-fem continuum models for Kolmogorov flow (Saitoh & Tighe 2019).

Units as in the rest of pykolm: lengths in d0 (mean disk diameter), times in
t0 = eta/k, stresses in the 2D unit k; the domain is the period y in [0, L).

- :func:`solve_nonlocal` -- second/fourth order non-local stress (Eqs. 7-10)
  on the periodic domain with C1 Hermite elements;
- :func:`green_function`, :func:`green_function_exact`, :func:`nonlocal_symbol`
  -- propagator of those models (FEM, closed form, Fourier symbol).
"""

from .nonlocal_stress import (
    NonlocalOperator,
    green_function,
    green_function_exact,
    nonlocal_operator,
    nonlocal_symbol,
    solve_nonlocal,
)
from .periodic import PeriodicLine, periodic_line, periodic_map

__all__ = [
    "NonlocalOperator",
    "PeriodicLine",
    "green_function",
    "green_function_exact",
    "nonlocal_operator",
    "nonlocal_symbol",
    "periodic_line",
    "periodic_map",
    "solve_nonlocal",
]
