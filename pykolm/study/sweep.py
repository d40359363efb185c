"""Sweep files -> resolved points -> keys.

A sweep file (TOML) holds one part (``[base]``, ``[grid]``, ``[zip]``) or
several ``[[part]]`` tables, each with its own ``base``, ``grid`` and ``zip``.
``base`` is a run config with a ``kind``; ``grid`` axes are crossed (Cartesian
product, in file order), ``zip`` axes are walked together, and the two are
crossed with each other. Every point is resolved through its kind's config
class (defaults filled in, values validated), and its key is a hash of that
resolved config: the same point in two sweeps is the same run.

The key (run_key): sha256 of the canonical JSON of ``{"kind": ..., "config":
...}`` (sorted keys, no spaces, floats as Python's shortest repr, floats
equal to an integer written as that integer), first 16 hex digits. The config
is the kind's ``to_dict()`` of the resolved config without its execution keys
(where the run is written and its thread count: one point run with another
thread count is the same run). The checkpoint cadence and the Verlet skin are
part of the key: they change the last bits of a run's sums.

Everything a sweep file can get wrong is a SweepError (a ValueError) of one
line, raised before anything runs.
"""
import dataclasses
import hashlib
import importlib
import importlib.util
import inspect
import itertools
import json
import math
import tomllib
from pathlib import Path


class SweepError(ValueError):
    """A sweep file that cannot be run: the message is one line naming where."""


def _window_end(config):
    """Steps a run takes: it starts at step 0 and ends with its window."""
    return config.window_steps[1]


@dataclasses.dataclass(frozen=True)
class Kind:
    """A kind of run a sweep can hold.

    module: where `config` (a frozen dataclass with from_dict / to_dict) and
    `run` (run(config, output=, resume=, progress=[, force=])) live;
    result: the file a finished run's summary is read from; finished: the
    files a finished run has; execution_keys: config keys that do not change
    a result; summary: "module:function" reading the summary numbers of a
    result file into a flat dict.
    """

    name: str
    module: str
    config: str
    run: str
    summary: str
    result: str = "result.h5"
    finished: tuple = ("result.h5",)
    # where a run is written and its thread count (the catalogue records the
    # threads used); the checkpoint cadence and the skin stay: they change how
    # the run's sums are chunked and ordered, so the last bits of its results
    execution_keys: frozenset = frozenset({"output", "threads"})

    @property
    def available(self):
        return importlib.util.find_spec(self.module) is not None

    def config_class(self):
        return getattr(importlib.import_module(self.module), self.config)

    def total_steps(self, config):
        return _window_end(config)

    def execute(self, config, output, *, resume, progress=False):
        """Run `config` into `output`: resume from its checkpoint, or start
        afresh over whatever a killed attempt left (force, where the run
        function has it)."""
        run = getattr(importlib.import_module(self.module), self.run)
        options = dict(output=output, resume=resume, progress=progress)
        if "force" in inspect.signature(run).parameters:
            options["force"] = not resume
        return run(config, **options)

    def read_summary(self, path):
        module, name = self.summary.split(":")
        return getattr(importlib.import_module(module), name)(path)


KINDS = {
    "kolmogorov": Kind("kolmogorov", "pykolm.runs.kolmogorov", "KolmogorovConfig", "run_kolmogorov",
                       "pykolm.study.catalog:kolmogorov_summary", finished=("result.h5", "snapshot.gsd")),
    "shear": Kind("shear", "pykolm.runs.shear", "ShearConfig", "run_shear_job",
                  "pykolm.study.catalog:shear_summary"),
}


def get_kind(name):
    """The Kind called `name`; SweepError if there is none or this pykolm lacks it."""
    if not isinstance(name, str) or name not in KINDS:
        raise SweepError(f"kind={name!r}: expected one of {', '.join(map(repr, KINDS))}")
    kind = KINDS[name]
    if not kind.available:
        have = ", ".join(repr(k) for k, v in KINDS.items() if v.available)
        raise SweepError(f"kind={name!r}: this pykolm has no {name} runs ({kind.module} is not "
                         f"installed); available kinds: {have}")
    return kind


# --------------------------------------------------------------------------- keys

def _canonical(value):
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{value!r} has no canonical form: keys hold finite numbers")
        return int(value) if value.is_integer() else value
    if isinstance(value, int):
        return value
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    raise TypeError(f"{value!r} ({type(value).__name__}) has no canonical form")


def canonical_json(obj):
    """JSON text that equal configs share: sorted keys, no spaces, integral floats as integers."""
    return json.dumps(_canonical(obj), sort_keys=True, separators=(",", ":"), allow_nan=False,
                      ensure_ascii=True)


def result_keys(kind, config_dict):
    """The entries of a resolved config that change its result."""
    return {k: v for k, v in config_dict.items() if k not in kind.execution_keys}


def run_key(kind_name, config_dict):
    """The key of a resolved config (a dict as its to_dict() gives it)."""
    kind = KINDS[kind_name]
    text = canonical_json({"kind": kind_name, "config": result_keys(kind, config_dict)})
    return hashlib.sha256(text.encode("ascii")).hexdigest()[:16]


# --------------------------------------------------------------------------- points

@dataclasses.dataclass(frozen=True)
class Point:
    """One resolved run of a sweep.

    config: the resolved config as to_dict() gives it, without output and
    threads (the sweep sets those); axes: the values its grid and zip gave it;
    part: its part's number (1-based); steps: steps the run takes.
    """

    kind: str
    key: str
    config: dict
    axes: dict
    part: int
    steps: int

    @property
    def particle_steps(self):
        return self.config["N"] * self.steps

    def describe(self):
        return " ".join(f"{k}={_short(v)}" for k, v in self.axes.items()) or "(the base config)"


def _short(value):
    return json.dumps(value) if isinstance(value, (list, str)) else repr(value)


@dataclasses.dataclass(frozen=True)
class Sweep:
    """The points of a sweep file, in file order, and the file's text."""

    points: tuple
    text: str = ""
    path: str = ""


# keys the sweep sets for every point
_SWEEP_KEYS = {
    "output": "output is set by the sweep (each point runs in DIR/runs/KEY)",
    "threads": "threads is set by --threads-per-worker (a run's thread count does not change its result)",
}
_PART_TABLES = ("base", "grid", "zip")


def load_sweep_file(path):
    """The Sweep of a TOML file; SweepError (one line) for anything wrong in it."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SweepError(f"sweep file {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SweepError(f"sweep file {str(path)!r} cannot be read: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"sweep file {str(path)!r} is not valid TOML: {exc}") from None
    try:
        points = resolve(data)
    except SweepError as exc:
        raise SweepError(f"sweep file {str(path)!r}: {exc}") from None
    return Sweep(points=points, text=text, path=str(path))


def resolve(data):
    """The points (a tuple of Point) of a parsed sweep file."""
    if not isinstance(data, dict):
        raise SweepError(f"expected a table, got {type(data).__name__}")
    if "part" in data:
        extra = sorted(set(data) - {"part"})
        if extra:
            raise SweepError(f"top-level {', '.join(extra)} beside [[part]]: with parts, every "
                             "base, grid and zip belongs to a [[part]]")
        parts = data["part"]
        if not isinstance(parts, list) or not parts or not all(isinstance(p, dict) for p in parts):
            raise SweepError("part must be one or more [[part]] tables")
        labelled = [(f"[[part]] {i}: ", p) for i, p in enumerate(parts, 1)]
    else:
        labelled = [("", data)]
    points, owner = [], {}
    for number, (where, table) in enumerate(labelled, 1):
        for point in _part_points(table, where, number):
            if point.key in owner:
                first = owner[point.key]
                if first.part == number:
                    raise SweepError(f"{where}the point {point.describe()} comes twice (equal "
                                     f"values in an axis, however written, are one point; key "
                                     f"{point.key})")
                raise SweepError(f"[[part]] {first.part} and [[part]] {number} both hold the point "
                                 f"{point.describe()} (key {point.key}): a point belongs to one part")
            owner[point.key] = point
            points.append(point)
    return tuple(points)


def _part_points(table, where, number):
    unknown = sorted(set(table) - set(_PART_TABLES))
    if unknown:
        raise SweepError(f"{where}unknown table or key {', '.join(map(repr, unknown))}: expected "
                         "[base], [grid] and [zip]" + (", or [[part]] tables" if not where else ""))
    base, grid, zipped = (table.get(name, {}) for name in _PART_TABLES)
    for name, value in zip(_PART_TABLES, (base, grid, zipped)):
        if not isinstance(value, dict):
            raise SweepError(f"{where}{name} must be a table, got {type(value).__name__}")
    if "base" not in table:
        raise SweepError(f"{where}no [base] table: it holds the run config and its kind")
    base = dict(base)
    if "kind" not in base:
        raise SweepError(f"{where}[base] has no kind: expected kind = " + " or ".join(map(repr, KINDS)))
    kind = get_kind(base.pop("kind"))
    fields = [f.name for f in dataclasses.fields(kind.config_class())]
    for name, axes in (("grid", grid), ("zip", zipped)):
        if "kind" in axes:
            raise SweepError(f"{where}[{name}] has a kind axis: one part holds one kind (mixed "
                             "kinds go in separate [[part]] tables)")
    for name, keys in (("base", base), ("grid", grid), ("zip", zipped)):
        for key in keys:
            if key in _SWEEP_KEYS:
                raise SweepError(f"{where}[{name}] {key}: {_SWEEP_KEYS[key]}")
            if key not in fields:
                what = "key" if name == "base" else "axis"
                raise SweepError(f"{where}[{name}] {what} {key!r} is not a {kind.name} config key; "
                                 f"accepted: {', '.join(sorted(set(fields) - set(_SWEEP_KEYS)))}")
    for name, axes in (("grid", grid), ("zip", zipped)):
        for key, values in axes.items():
            if not isinstance(values, list):
                raise SweepError(f"{where}[{name}] {key} = {values!r}: an axis is a list of values")
            if not values:
                raise SweepError(f"{where}[{name}] {key} is an empty axis: give at least one value")
    for key in grid.keys() & zipped.keys():
        raise SweepError(f"{where}{key} is both a [grid] and a [zip] axis: give it in one")
    for key in base.keys() & (grid.keys() | zipped.keys()):
        raise SweepError(f"{where}{key} is in [base] and is an axis: give it in one place")
    lengths = {key: len(values) for key, values in zipped.items()}
    if len(set(lengths.values())) > 1:
        raise SweepError(f"{where}[zip] lists of unequal length ("
                         + ", ".join(f"{k}: {n}" for k, n in lengths.items())
                         + "): zip walks its lists together")
    rows = list(zip(*zipped.values())) if zipped else [()]
    cls = kind.config_class()
    for grid_values in itertools.product(*grid.values()):
        for row in rows:
            axes = dict(zip(grid, grid_values)) | dict(zip(zipped, row))
            yield _point(kind, cls, base | axes, axes, where, number)


def _point(kind, cls, params, axes, where, number):
    label = " ".join(f"{k}={_short(v)}" for k, v in axes.items()) or "[base]"
    try:
        config = cls.from_dict(params)
        check = getattr(config, "check_new_run", None)
        if check is not None:
            check()
    except ValueError as exc:  # ConfigError: one line naming the key
        raise SweepError(f"{where}point {label}: {exc}") from None
    resolved = {k: v for k, v in config.to_dict().items() if k not in _SWEEP_KEYS}
    return Point(kind=kind.name, key=run_key(kind.name, resolved), config=resolved,
                 axes={k: config.to_dict().get(k, v) for k, v in axes.items()}, part=number,
                 steps=int(kind.total_steps(config)))


def config_of(point, threads=None):
    """The point's config object, with `threads` OpenMP threads (None: the run's default)."""
    kind = KINDS[point.kind]
    data = dict(point.config)
    if threads is not None:
        data["threads"] = threads
    return kind.config_class().from_dict(data)
