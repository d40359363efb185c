"""pykolm.fem: scikit-fem continuum models for Kolmogorov flow (Saitoh & Tighe 2019).

Units as in the rest of pykolm: lengths in d0 (mean disk diameter), times in
t0 = eta/k, stresses in the 2D unit k; the domain is the period y in [0, L).

- :func:`solve_nonlocal` -- second/fourth order non-local stress (Eqs. 7-8 and the fourth-order relation after them)
  on the periodic domain with C1 Hermite elements;
- :func:`green_function`, :func:`green_function_exact`, :func:`nonlocal_symbol`
  -- propagator of those models (FEM, closed form, Fourier symbol);
- :class:`LocalLaw` -- the local viscosity law, Eq. (1);
- :func:`solve_local_balance` -- local model with particle migration, Eqs. (3)-(4);
- :func:`fit_nonlocal`, :func:`compare_models` -- fits of xi, zeta to measured
  profiles and the local / 2nd / 4th order comparison by AIC.
"""

from .fitting import ModelComparison, NonlocalFit, compare_models, fit_nonlocal, model_profile

from .local_balance import LocalSolution, solve_local_balance
from .local_law import LocalLaw

from .nonlocal_stress import (
    NonlocalOperator,
    green_function,
    green_function_exact,
    nonlocal_operator,
    nonlocal_symbol,
    solve_nonlocal,
)
from .periodic import PeriodicLine, periodic_line, periodic_map
from .vtu import write_profiles_vtu

__all__ = [
    "LocalLaw",
    "LocalSolution",
    "ModelComparison",
    "NonlocalFit",
    "NonlocalOperator",
    "PeriodicLine",
    "compare_models",
    "fit_nonlocal",
    "green_function",
    "model_profile",
    "green_function_exact",
    "nonlocal_operator",
    "nonlocal_symbol",
    "periodic_line",
    "periodic_map",
    "solve_local_balance",
    "solve_nonlocal",
    "write_profiles_vtu",
]
