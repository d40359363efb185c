"""Atomic file writes: every file is written to a temporary name in its
directory, flushed to disk and renamed into place, so that neither a crash
nor a power loss leaves a truncated file behind. A write that fails raises
:class:`WriteError` naming the file (not its temporary name) and the cause;
:class:`DiskFullError` where the file system ran out of space or quota.
A run refuses to write into an output directory that holds files with
:class:`OutputExistsError`."""
import contextlib
import errno
import os
import tempfile
from pathlib import Path

# atomic_path's temporary names, {random} made by mkstemp
_TEMPORARY = ".{name}.{random}"

# causes that are the file system's state, not the place written to
_DISK_FULL = {errno.ENOSPC, errno.EDQUOT}


class WriteError(OSError):
    """An OSError of atomic_path: `filename` is the file being written,
    `errno` and `strerror` are the cause's (errno None where the cause had
    none, such as h5py's errors); the original is its __cause__."""

    def __str__(self):
        code = errno.errorcode.get(self.errno)
        return f"cannot write {self.filename!r}: {self.strerror}" + (f" ({code})" if code else "")


class DiskFullError(WriteError):
    """No space left on the device (ENOSPC) or the disk quota spent (EDQUOT)."""


class OutputExistsError(FileExistsError):
    """A run's output directory exists and neither force nor resume was given."""


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path next to `path`; on success flush it to disk and
    rename it to `path` (with the permissions the umask gives a new file, not
    mkstemp's 0600); on any exception, KeyboardInterrupt included, remove it.
    An OSError about `path`, its temporary or its folders (or about no file)
    is raised as a WriteError (DiskFullError) naming `path`; other
    exceptions pass unchanged."""
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=_TEMPORARY.format(name=path.name, random=""),
                                   suffix=".tmp", dir=path.parent)
        os.close(fd)
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        _fsync(tmp, os.O_RDONLY)
        os.replace(tmp, path)
        with contextlib.suppress(OSError):   # not every file system syncs directories
            _fsync(path.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except BaseException as exc:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, WriteError) and _about(exc, path, tmp):
            kind = DiskFullError if exc.errno in _DISK_FULL else WriteError
            raise kind(exc.errno, exc.strerror or " ".join(str(exc).split()), str(path)) from exc
        raise


def _about(exc, path, tmp):
    """Whether an OSError concerns the write of `path`: it names no file, or
    `path`, its temporary file or one of its folders."""
    if not isinstance(exc.filename, (str, bytes, os.PathLike)):   # none, or a descriptor
        return True
    named = Path(os.fsdecode(exc.filename))
    return named == path or named in path.parents or (tmp is not None and named == Path(tmp))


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
