"""The import graph of pykolm/ and fem/ (pykolm.fem): fem imports nothing of
pykolm outside pykolm.fem, and no modules of the two import each other in a
cycle. Module- and function-level imports both count; importing a package
counts as importing its __init__ (the implicit import of parent packages does
not); Cython's .pyx files count by their Python import lines."""
import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = {"pykolm": ROOT / "pykolm", "pykolm.fem": ROOT / "fem"}
PYX_IMPORT = re.compile(r"^[ \t]*from[ \t]+(\.*)([\w.]*)[ \t]+import[ \t]+([\w, \t]+)$|"
                        r"^[ \t]*import[ \t]+([\w.]+)", re.M)


def sources():
    """{module name: (its package, source file)} for pykolm and pykolm.fem."""
    return {pkg if f.stem == "__init__" else f"{pkg}.{f.stem}": (pkg, f)
            for pkg, folder in FOLDERS.items() for f in sorted(folder.glob("*.py*"))
            if f.suffix in (".py", ".pyx")}


def import_statements(path):
    """(level, module or None, imported names) for each import in the file."""
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".pyx":  # `cimport` lines are C declarations, not imports
        return [(len(dots), mod or None, [n.strip() for n in names.split(",")]) if names
                else (0, plain, []) for dots, mod, names, plain in PYX_IMPORT.findall(text)]
    return [(0, a.name, []) for n in ast.walk(ast.parse(text)) if isinstance(n, ast.Import)
            for a in n.names] + [(n.level, n.module, [a.name for a in n.names])
                                 for n in ast.walk(ast.parse(text)) if isinstance(n, ast.ImportFrom)]


def import_graph():
    """{module: set of pykolm modules it imports}."""
    known = sources()
    graph = {}
    for name, (pkg, path) in known.items():
        edges = set()
        for level, module, names in import_statements(path):
            base = ".".join(pkg.split(".")[:len(pkg.split(".")) - level + 1]) if level else ""
            target = ".".join(p for p in (base, module) if p)
            for n in names or [None]:  # `from X import sub` imports the module X.sub
                full = f"{target}.{n}" if n and f"{target}.{n}" in known else target
                if full in known and full != name:
                    edges.add(full)
        graph[name] = edges
    return graph


def on_cycles(graph):
    """The modules from which an import chain leads back to themselves."""
    def reachable(starts):
        seen, todo = set(), list(starts)
        while todo:
            m = todo.pop()
            if m not in seen:
                seen.add(m)
                todo += graph[m]
        return seen

    return sorted(m for m in graph if m in reachable(graph[m]))


def test_cycle_finder():
    assert on_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c"]
    assert on_cycles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_known_edges():
    """The parser finds imports of each kind (relative, function-level, Cython, package)."""
    graph = import_graph()
    assert "pykolm._validate" in graph["pykolm._core"]  # .pyx, absolute
    assert "pykolm.fem._checks" in graph["pykolm._validate"]  # relative into fem
    assert "pykolm.fem" in graph["pykolm.rheology"]  # from .fem import LocalLaw
    assert "pykolm.fem.periodic" in graph["pykolm.fem.local_balance"]


def test_fem_imports_nothing_of_pykolm_outside_fem():
    upward = {m: sorted(t for t in targets if not t.startswith("pykolm.fem"))
              for m, targets in import_graph().items() if m.startswith("pykolm.fem")}
    assert {m: t for m, t in upward.items() if t} == {}


def test_no_import_cycles():
    assert on_cycles(import_graph()) == []
