"""The runs layer: configs, the Kolmogorov and simple-shear runs, binned
profiles, results (HDF5), snapshots (GSD), checkpoints and atomic writes.

Its modules import the engine layer and the bottom modules (pykolm._core,
_validate, _version, pykolm.fem); nothing of analysis, study or cli."""
