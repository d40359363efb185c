"""The package version (pyproject.toml reads it from here) and the source
revision, both recorded in every result."""
import subprocess
from pathlib import Path

__version__ = "0.1.0"


def source_revision():
    """The git commit of the source tree this package runs from, with
    '-dirty' when tracked files have uncommitted changes; 'unknown' where the
    package is not a tracked part of a git checkout (an installed wheel, even
    inside some other repository)."""
    here = Path(__file__).resolve().parent

    def git(*args):
        return subprocess.run(["git", "-C", str(here), *args], capture_output=True, text=True,
                              timeout=30, check=True).stdout.strip()
    try:
        git("ls-files", "--error-unmatch", Path(__file__).name)
        commit = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return commit + ("-dirty" if dirty else "")
