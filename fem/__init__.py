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
  profiles and the local / 2nd / 4th order comparison by AIC;
- :func:`number_density`, :func:`mean_disk_area`, :func:`diameters` -- geometry
  of the 50:50 mixture;
- :func:`profiles_mesh` -- profiles as a meshio line mesh (VTU for ParaView).

The names are loaded on first use (PEP 562): ``import pykolm.fem`` and the
light modules (``_checks``, ``_stats``, ``mixture``, ``local_law``) do not
import scikit-fem or scipy, so pykolm's validation can build on them without
slowing ``import pykolm``.
"""
import importlib

# public name -> submodule that defines it
_SOURCES = {
    "LocalLaw": "local_law",
    "LocalSolution": "local_balance",
    "solve_local_balance": "local_balance",
    "ModelComparison": "fitting",
    "NonlocalFit": "fitting",
    "compare_models": "fitting",
    "fit_nonlocal": "fitting",
    "model_profile": "fitting",
    "NonlocalOperator": "nonlocal_stress",
    "green_function": "nonlocal_stress",
    "green_function_exact": "nonlocal_stress",
    "nonlocal_operator": "nonlocal_stress",
    "nonlocal_symbol": "nonlocal_stress",
    "solve_nonlocal": "nonlocal_stress",
    "PeriodicLine": "periodic",
    "periodic_line": "periodic",
    "periodic_map": "periodic",
    "diameters": "mixture",
    "mean_disk_area": "mixture",
    "number_density": "mixture",
    "profiles_mesh": "vtu",
}

__all__ = sorted(_SOURCES)


def __getattr__(name):
    if name not in _SOURCES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_SOURCES[name]}", __name__), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
