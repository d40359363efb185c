"""``pykolm fit``: fit local / 2nd / 4th order non-local models to measured profiles.

The command and its file handling; the models and fits are
:func:`pykolm.fem.compare_models`, the figure :func:`pykolm.analysis.figures.plot_fit`.

Input (one or more files):
  HDF5: datasets ``profiles/y`` (bin positions, d0), ``profiles/sigma_xy``,
        ``profiles/sigma_local`` and optionally ``profiles/sigma_xy_err``; the
        box length from the file attribute ``L`` (else ``--L``, else inferred
        from the uniform bin grid). With ``--law LAW.json`` a pykolm result
        without ``profiles/sigma_local`` gets it computed from its measured
        phi(y) and shear_rate(y) (pykolm.analysis.propagator.local_stress;
        the file is not changed: ``pykolm analyze`` writes it).
  CSV:  a header line with columns ``y, sigma_xy, sigma_local`` and optionally
        ``sigma_xy_err`` (a leading ``#`` allowed), then at least
        ``fem._checks.MIN_SAMPLES`` rows of numbers; text after ``#`` and
        blank lines are not data; ``--L`` or inferred the same way.
Inferring L: uniform bins centred in [0, L) give L = y[-1] + y[0]; bins
starting at y = 0 give L = y[-1] + dy.

Output per input ``NAME.EXT`` in ``--out`` (``NAME_EXT`` when two inputs share
NAME): ``NAME_fit.json`` (all fit results),
``NAME_fit.png`` (paper Fig. 3 style) and ``NAME_fit.vtu`` (point data
sigma_measured, sigma_local, sigma_2nd, sigma_4th on the bins), all written
atomically; a table on stdout. Bad input, or an output that cannot be
written (read-only, no permission): exit status 2 and one line ``pykolm fit:
error: ...`` on stderr; a full disk or quota: the same line naming the file,
exit status 1.

Hooks for the ``pykolm`` CLI: :func:`add_arguments` (fills a subparser),
:func:`run` (takes the parsed namespace, returns the exit status) and
:func:`main` (standalone: parses ``argv`` and runs).
"""

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from .._version import __version__, source_revision
from ..fem import _checks, compare_models, profiles_mesh
from ..analysis.figures import plot_fit
from ..runs.atomic import WriteError, atomic_path
from ..runs.results import profile_attributes
from .common import write_failure_status

PROG = "pykolm fit"
_ORDERS = {"2": (0, 2), "4": (0, 4), "both": (0, 2, 4)}


class FitCommandError(Exception):
    """A user-facing error: printed as one line, exit status 2."""


def add_arguments(parser):
    """Add the ``pykolm fit`` arguments to an ``argparse`` parser (or subparser)."""
    parser.add_argument("profiles", nargs="+", metavar="PROFILES",
                        help="HDF5 (profiles/y, profiles/sigma_xy, profiles/sigma_local"
                             "[, profiles/sigma_xy_err]) or CSV (y,sigma_xy,sigma_local"
                             "[,sigma_xy_err]) profile files")
    parser.add_argument("--order", default="both", type=_order,
                        help="non-local order to fit besides the local model: 2, 4 or both "
                             "(default both)")
    parser.add_argument("--out", default=".", metavar="DIR",
                        help="output directory for NAME_fit.{json,png,vtu} (default .)")
    parser.add_argument("--L", type=float, default=None, dest="L",
                        help="box length in d0 (default: file attribute L, else inferred "
                             "from the bin grid)")
    parser.add_argument("--n-elements", type=int, default=None, dest="n_elements",
                        help="FEM elements (default max(256, 2 * number of bins))")
    parser.add_argument("--law", default=None, metavar="LAW.json",
                        help="calibrated law (pykolm calibrate): computes sigma_local of a "
                             "result.h5 that has none")
    return parser


def run(args):
    """Run the fits for parsed arguments; returns the exit status (0 ok, 1 a
    full disk or quota, 2 bad input or an output that cannot be written)."""
    try:
        orders = _ORDERS[_order(str(args.order))]
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise FitCommandError(f"--out {str(out)!r} is a file: expected a directory for the fits")
        out.mkdir(parents=True, exist_ok=True)
        paths = [Path(p) for p in args.profiles]
        law = _law(getattr(args, "law", None))
        for path, stem in zip(paths, output_stems(paths)):
            try:
                _fit_one(path, stem, orders, out, args.L, args.n_elements, law)
            except (TypeError, KeyError) as exc:  # an HDF5 file whose parts are not ours
                raise FitCommandError(f"cannot read {str(path)!r} as profiles: {_one_line(exc)}") from None
    except WriteError as exc:   # a file that could not be written
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return write_failure_status(exc)
    except (FitCommandError, ValueError, OSError, argparse.ArgumentTypeError) as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    return 0


def output_stems(paths):
    """A distinct output name for each input: its stem (run.h5 -> run); with
    its suffix when that tells them apart (run.csv, run.h5 -> run_csv,
    run_h5); else with as many parent folders as it takes (a/result.h5,
    b/result.h5 -> a_result, b_result); the same file twice gets _1, _2."""
    full = [Path(os.path.abspath(p)) for p in paths]
    for depth in range(max(len(p.parts) for p in full) if full else 1):
        for suffix in (False, True):
            stems = ["_".join([*p.parent.parts[len(p.parent.parts) - depth:], p.stem]
                              + ([p.suffix[1:]] if suffix and p.suffix else []))
                     for p in full]
            if len(set(stems)) == len(stems):
                return stems
    return [f"{p.stem}_{k + 1}" for k, p in enumerate(full)]


def main(argv=None):
    """Standalone entry point: ``main(["run.h5", "--order", "4"])``; returns the exit status."""
    parser = _Parser(prog=PROG, description="Fit non-local stress models to measured profiles.")
    add_arguments(parser)
    try:
        args = parser.parse_args(argv)
    except FitCommandError as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    return run(args)


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise FitCommandError(message)


def _order(value):
    if value not in _ORDERS:
        raise argparse.ArgumentTypeError(f"--order {value!r} is not accepted: use 2, 4 or both")
    return value


def _one_line(exc):
    return " ".join(str(exc).split())


def _law(path):
    """The CalibratedLaw of --law (None without it)."""
    if path is None:
        return None
    import warnings

    from ..analysis.law import load_law
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # a rejected fit is said by pykolm calibrate
            return load_law(path)
    except FileNotFoundError as exc:
        raise FitCommandError(str(exc)) from None


def _fit_one(path, stem, orders, out, L_arg, n_elements, law=None):
    data = read_profiles(path, L_arg, law)
    try:
        cmp = compare_models(data["y"], data["sigma_xy"], data["sigma_local"], data["L"],
                             orders=orders, sigma_err=data["sigma_xy_err"], n_elements=n_elements)
    except ValueError as exc:   # names the parameter and the value, not the file
        raise FitCommandError(f"{path}: {exc}") from None
    law_of = data["local_law"] or {}
    print(f"{path}: L = {data['L']:.6g} d0, {data['y'].size} bins, "
          f"{'weighted by sigma_xy_err' if data['sigma_xy_err'] is not None else 'unweighted'}"
          + (f"; sigma_local of the law {law_of.get('law_file') or '(no file)'} "
             f"(sha256 {str(law_of.get('law_sha256', ''))[:12]}, phi_J = {law_of.get('law_phi_J')})"
             if law_of else ""))
    print(cmp.table())
    _write_json(out / f"{stem}_fit.json", _report(path, data, cmp))
    plot_fit(data["y"], data["sigma_xy"], cmp, data["L"], out / f"{stem}_fit.png",
             sigma_xy_err=data["sigma_xy_err"], title=f"{stem}: best model {cmp.best} (AIC)")
    fields = {"sigma_measured": data["sigma_xy"], "sigma_local": data["sigma_local"]}
    for name in ("2nd", "4th"):
        if name in cmp.fits:
            fields[f"sigma_{name}"] = cmp.fits[name].sigma_fit
    if data["sigma_xy_err"] is not None:
        fields["sigma_measured_err"] = data["sigma_xy_err"]
    with atomic_path(out / f"{stem}_fit.vtu") as tmp:
        profiles_mesh(data["y"], fields).write(tmp, file_format="vtu")


def read_profiles(path, L=None, law=None):
    """Read y, sigma_xy, sigma_local, sigma_xy_err (or None) and L from an HDF5 or CSV file;
    an HDF5 pykolm result without sigma_local gets it from `law` (a
    CalibratedLaw) where given.

    Returns a dict; raises :class:`FitCommandError` for a missing file, dataset
    or column, or when L can be neither read nor inferred.
    """
    path = Path(path)
    if not path.exists():
        raise FitCommandError(f"{path}: no such file")
    if not path.is_file():
        raise FitCommandError(f"{path}: not a regular file (expected a CSV or HDF5 file of profiles)")
    if path.suffix.lower() in (".h5", ".hdf5", ".hdf"):
        data, L_file, local_law = _read_hdf5(path, law)
    else:
        data, L_file, local_law = _read_csv(path), None, None
    for key, column in data.items():
        if column is not None:
            try:
                _checks.finite_array(key, column)
            except ValueError as exc:  # names the column, the row and the value
                raise FitCommandError(f"{path}: {exc}") from None
    if data["y"].size < _checks.MIN_SAMPLES:
        raise FitCommandError(f"{path}: {data['y'].size} bin(s): a fit needs at least "
                              f"{_checks.MIN_SAMPLES} samples of the period")
    if not np.all(np.diff(data["y"]) > 0):
        raise FitCommandError(f"{path}: y must increase from row to row (sorted bins)")
    L = L if L is not None else L_file
    data["L"] = float(L) if L is not None else infer_length(data["y"], path)
    data["local_law"] = local_law   # what made sigma_local, where recorded
    return data


def infer_length(y, path="y"):
    """Box length from a uniform bin grid: centred bins L = y[-1] + y[0], bins from 0 L = y[-1] + dy."""
    y = np.asarray(y, dtype=float)
    if y.size < 2:
        raise FitCommandError(f"{path}: cannot infer L from {y.size} bin(s); give --L")
    dy = np.diff(y)
    h = dy.mean()
    tol = _checks.grid_tolerance(y.size * h, h)
    if not _checks.is_uniform(dy, tol):
        raise FitCommandError(f"{path}: the bins are not uniform, cannot infer L; give --L")
    if abs(y[0] - h / 2) <= tol:
        return float(y[-1] + y[0])
    if abs(y[0]) <= tol:
        return float(y[-1] + h)
    raise FitCommandError(f"{path}: the first bin y[0]={float(y[0])!r} is neither centred (dy/2) nor at 0, "
                       "cannot infer L; give --L")


def _local_stress_of(path, law):
    """sigma_local of the pykolm result at `path` with the shear law of `law`."""
    from ..analysis.propagator import local_stress
    from ..runs.results import load_result
    return local_stress(load_result(path).profiles, law.sigma_xy)


def _read_hdf5(path, law=None):
    import h5py

    names = {"y": "profiles/y", "sigma_xy": "profiles/sigma_xy",
             "sigma_local": "profiles/sigma_local", "sigma_xy_err": "profiles/sigma_xy_err"}
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise FitCommandError(f"{path}: not a readable HDF5 file ({exc})") from None
    with f:
        data = {}
        for key, name in names.items():
            if name not in f:
                if key == "sigma_xy_err":
                    data[key] = None
                    continue
                if key == "sigma_local" and law is not None:
                    data[key] = None   # computed below, once the file is closed
                    continue
                hint = ("; a pykolm run's result.h5 holds the measured profiles only: add the "
                        "local law's prediction from a simple-shear calibration as "
                        "profiles/sigma_local (pykolm analyze), or give --law"
                        if key == "sigma_local" else "")
                raise FitCommandError(f"{path}: missing dataset {name}{hint}")
            try:
                data[key] = np.asarray(f[name][()], dtype=float).ravel()
            except (TypeError, ValueError, AttributeError):   # text, compound, a group
                raise FitCommandError(f"{path}: dataset {name} is not numeric") from None
        L = f.attrs.get("L", f["profiles"].attrs.get("L"))
    if data["sigma_local"] is not None:   # the law pykolm analyze recorded on it, if any
        attrs = profile_attributes(path, "sigma_local")
        local_law = {k: attrs[k] for k in LAW_ATTRIBUTES if k in attrs} or None
    else:
        data["sigma_local"] = _local_stress_of(path, law)
        local_law = {"law_sha256": law.origin.get("sha256", ""), "law_file": law.origin.get("path", ""),
                     "law_phi_J": law.phi_J}
    return data, (None if L is None else float(np.asarray(L))), local_law


#: what a result's profiles/sigma_local records of the law that made it (pykolm analyze)
LAW_ATTRIBUTES = ("law_sha256", "law_file", "law_phi_J")


def _read_csv(path):
    """The columns of a CSV file: a header line of column names (a leading
    '#' allowed, as numpy.savetxt writes it), then rows of numbers; text
    after '#' and blank lines are not data."""
    try:
        # utf-8-sig: spreadsheets and pandas write a byte-order mark, which
        # would otherwise stick to the first column's name
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        line = exc.object[:exc.start].count(b"\n") + 1
        raise FitCommandError(f"{path}: not a readable CSV file: it is not UTF-8 text "
                              f"(line {line})") from None
    lines = [(k, raw) for k, raw in enumerate(text.splitlines(), 1) if raw.strip()]
    if not lines:
        raise FitCommandError(f"{path}: the file holds no header line: expected a line of column "
                              "names (y,sigma_xy,sigma_local[,sigma_xy_err]) and rows of numbers")
    (_, header), rows = lines[0], [(k, raw.split("#", 1)[0]) for k, raw in lines[1:]]
    cols = [c.strip() for c in header.strip().removeprefix("#").split("#", 1)[0].split(",")]
    if all(_is_number(c) for c in cols):
        raise FitCommandError(f"{path}: line {lines[0][0]} holds numbers, not column names: "
                              "expected a header line y,sigma_xy,sigma_local[,sigma_xy_err]")
    twice = sorted({c for c in cols if cols.count(c) > 1})
    if twice:
        raise FitCommandError(f"{path}: column {', '.join(twice)} appears twice in the header")
    rows = [(k, [cell.strip() for cell in row.split(",")]) for k, row in rows if row.strip()]
    if not rows:
        raise FitCommandError(f"{path}: no rows of numbers under the header line")
    expected = "expected comma-separated numbers under a header line of column names"
    table = np.empty((len(rows), len(cols)))
    for r, (k, cells) in enumerate(rows):
        if len(cells) != len(cols):
            raise FitCommandError(f"{path}: line {k} has {len(cells)} fields, the header "
                                  f"{len(cols)}: {expected}")
        for c, cell in enumerate(cells):
            try:
                table[r, c] = float(cell)
            except ValueError:
                what = "the cell is empty" if not cell else f"{_shorten(cell)!r} is not a number"
                raise FitCommandError(f"{path}: line {k}, column {cols[c]}: {what}: {expected}") from None
    data = {}
    for key in ("y", "sigma_xy", "sigma_local", "sigma_xy_err"):
        if key not in cols:
            if key == "sigma_xy_err":
                data[key] = None
                continue
            raise FitCommandError(f"{path}: missing column {key} (columns: {', '.join(cols)})")
        data[key] = table[:, cols.index(key)]
    return data


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def _shorten(text, limit=40):
    return text if len(text) <= limit else text[:limit] + "..."


def _report(path, data, cmp):
    return _clean({
        "input": str(path), "L": data["L"], "n_bins": int(data["y"].size),
        "weighted": data["sigma_xy_err"] is not None, "units": {"y": "d0", "xi": "d0", "zeta": "d0"},
        "best": cmp.best, "delta_aic": cmp.delta_aic, "akaike_weights": cmp.akaike_weights,
        "local_law": data["local_law"],   # the law of sigma_local, where recorded
        "models": {name: f.summary() for name, f in cmp.fits.items()},
        "pykolm_version": __version__,  # of the code that ran, as run results record it
        "pykolm_source": source_revision(),
    })


def _clean(obj):
    """JSON-safe copy: non-finite floats become None, numpy scalars Python ones."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _write_json(path, report):
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")

