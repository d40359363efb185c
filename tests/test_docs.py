"""The manual runs: every ``python`` and ``bash`` block of README.md and
docs/*.md is executed, page by page, in order, in a fresh directory.

Conventions (docs/development.md states them for writers):
- python blocks of one page share one namespace; bash blocks run with
  ``bash -euo pipefail`` and ``pykolm`` on PATH;
- a ``toml`` block is parsed; one whose first line is ``# file: NAME`` is
  written to NAME for the blocks after it;
- HTML comments directly above a block adjust it for the test:
  ``<!-- doctest: replace OLD => NEW -->`` (plain text, any number) and
  ``<!-- doctest: skip REASON -->`` (shown as a skip with REASON).
"""
import os
import re
import subprocess
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("**/*.md"))
RUNNABLE = {"python", "bash", "toml"}
FENCE = re.compile(r"^(\s*)```(\S*)\s*$")
DIRECTIVE = re.compile(r"^\s*<!--\s*doctest:\s*(replace|skip)\s*(.*?)\s*-->\s*$")


@dataclass
class Block:
    page: Path
    line: int           # 1-based line of the opening fence
    lang: str
    code: str
    replacements: list = field(default_factory=list)
    skip: str = None

    @property
    def where(self):
        page = self.page.relative_to(ROOT) if self.page.is_relative_to(ROOT) else self.page.name
        return f"{page}:{self.line}"


def parse_blocks(page):
    """The fenced blocks of a Markdown page with the doctest directives
    written directly above them."""
    lines = page.read_text(encoding="utf-8").splitlines()
    blocks, i = [], 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if not match:
            i += 1
            continue
        indent, lang = match.group(1), match.group(2).lower()
        start, body = i, []
        i += 1
        while i < len(lines) and not FENCE.match(lines[i]):
            body.append(lines[i][len(indent):] if lines[i].startswith(indent) else lines[i])
            i += 1
        i += 1  # the closing fence
        block = Block(page, start + 1, lang, "\n".join(body) + "\n")
        above = start - 1
        while above >= 0 and DIRECTIVE.match(lines[above]):
            kind, arg = DIRECTIVE.match(lines[above]).groups()
            if kind == "skip":
                block.skip = arg or "no reason given"
            else:
                old, sep, new = arg.partition("=>")
                if not sep:
                    raise ValueError(f"{page}:{above + 1}: a replace directive needs 'OLD => NEW'")
                block.replacements.insert(0, (old.strip(), new.strip()))
            above -= 1
        blocks.append(block)
    return blocks


def _prepared(block):
    code = block.code
    for old, new in block.replacements:
        if old not in code:
            raise AssertionError(f"{block.where}: doctest replace target {old!r} is not in the block")
        code = code.replace(old, new)
    return code


def _environment():
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONHASHSEED="0")
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    return env


def run_page(page, workdir):
    """Run the page's runnable blocks in order inside workdir."""
    namespace = {"__name__": "__doctest__"}
    env = _environment()
    for block in parse_blocks(page):
        if block.lang not in RUNNABLE or block.skip:
            continue
        code = _prepared(block)
        if block.lang == "toml":
            tomllib.loads(code)
            first = code.splitlines()[0] if code.strip() else ""
            if first.startswith("# file:"):
                (workdir / first.split(":", 1)[1].strip()).write_text(code, encoding="utf-8")
        elif block.lang == "python":
            exec(compile(code, block.where, "exec"), namespace)
        else:
            done = subprocess.run(["bash", "-euo", "pipefail", "-c", code], cwd=workdir, env=env,
                                  capture_output=True, text=True, timeout=600)
            assert done.returncode == 0, (f"{block.where} exited {done.returncode}\n"
                                          f"stdout:\n{done.stdout[-3000:]}\nstderr:\n{done.stderr[-3000:]}")


def _ids(pages):
    return [str(p.relative_to(ROOT)) for p in pages]


@pytest.mark.parametrize("page", PAGES, ids=_ids(PAGES))
def test_page_runs(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    run_page(page, tmp_path)


SKIPPED = [b for p in PAGES for b in parse_blocks(p) if b.lang in RUNNABLE and b.skip]


@pytest.mark.parametrize("block", SKIPPED, ids=[b.where for b in SKIPPED])
def test_skipped_block(block):
    pytest.skip(f"{block.where}: {block.skip}")


def test_parser_reads_directives_and_fences(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("text\n<!-- doctest: replace N = 100 => N = 4 -->\n```python\nN = 100\n```\n"
                    "<!-- doctest: skip needs a cluster -->\n```bash\nsbatch x\n```\n"
                    "```text\nnot run\n```\n", encoding="utf-8")
    python, bash, text = parse_blocks(page)
    assert (python.lang, python.line, python.replacements) == ("python", 3, [("N = 100", "N = 4")])
    assert _prepared(python) == "N = 4\n"
    assert (bash.lang, bash.skip) == ("bash", "needs a cluster")
    assert text.lang == "text" and text.code == "not run\n"


def test_a_failing_block_fails_its_page(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("```python\nx = 1\n```\n```bash\nfalse\n```\n", encoding="utf-8")
    with pytest.raises(AssertionError, match="exited 1"):
        run_page(page, tmp_path)
    page.write_text("<!-- doctest: replace absent => x -->\n```python\ny = 2\n```\n", encoding="utf-8")
    with pytest.raises(AssertionError, match="not in the block"):
        run_page(page, tmp_path)
