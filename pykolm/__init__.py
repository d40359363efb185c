"""pykolm: soft athermal disks under Kolmogorov and simple shear flow.

Reproduces Saitoh & Tighe, PRL 122, 188001 (2019). Units: d0 = (dL + dS)/2,
t0 = eta / k, k = eta = 1. Sign conventions: see `Contacts`.
"""
from importlib.metadata import PackageNotFoundError, version as _version

from ._core import BoxTooSmallError, StepTooLargeError, get_num_threads, have_openmp, set_num_threads
from .contacts import Contacts, contact_forces
from .flows import KolmogorovFlow, NoFlow, SimpleShear
from .minimize import FireResult, fire_minimize
from .packing import box_length, diameters, random_packing
from .simulate import Simulation
from .state import State

try:
    __version__ = _version("pykolm")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0+unknown"

__all__ = [
    "BoxTooSmallError", "Contacts", "FireResult", "KolmogorovFlow", "NoFlow", "SimpleShear",
    "Simulation", "State", "StepTooLargeError", "box_length", "contact_forces", "diameters",
    "fire_minimize", "get_num_threads", "have_openmp", "random_packing", "set_num_threads",
]
