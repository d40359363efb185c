"""End-to-end tests of the `pykolm fit` command (pykolm.cli.fit_command): inputs, outputs, errors."""

import argparse
import errno
import json
import os

import h5py
import meshio
import numpy as np
import pytest

from pykolm.cli import fit_command

L = 20.0
Y = (np.arange(80) + 0.5) * L / 80
XI, ZETA, NOISE = 1.0, 0.8, 0.01


def synthetic():
    q = 2 * np.pi / L
    c = XI**4 - ZETA**4
    harmonics = [(1, 1.0), (3, 0.5), (5, 0.3)]
    local = sum(a * np.cos(m * q * Y) for m, a in harmonics)
    sigma = sum(a * np.cos(m * q * Y) / (1 + (XI * m * q) ** 2 + c * (m * q) ** 4) for m, a in harmonics)
    return local, sigma + NOISE * np.random.default_rng(0).standard_normal(Y.size)


def write_csv(path, with_err=True, columns=("y", "sigma_xy", "sigma_local", "sigma_xy_err")):
    local, sigma = synthetic()
    data = {"y": Y, "sigma_xy": sigma, "sigma_local": local, "sigma_xy_err": np.full(Y.size, NOISE)}
    cols = [c for c in columns if with_err or c != "sigma_xy_err"]
    np.savetxt(path, np.column_stack([data[c] for c in cols]), delimiter=",",
               header=",".join(cols), comments="")
    return path


def write_h5(path, attr_L=True, drop=None):
    local, sigma = synthetic()
    with h5py.File(path, "w") as f:
        if attr_L:
            f.attrs["L"] = L
        g = f.create_group("profiles")
        for name, v in [("y", Y), ("sigma_xy", sigma), ("sigma_local", local),
                        ("sigma_xy_err", np.full(Y.size, NOISE))]:
            if name != drop:
                g[name] = v
    return path


def check_outputs(out, stem, orders=("2nd", "4th")):
    report = json.loads((out / f"{stem}_fit.json").read_text())
    assert report["L"] == pytest.approx(L)
    assert report["best"] == ("4th" if "4th" in orders else "2nd")
    m = report["models"]
    assert set(m) == {"local", *orders}
    if "4th" in orders:
        assert abs(m["4th"]["xi"] - XI) < 4 * m["4th"]["xi_err"]
        assert abs(m["4th"]["zeta"] - ZETA) < 4 * m["4th"]["zeta_err"]
    png = (out / f"{stem}_fit.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    mesh = meshio.read(out / f"{stem}_fit.vtu")
    assert mesh.points.shape == (Y.size, 3)
    np.testing.assert_allclose(mesh.points[:, 0], Y)
    assert (mesh.points[:, 1:] == 0).all()
    assert mesh.cells_dict["line"].shape == (Y.size - 1, 2)
    expected = {"sigma_measured", "sigma_local"} | {f"sigma_{o}" for o in orders}
    assert expected <= set(mesh.point_data)
    np.testing.assert_allclose(mesh.point_data["sigma_local"], synthetic()[0])
    return report


def test_csv_end_to_end(tmp_path, capsys):
    src = write_csv(tmp_path / "run.csv")
    assert fit_command.main([str(src), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "4th" in out and "<- best" in out
    report = check_outputs(tmp_path / "out", "run")
    assert report["weighted"] is True
    assert not list((tmp_path / "out").glob("*.tmp"))


def test_csv_with_a_byte_order_mark(tmp_path):
    """Spreadsheets and pandas' utf-8-sig write a byte-order mark; it is not
    part of the first column's name (else 'y' would be missing)."""
    src = write_csv(tmp_path / "bom.csv")
    src.write_bytes(b"\xef\xbb\xbf" + src.read_bytes())
    data = fit_command.read_profiles(src)
    assert np.array_equal(data["y"], Y) and data["L"] == pytest.approx(L)


def test_csv_without_errors_infers_L_and_order_2(tmp_path):
    src = write_csv(tmp_path / "noerr.csv", with_err=False)
    assert fit_command.main([str(src), "--order", "2", "--out", str(tmp_path)]) == 0
    report = check_outputs(tmp_path, "noerr", orders=("2nd",))
    assert report["weighted"] is False


def test_hdf5_end_to_end(tmp_path):
    src = write_h5(tmp_path / "run.h5")
    assert fit_command.main([str(src), "--order", "both", "--out", str(tmp_path / "o")]) == 0
    check_outputs(tmp_path / "o", "run")
    # without the attribute L is inferred from the centred bins; --L overrides
    src2 = write_h5(tmp_path / "noattr.h5", attr_L=False)
    assert fit_command.main([str(src2), "--out", str(tmp_path / "o")]) == 0
    assert json.loads((tmp_path / "o" / "noattr_fit.json").read_text())["L"] == pytest.approx(L)


def test_inputs_with_the_same_name_get_their_own_outputs(tmp_path):
    """Every run writes result.h5: fitting several must not overwrite one fit
    with the next (it did, silently); parent folders tell them apart."""
    for name in ("n1", "n2"):
        (tmp_path / name).mkdir()
    srcs = [write_h5(tmp_path / name / "result.h5") for name in ("n1", "n2")]
    assert fit_command.main([*map(str, srcs), "--order", "4", "--out", str(tmp_path / "fits")]) == 0
    for name, src in zip(("n1", "n2"), srcs):
        report = check_outputs(tmp_path / "fits", f"{name}_result", orders=("4th",))
        assert report["input"] == str(src)
    assert fit_command.output_stems([tmp_path / "run.csv", tmp_path / "run.h5"]) == ["run_csv", "run_h5"]
    assert fit_command.output_stems([tmp_path / "r.h5"] * 2) == ["r_1", "r_2"]


def test_infer_length():
    assert fit_command.infer_length(Y) == pytest.approx(L)
    assert fit_command.infer_length(np.arange(10) * 0.5) == pytest.approx(5.0)
    with pytest.raises(fit_command.FitCommandError, match="not uniform"):
        fit_command.infer_length(np.array([0.5, 1.0, 2.0]))
    # bins stored as float32 (1e-7 relative) are uniform too, and give L to their rounding
    L_box = 56.3
    centres = ((np.arange(300) + 0.5) * L_box / 300).astype(np.float32)
    assert fit_command.infer_length(centres) == pytest.approx(L_box, rel=1e-6)


@pytest.mark.parametrize("case, message", [
    ("missing_file", "no such file"),
    ("missing_dataset", "missing dataset profiles/sigma_local"),
    ("missing_column", "missing column sigma_local"),
    ("bad_order", "--order"),
    ("wrong_L", "does not cover"),
    ("L_one_bin_long", "exceeds the largest spacing (0.25)"),
    ("L_quarter_bin_short", "a period of 20.0"),
    ("no_args", "required"),
    ("nan_row", "sigma_xy[5]=nan is not accepted: all values must be finite (1 non-finite"),
    ("unsorted", "y must increase from row to row"),
    ("semicolons", "expected comma-separated numbers under a header line"),
    ("prose", "expected comma-separated numbers under a header line"),
])
def test_bad_input_exit_status_2(tmp_path, capsys, case, message):
    if case == "missing_file":
        argv = [str(tmp_path / "nope.h5")]
    elif case == "missing_dataset":
        argv = [str(write_h5(tmp_path / "x.h5", drop="sigma_local"))]
    elif case == "missing_column":
        argv = [str(write_csv(tmp_path / "x.csv", columns=("y", "sigma_xy")))]
    elif case == "bad_order":
        argv = [str(write_csv(tmp_path / "x.csv")), "--order", "3"]
    elif case == "wrong_L":
        argv = [str(write_csv(tmp_path / "x.csv")), "--L", "40"]
    elif case == "L_one_bin_long":
        argv = [str(write_csv(tmp_path / "x.csv")), "--L", repr(L + L / Y.size)]
    elif case == "L_quarter_bin_short":
        argv = [str(write_csv(tmp_path / "x.csv")), "--L", repr(L - L / Y.size / 4)]
    elif case in ("nan_row", "unsorted"):
        path = write_csv(tmp_path / "x.csv")
        rows = path.read_text().splitlines()
        if case == "nan_row":
            fields = rows[6].split(",")
            rows[6] = ",".join([fields[0], "nan", *fields[2:]])
        else:
            rows[3], rows[4] = rows[4], rows[3]
        path.write_text("\n".join(rows) + "\n")
        argv = [str(path)]
    elif case == "semicolons":
        path = write_csv(tmp_path / "x.csv")
        path.write_text(path.read_text().replace(",", ";"))
        argv = [str(path)]
    elif case == "prose":  # numpy's error lists each of 300 bad lines
        path = tmp_path / "notes.csv"
        path.write_text("a\n" + "".join(f"{k},{k},{k}\n" for k in range(300)))
        argv = [str(path)]
    else:
        argv = []
    assert fit_command.main(argv + ["--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pykolm fit: error: ") and len(lines[0]) < 400
    assert message in lines[0] and "Traceback" not in err


def test_hooks_work_in_a_subparser(tmp_path):
    parser = argparse.ArgumentParser(prog="pykolm")
    sub = parser.add_subparsers(dest="command")
    fit_command.add_arguments(sub.add_parser("fit"))
    args = parser.parse_args(["fit", str(write_csv(tmp_path / "s.csv")), "--out", str(tmp_path)])
    assert fit_command.run(args) == 0
    assert (tmp_path / "s_fit.json").is_file()


HEADER = "y,sigma_xy,sigma_local\n"


@pytest.mark.parametrize("name, text, argv, message", [
    ("empty.csv", "", [], "empty.csv: the file holds no header line: expected a line of column "
                          "names (y,sigma_xy,sigma_local[,sigma_xy_err]) and rows of numbers"),
    ("blank.csv", "\n  \n", [], "blank.csv: the file holds no header line"),
    ("header.csv", HEADER, [], "header.csv: no rows of numbers under the header line"),
    ("header.csv", HEADER, ["--L", "20"], "header.csv: no rows of numbers under the header line"),
    ("one.csv", HEADER + "0.5,1,1\n", [], "one.csv: 1 bin(s): a fit needs at least 4"),
    ("three.csv", HEADER + "0.5,1,1\n1.5,2,2\n2.5,1,1\n", ["--L", "3"],
     "three.csv: 3 bin(s): a fit needs at least 4"),
    ("word.csv", HEADER + "0.5,1,1\n1.5,2,x\n2.5,1,1\n", [],
     "word.csv: line 3, column sigma_local: 'x' is not a number"),
    ("gap.csv", HEADER + "0.5,1,1\n1.5,,2\n2.5,1,1\n", [],
     "gap.csv: line 3, column sigma_xy: the cell is empty"),
    ("ragged.csv", HEADER + "0.5,1,1\n1.5,2,2,3\n", [],
     "ragged.csv: line 3 has 4 fields, the header 3"),
    ("twice.csv", "y,sigma_xy,y\n", [], "twice.csv: column y appears twice in the header"),
    ("headless.csv", "0.5,1,1\n1.5,2,2\n", [],
     "headless.csv: line 1 holds numbers, not column names: expected a header line y,sigma_xy,"),
    ("latin1.csv", "y,sigma_xy,sigma_local\n0.5,1,1 # \xb5\n", [],
     "latin1.csv: not a readable CSV file: it is not UTF-8 text (line 2)"),
])
def test_unreadable_csv_is_one_line_naming_the_file(tmp_path, capsys, name, text, argv, message):
    """Through the `pykolm` command: each defect is one line naming the file
    (and the line and column where it has one), exit status 2."""
    from pykolm.cli import main

    path = tmp_path / name
    path.write_bytes(text.encode("latin-1"))
    assert main(["fit", str(path), "--out", str(tmp_path / "o"), *argv]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pykolm fit: error: ") and "Traceback" not in err
    assert f"{path.parent}/{message}" in lines[0]
    assert not (tmp_path / "o").exists() or not list((tmp_path / "o").iterdir())


def test_csv_header_may_be_a_comment_and_comments_are_ignored(tmp_path):
    """numpy.savetxt writes its header as '# y,sigma_xy,...'; text after '#'
    and blank lines are not data."""
    src = write_csv(tmp_path / "plain.csv")
    rows = src.read_text().splitlines()
    commented = tmp_path / "commented.csv"
    commented.write_text("\n".join(["# " + rows[0], *(r + "  # a note" for r in rows[1:3]), "",
                                    *rows[3:]]) + "\n")
    a, b = fit_command.read_profiles(src), fit_command.read_profiles(commented)
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_fit_errors_name_the_file(tmp_path, capsys):
    """A profile the fit refuses (here a y grid that does not cover the box)
    is named by the file it came from."""
    src = write_csv(tmp_path / "x.csv")
    assert fit_command.main([str(src), "--L", "40", "--out", str(tmp_path)]) == 2
    assert f"{src}: y does not cover" in capsys.readouterr().err


def test_hdf5_dataset_of_text_is_refused_by_name(tmp_path, capsys):
    src = write_h5(tmp_path / "t.h5", drop="sigma_xy")
    with h5py.File(src, "a") as f:
        f["profiles/sigma_xy"] = np.array([b"a"] * Y.size)
    assert fit_command.main([str(src), "--out", str(tmp_path)]) == 2
    assert f"{src}: dataset profiles/sigma_xy is not numeric" in capsys.readouterr().err


@pytest.mark.parametrize("code, status", [(errno.ENOSPC, 1), (errno.EDQUOT, 1), (errno.EIO, 1),
                                          (errno.EROFS, 2), (errno.EACCES, 2)])
def test_a_failed_write_names_the_output_file(tmp_path, capsys, monkeypatch, code, status):
    """A full disk or quota or an I/O error is a failed run (1), an output
    place that cannot be written bad input (2); either way the one line names
    the file."""
    from pykolm.cli import main

    src = write_csv(tmp_path / "x.csv")

    def fail(fd):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(os, "fsync", fail)
    assert main(["fit", str(src), "--out", str(tmp_path / "o")]) == status
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [f"pykolm fit: error: cannot write {str(tmp_path / 'o' / 'x_fit.json')!r}: "
                     f"{os.strerror(code)} ({errno.errorcode[code]})"]
    assert list((tmp_path / "o").iterdir()) == []


def test_a_path_that_is_not_a_file_is_named_as_such(tmp_path, capsys):
    from pykolm.cli import main
    assert main(["fit", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.strip() == (f"pykolm fit: error: {tmp_path}: not a regular file "
                                               "(expected a CSV or HDF5 file of profiles)")
    assert main(["fit", str(tmp_path / "absent.csv"), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.strip() == f"pykolm fit: error: {tmp_path / 'absent.csv'}: no such file"
