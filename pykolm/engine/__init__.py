"""The engine layer: State, packing, flows, contacts, FIRE and Simulation,
the pure-Python side of the Cython seam (pykolm._core).

Its modules import only pykolm._core, pykolm._validate, pykolm._version and
pykolm.fem besides each other; nothing of runs, analysis, study or cli."""
