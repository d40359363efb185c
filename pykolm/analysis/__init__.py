"""The analysis layer: the local law (rheology), the propagator of the
Kolmogorov profiles and the figures.

Its modules import runs, engine, pykolm.fem and the bottom modules
(pykolm._core, _validate, _version); nothing of study or cli."""
