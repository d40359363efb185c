"""The name pykolm.figures, pykolm.fem and benchmarks/benchutil.py import
atomic_path under; it lives in pykolm.atomic (results: pykolm.results,
snapshots: pykolm.snapshots, checkpoints: pykolm.checkpoint)."""
from .atomic import atomic_path

__all__ = ["atomic_path"]
