"""pykolm: soft athermal disks under Kolmogorov and simple shear flow.

Reproduces Saitoh & Tighe, PRL 122, 188001 (2019). Units: d0 = (dL + dS)/2,
t0 = eta / k, k = eta = 1. Sign conventions: see `Contacts`.
"""
from ._version import __version__
from ._core import BoxTooSmallError, StepTooLargeError, get_num_threads, have_openmp, set_num_threads
from .runs.config import ConfigError, KolmogorovConfig
from .engine.contacts import Contacts, contact_forces
from .engine.flows import KolmogorovFlow, NoFlow, SimpleShear
from .engine.minimize import FireResult, fire_minimize
from .engine.packing import box_length, diameters, random_packing
from .engine.simulate import Simulation
from .engine.state import State
from .runs.results import KolmogorovResult, load_result
from .runs.atomic import OutputExistsError
from .runs.kolmogorov import run_kolmogorov
from .analysis.propagator import fit_propagator, local_stress, measure_propagator
from .analysis.rheology import fit_local_law, run_shear
from .analysis.law import CalibratedLaw, load_law
from .analysis.study_analysis import analyze_runs, read_analysis
from .runs.shear import ShearConfig, ShearResult, load_shear_result, run_shear_job
from .study.catalog import load_sweep

__all__ = [
    "BoxTooSmallError", "ConfigError", "Contacts", "KolmogorovConfig", "KolmogorovResult",
    "OutputExistsError", "load_result", "run_kolmogorov", "FireResult", "KolmogorovFlow", "NoFlow", "SimpleShear",
    "Simulation", "State", "StepTooLargeError", "box_length", "contact_forces", "diameters",
    "fire_minimize", "get_num_threads", "have_openmp", "random_packing", "set_num_threads",
    "fit_propagator", "local_stress", "measure_propagator", "fit_local_law", "run_shear",
    "ShearConfig", "ShearResult", "load_shear_result", "run_shear_job", "load_sweep",
    "CalibratedLaw", "load_law", "analyze_runs", "read_analysis",
]
