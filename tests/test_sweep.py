"""Sweep files -> points -> keys (pykolm.study.sweep): the points a file holds,
keys that depend on the resolved config only, and bad files refused with one
line before anything runs."""
import json
import os
import subprocess
import sys
import textwrap

import pytest

from pykolm.study import sweep
from pykolm.study.sweep import SweepError, load_sweep_file, resolve, run_key

BASE = dict(kind="kolmogorov", N=64, phi=0.8, mode=1, window=[0.5, 1.0], n_blocks=4, sample_every=5)


def write(tmp_path, text, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def test_grid_and_zip_give_their_product_in_file_order():
    points = resolve({"base": BASE, "grid": {"amplitude": [0.05, 0.025], "seed": [0, 1]},
                      "zip": {"dt": [0.1, 0.05], "fire_ftol": [1e-12, 1e-11]}})
    got = [(p.config["amplitude"], p.config["seed"], p.config["dt"], p.config["fire_ftol"]) for p in points]
    expected = [(a, s, dt, f) for a in (0.05, 0.025) for s in (0, 1)
                for dt, f in ((0.1, 1e-12), (0.05, 1e-11))]
    assert got == expected
    assert len({p.key for p in points}) == 8
    # each point is its kind's resolved config: the defaults filled in, the steps its window's
    p = points[0]
    assert p.config["ratio"] == 1.4 and "output" not in p.config and "threads" not in p.config
    assert p.steps == round(1.0 / (0.05 * 0.1)) and p.particle_steps == 64 * p.steps
    assert p.axes == {"amplitude": 0.05, "seed": 0, "dt": 0.1, "fire_ftol": 1e-12}


def test_parts_hold_a_whole_study(tmp_path):
    path = write(tmp_path, """
        [[part]]
        [part.base]
        kind = "kolmogorov"
        N = 64
        phi = 0.8
        window = [0.5, 1.0]
        n_blocks = 4
        sample_every = 5
        [part.grid]
        amplitude = [0.05, 0.025]

        [[part]]
        [part.base]
        kind = "shear"
        N = 64
        phi = 0.8
        rate = 0.01
        window = [0.05, 0.1]
        samples = 20
        n_blocks = 4
        [part.zip]
        seed = [0, 1, 2]
        """)
    s = load_sweep_file(path)
    assert [(p.kind, p.part) for p in s.points] == [("kolmogorov", 1)] * 2 + [("shear", 2)] * 3
    assert s.points[2].steps == round(0.1 / (0.01 * 0.1))
    assert s.text == path.read_text()


def test_key_is_the_resolved_config_not_its_spelling(tmp_path):
    a = write(tmp_path, """
        [base]
        kind = "kolmogorov"
        N = 64
        phi = 0.8
        amplitude = 1e-1
        window = [1, 3]
        n_blocks = 4
        sample_every = 5
        [grid]
        seed = [3]
        """, "a.toml")
    # other order, 0.1 for 1e-1, floats for integers, a default spelled out
    b = write(tmp_path, """
        [grid]
        seed = [3]
        [base]
        window = [1.0, 3.0]
        sample_every = 5
        n_blocks = 4
        amplitude = 0.1
        ratio = 1.4
        phi = 0.80
        N = 64
        kind = "kolmogorov"
        """, "b.toml")
    (pa,), (pb,) = load_sweep_file(a).points, load_sweep_file(b).points
    assert pa.key == pb.key
    assert resolve({"base": dict(BASE, amplitude=0.05, seed=4)})[0].key != pa.key


def test_where_and_on_how_many_threads_a_point_runs_do_not_change_its_key():
    plain = dict(BASE, amplitude=0.05)
    key = resolve({"base": plain})[0].key
    resolved = resolve({"base": plain})[0].config
    assert run_key("kolmogorov", dict(resolved, threads=3, output="/elsewhere")) == key
    # the checkpoint cadence and the skin chunk and order the run's sums: other last bits
    for change in ({"checkpoint_every": 7}, {"skin": 0.3}, {"fire_ftol": 1e-11}):
        assert resolve({"base": dict(plain, **change)})[0].key != key


def test_canonical_form_and_a_pinned_key():
    # what the key hashes, spelled out: a change here renames every run directory
    config = {"b": [1.0, 2.5], "a": 1e-3, "c": "x", "d": True, "e": 3}
    assert sweep.canonical_json(config) == '{"a":0.001,"b":[1,2.5],"c":"x","d":true,"e":3}'
    import hashlib
    text = '{"config":' + sweep.canonical_json(config) + ',"kind":"kolmogorov"}'
    assert run_key("kolmogorov", config) == hashlib.sha256(text.encode()).hexdigest()[:16]
    assert run_key("kolmogorov", config) == "3e743e9b34f43339"
    with pytest.raises(ValueError, match="finite"):
        sweep.canonical_json({"a": float("nan")})


def test_key_is_the_same_in_another_process():
    point = resolve({"base": dict(BASE, amplitude=0.05)})[0]
    code = ("import json, sys; from pykolm.study.sweep import run_key; "
            "print(run_key('kolmogorov', json.loads(sys.argv[1])))")
    # another hash seed and the dict's keys in reverse order
    reversed_config = dict(reversed(list(point.config.items())))
    out = subprocess.run([sys.executable, "-c", code, json.dumps(reversed_config)], check=True,
                         capture_output=True, text=True, env=dict(os.environ, PYTHONHASHSEED="12345"))
    assert out.stdout.strip() == point.key


BAD = [
    ("unknown key", {"base": dict(BASE, colour=1)}, "[base] key 'colour' is not a kolmogorov config key"),
    ("axis over a missing key", {"base": BASE, "grid": {"wavenumber": [1]}},
     "[grid] axis 'wavenumber' is not a kolmogorov config key"),
    ("empty axis", {"base": BASE, "grid": {"seed": []}}, "[grid] seed is an empty axis"),
    ("axis not a list", {"base": BASE, "zip": {"seed": 3}}, "an axis is a list of values"),
    ("mixed kinds", {"base": BASE, "grid": {"kind": ["kolmogorov", "shear"]}},
     "one part holds one kind"),
    ("grid and zip over one key", {"base": BASE, "grid": {"seed": [1]}, "zip": {"seed": [2]}},
     "seed is both a [grid] and a [zip] axis"),
    ("zip lists of unequal length", {"base": BASE, "zip": {"seed": [1, 2], "dt": [0.1]}},
     "[zip] lists of unequal length (seed: 2, dt: 1)"),
    ("parts that collide", {"part": [{"base": BASE, "grid": {"seed": [0, 1]}},
                                     {"base": dict(BASE, ratio=1.4), "grid": {"seed": [1, 2]}}]},
     "[[part]] 1 and [[part]] 2 both hold the point seed=1"),
    ("one point twice", {"base": BASE, "grid": {"amplitude": [0.001, 1e-3]}},
     "the point amplitude=0.001 comes twice"),
    ("no kind", {"base": {"N": 64}}, "[base] has no kind"),
    ("unknown kind", {"base": dict(BASE, kind="poiseuille")}, "kind='poiseuille': expected one of"),
    ("output set", {"base": dict(BASE, output="x")}, "output is set by the sweep"),
    ("threads set", {"base": BASE, "grid": {"threads": [1, 2]}}, "threads is set by --threads-per-worker"),
    ("base and axis", {"base": dict(BASE, seed=1), "grid": {"seed": [2]}},
     "seed is in [base] and is an axis"),
    ("a point its config refuses", {"base": BASE, "grid": {"ratio": [1.4, 0.5]}},
     "point ratio=0.5: ratio=0.5"),
    ("unknown table", {"base": BASE, "grids": {"seed": [1]}}, "unknown table or key 'grids'"),
    ("parts and a base", {"base": BASE, "part": [{"base": BASE}]}, "top-level base beside [[part]]"),
]


@pytest.mark.parametrize("data, message", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_sweeps_are_refused_with_one_line(data, message):
    with pytest.raises(SweepError) as info:
        resolve(data)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_a_bad_file_is_refused_by_name(tmp_path):
    path = write(tmp_path, "[base\nkind = 1")
    with pytest.raises(SweepError, match=r"sweep file '.*sweep.toml' is not valid TOML"):
        load_sweep_file(path)
    with pytest.raises(SweepError, match="does not exist"):
        load_sweep_file(tmp_path / "missing.toml")
    path = write(tmp_path, '[base]\nkind = "kolmogorov"\nN = 64\n[grid]\nseed = []\n')
    with pytest.raises(SweepError, match=r"^sweep file '.*': \[grid\] seed is an empty axis"):
        load_sweep_file(path)


def test_a_kind_this_pykolm_lacks_is_refused(monkeypatch):
    missing = sweep.Kind("vortex", "pykolm.no_such_module", "C", "run", "m:f")
    monkeypatch.setitem(sweep.KINDS, "vortex", missing)
    with pytest.raises(SweepError, match=r"kind='vortex': this pykolm has no vortex runs "
                                         r"\(pykolm.no_such_module is not installed\)"):
        resolve({"base": {"kind": "vortex"}})
