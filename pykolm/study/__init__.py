"""The study layer: sweep files and their points (sweep), running them on
dask.distributed (runner) and the catalogue of a sweep directory (catalog).

Its modules import analysis, runs, engine, pykolm.fem and the bottom modules;
nothing of cli."""
