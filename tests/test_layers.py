"""The import graph of pykolm/ and fem/ (pykolm.fem): the layers import
downward only (cli > study > analysis > runs > engine, docs/design.md section
4), fem imports nothing of pykolm outside pykolm.fem, and no modules import
each other in a cycle. pykolm/__init__ (the public API) may import every
layer; _version and _validate sit below the layers and import only each
other and fem; _core, the Cython seam, belongs to the engine layer. Module-
and function-level imports both count; importing a package counts as
importing its __init__ (the implicit import of parent packages does not);
Cython's .pyx files count by their Python import lines."""
import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = {"pykolm": ROOT / "pykolm", "pykolm.fem": ROOT / "fem"}
PYX_IMPORT = re.compile(r"^[ \t]*from[ \t]+(\.*)([\w.]*)[ \t]+import[ \t]+([\w, \t]+)$|"
                        r"^[ \t]*import[ \t]+([\w.]+)", re.M)


#: the layers, lowest first: a module of one imports nothing of a later one
LAYERS = ("pykolm.engine", "pykolm.runs", "pykolm.analysis", "pykolm.study", "pykolm.cli")
BOTTOM = ("pykolm._version", "pykolm._validate")  # below every layer, above fem


def sources():
    """{module name: (its package, source file)} for pykolm (with its
    subpackages) and pykolm.fem."""
    found = {}
    for top, folder in FOLDERS.items():
        for f in sorted(folder.rglob("*.py*")):
            if f.suffix not in (".py", ".pyx"):
                continue
            pkg = ".".join((top, *f.parent.relative_to(folder).parts))
            found[pkg if f.stem == "__init__" else f"{pkg}.{f.stem}"] = (pkg, f)
    return found


def layer_of(module):
    """The index in LAYERS of the layer holding `module` (pykolm._core: the
    engine's), -1 for the bottom modules and fem, None for pykolm itself."""
    if module == "pykolm._core":
        return 0
    if module in BOTTOM or module.startswith("pykolm.fem"):
        return -1
    for i, layer in enumerate(LAYERS):
        if module == layer or module.startswith(layer + "."):
            return i
    return None


def upward_imports(graph):
    """{module: the modules of higher layers it imports} where there are any."""
    found = {}
    for module, targets in graph.items():
        level = layer_of(module)
        if level is None:  # pykolm/__init__, __main__: above the layers
            continue
        up = sorted(t for t in targets if layer_of(t) is None or layer_of(t) > level)
        if up:
            found[module] = up
    return found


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
    assert "pykolm.fem" in graph["pykolm.analysis.rheology"]  # from .fem import LocalLaw
    assert "pykolm.fem.periodic" in graph["pykolm.fem.local_balance"]
    assert "pykolm.engine.core" in graph["pykolm.engine.contacts"]  # relative, same subpackage
    assert "pykolm.runs.atomic" in graph["pykolm.study.runner"]  # `..` into a sibling layer
    assert "pykolm._core" in graph["pykolm.runs.shear"]  # from .. import _core
    assert "pykolm.cli.main" in graph["pykolm.cli"]  # a subpackage __init__


def test_layer_finder():
    assert layer_of("pykolm.engine.state") == 0 and layer_of("pykolm._core") == 0
    assert layer_of("pykolm.cli") == 4 and layer_of("pykolm.fem._checks") == -1
    assert layer_of("pykolm") is None and layer_of("pykolm.__main__") is None
    graph = {"pykolm.engine.a": {"pykolm.runs.b", "pykolm._validate"}, "pykolm.runs.b": {"pykolm.engine.a"},
             "pykolm._validate": {"pykolm"}, "pykolm": {"pykolm.cli.c"}, "pykolm.cli.c": set()}
    assert upward_imports(graph) == {"pykolm.engine.a": ["pykolm.runs.b"], "pykolm._validate": ["pykolm"]}


def test_every_module_has_a_layer():
    """No module of pykolm lies outside the layers and the bottom modules."""
    assert sorted(m for m in import_graph() if layer_of(m) is None) == ["pykolm", "pykolm.__main__"]


def test_layers_import_downward_only():
    assert upward_imports(import_graph()) == {}


def test_fem_imports_nothing_of_pykolm_outside_fem():
    upward = {m: sorted(t for t in targets if not t.startswith("pykolm.fem"))
              for m, targets in import_graph().items() if m.startswith("pykolm.fem")}
    assert {m: t for m, t in upward.items() if t} == {}


def test_no_import_cycles():
    assert on_cycles(import_graph()) == []
