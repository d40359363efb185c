"""What a result records of the code that made it."""
import importlib.metadata
import re
import shutil
import subprocess

import pykolm
from pykolm import _version


def test_version_has_one_source():
    """pyproject.toml takes the version from pykolm/_version.py (no second
    copy to fall out of step), and the installed distribution says the same."""
    import tomllib
    from pathlib import Path
    project = tomllib.loads((Path(__file__).resolve().parent.parent / "pyproject.toml").read_text())
    assert "version" not in project["project"] and project["project"]["dynamic"] == ["version"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "pykolm._version.__version__"}
    assert pykolm.__version__ == importlib.metadata.version("pykolm")


def test_source_revision_of_this_checkout_and_of_an_untracked_copy(tmp_path):
    # the tests run from a git checkout (CI clones the repository)
    rev = _version.source_revision()
    assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?", rev), rev
    # a copy inside another repository that does not track it: unknown, not that repository's commit
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    (tmp_path / "pkg").mkdir()
    copy = tmp_path / "pkg" / "_version.py"
    shutil.copy(_version.__file__, copy)
    namespace = {"__file__": str(copy), "__name__": "copy"}
    exec(compile(copy.read_text(), str(copy), "exec"), namespace)
    assert namespace["source_revision"]() == "unknown"
