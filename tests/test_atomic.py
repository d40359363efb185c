"""atomic_path: a failed write leaves no file and no temporary behind, and
its OSError names the file being written and the cause (a full disk apart
from an unwritable place)."""
import errno
import os
import pickle
import tempfile

import pytest

from pykolm.runs import atomic
from pykolm.runs.atomic import DiskFullError, WriteError, atomic_path

CAUSES = {errno.ENOSPC: "ENOSPC", errno.EDQUOT: "EDQUOT", errno.EROFS: "EROFS",
          errno.EACCES: "EACCES"}


def failing(code):
    def fail(*args, **kwargs):
        raise OSError(code, os.strerror(code))
    return fail


@pytest.mark.parametrize("code", sorted(CAUSES))
@pytest.mark.parametrize("where", ["fsync", "replace", "body"])
def test_a_failed_write_names_the_file_and_the_cause(tmp_path, monkeypatch, code, where):
    target = tmp_path / "out" / "result.h5"
    if where != "body":
        monkeypatch.setattr(atomic.os, where, failing(code))
    with pytest.raises(WriteError) as info:
        with atomic_path(target) as tmp:
            if where == "body":   # the writer's own error names the temporary file
                raise OSError(code, os.strerror(code), str(tmp))
            tmp.write_bytes(b"data")
    monkeypatch.undo()
    exc = info.value
    assert str(exc) == f"cannot write {str(target)!r}: {os.strerror(code)} ({CAUSES[code]})"
    assert exc.errno == code and exc.filename == str(target)
    assert isinstance(exc, DiskFullError) == (code in (errno.ENOSPC, errno.EDQUOT))
    assert isinstance(exc.__cause__, OSError)
    assert list(target.parent.iterdir()) == []   # neither the file nor its temporary


def test_an_unwritable_folder_is_named(tmp_path, monkeypatch):
    """mkstemp in a folder one may not write to (root ignores chmod, so its
    refusal is simulated)."""
    monkeypatch.setattr(tempfile, "mkstemp", failing(errno.EACCES))
    with pytest.raises(WriteError, match=r"cannot write '.*fit\.json': Permission denied \(EACCES\)"):
        with atomic_path(tmp_path / "fit.json"):
            pass


def test_an_error_without_errno_keeps_its_message(tmp_path):
    """h5py raises OSError with the library's message and no errno."""
    with pytest.raises(WriteError) as info:
        with atomic_path(tmp_path / "r.h5"):
            raise OSError("Unable to synchronously close file (file write failed)")
    assert str(info.value) == (f"cannot write {str(tmp_path / 'r.h5')!r}: Unable to "
                               "synchronously close file (file write failed)")
    assert not isinstance(info.value, DiskFullError)


def test_errors_about_other_files_and_other_errors_pass_unchanged(tmp_path):
    other = FileNotFoundError(errno.ENOENT, "No such file or directory", str(tmp_path / "in.csv"))
    with pytest.raises(FileNotFoundError) as info:
        with atomic_path(tmp_path / "out.json"):
            raise other
    assert info.value is other
    with pytest.raises(KeyError):
        with atomic_path(tmp_path / "out.json"):
            raise KeyError("x")
    assert list(tmp_path.iterdir()) == []


def test_nested_writes_name_the_innermost_file(tmp_path, monkeypatch):
    monkeypatch.setattr(atomic.os, "fsync", failing(errno.ENOSPC))
    with pytest.raises(DiskFullError, match="inner.json"):
        with atomic_path(tmp_path / "outer.json"):
            with atomic_path(tmp_path / "inner.json") as tmp:
                tmp.write_text("{}")


def test_write_errors_survive_pickling(tmp_path, monkeypatch):
    """A sweep's worker sends its exception to the client."""
    monkeypatch.setattr(atomic.os, "fsync", failing(errno.ENOSPC))
    with pytest.raises(DiskFullError) as info:
        with atomic_path(tmp_path / "x.json") as tmp:
            tmp.write_text("{}")
    copy = pickle.loads(pickle.dumps(info.value))
    assert type(copy) is DiskFullError and str(copy) == str(info.value)


def test_a_successful_write_is_unchanged(tmp_path):
    with atomic_path(tmp_path / "a" / "b.txt") as tmp:
        tmp.write_text("hello")
    assert (tmp_path / "a" / "b.txt").read_text() == "hello"
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["b.txt"]


def test_both_runs_refuse_a_used_output_directory_with_one_error(tmp_path):
    """OutputExistsError is the runs' shared refusal of a directory that holds files."""
    import pykolm
    from pykolm.runs.kolmogorov import run_kolmogorov
    from pykolm.runs.shear import run_shear_job

    (tmp_path / "notes.txt").write_text("mine")
    for run in (run_kolmogorov, run_shear_job):
        with pytest.raises(atomic.OutputExistsError, match="exists: use --force"):
            run({}, output=tmp_path, progress=False)
    assert issubclass(atomic.OutputExistsError, FileExistsError)
    assert pykolm.OutputExistsError is atomic.OutputExistsError
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]
