"""The installed package version (recorded in every result)."""
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("pykolm")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"
