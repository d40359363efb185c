"""Atomic file writes: every file is written to a temporary name in its
directory, flushed to disk and renamed into place, so that neither a crash
nor a power loss leaves a truncated file behind."""
import contextlib
import os
import tempfile
from pathlib import Path

# atomic_path's temporary names, {random} made by mkstemp
_TEMPORARY = ".{name}.{random}"


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path next to `path`; on success flush it to disk and
    rename it to `path` (with the permissions the umask gives a new file, not
    mkstemp's 0600); on any exception, KeyboardInterrupt included, remove it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=_TEMPORARY.format(name=path.name, random=""),
                               suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        _fsync(tmp, os.O_RDONLY)
        os.replace(tmp, path)
        with contextlib.suppress(OSError):   # not every file system syncs directories
            _fsync(path.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def remove_leftovers(path):
    """Remove the temporary files of atomic_path(path) that a killed writer
    (SIGKILL, a power loss) left behind; nothing else may write `path`."""
    path = Path(path)
    for stale in path.parent.glob(_TEMPORARY.format(name=path.name, random="*") + ".tmp"):
        stale.unlink(missing_ok=True)


def _umask():
    """The process's umask, read without setting it where Linux tells it (the
    set-and-restore fallback briefly changes it for every thread)."""
    with contextlib.suppress(OSError, ValueError):
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    umask = os.umask(0o022)
    os.umask(umask)
    return umask


def _fsync(path, flags):
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
