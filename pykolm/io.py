"""A second name of pykolm.atomic.atomic_path, for the modules that import
it from here (pykolm.study, pykolm.catalog, benchmarks/benchutil.py); the
writers of pykolm's files are pykolm.atomic, pykolm.results,
pykolm.snapshots and pykolm.checkpoint."""
from .atomic import atomic_path

__all__ = ["atomic_path"]
