"""The analysis of a study (pykolm.analysis.study_analysis) on synthetic
results whose sigma_xy is the local stress filtered by a known propagator:
alpha(q_n), Eq. (6) with and without |q|, the non-local fits, the local
profiles written into result.h5 and analysis.h5 written atomically and
reproducibly."""
import types

import h5py
import numpy as np
import pytest

import pykolm
from pykolm.analysis import study_analysis as sa
from pykolm.fem import LocalLaw, nonlocal_symbol
from pykolm.runs import profiles as prof
from pykolm.runs.results import FOURIER, PROFILES, SERIES, KolmogorovResult, load_result, write_result

PHI_J = 0.842
LAW = types.SimpleNamespace(
    sigma_xy=LocalLaw(etabar=2.0, a=0.3, b=2.0, c=10.0, phi_J=PHI_J),
    sigma_yy=LocalLaw(etabar=1.0, a=0.3, b=2.0, c=10.0, phi_J=PHI_J), phi_J=PHI_J)
TRUE = dict(alpha0=1.0, psi=0.6, xi=1.5)   # Eq. (6), lengths in d0
L, N_BINS, N_BLOCKS = 60.0, 60, 8


def true_alpha(q):
    return TRUE["alpha0"] + TRUE["psi"] * np.abs(q) - (TRUE["xi"] * q) ** 2


def filtered(sigma_local, propagator):
    """sigma(y) whose Fourier component at each wave number k is
    propagator(k) times that of sigma_local (a periodic profile on L)."""
    c = np.fft.rfft(sigma_local)
    k = 2 * np.pi * np.arange(c.size) / L
    return np.fft.irfft(c * propagator(k), n=sigma_local.size)


def synthetic_result(mode, *, rng, amplitude=1e-2, phi=0.80, noise=0.01, propagator=true_alpha,
                     n_blocks=N_BLOCKS):
    """A KolmogorovResult on L = 60 d0 with 60 bins: gdot = A q cos(q y),
    phi = phi + 0.005 cos(2 q y), sigma_xy the local stress filtered by
    `propagator`, sigma_yy uniform (as the y balance makes it); each block
    with independent noise (`noise` relative to each profile's scale)."""
    y = prof.bin_centres(L, N_BINS)
    q = 2 * np.pi * mode / L
    clean = dict(phi=phi + 0.005 * np.cos(2 * q * y), shear_rate=amplitude * q * np.cos(q * y))
    clean["sigma_xy"] = filtered(LAW.sigma_xy.stress(clean["phi"], clean["shear_rate"]), propagator)
    clean["sigma_yy"] = np.full(N_BINS, float(np.mean(np.abs(LAW.sigma_yy.stress(
        clean["phi"], clean["shear_rate"])))))
    clean["v_x"] = amplitude * np.sin(q * y)
    clean["u"] = clean["v_x"]
    clean["sigma_xx"] = clean["sigma_yy"]
    clean["number_density"] = clean["phi"] / 0.7
    clean["drag"] = np.gradient(clean["sigma_xy"], y)
    blocks = {}
    for k, v in clean.items():
        scale = np.abs(v).max() or 1.0
        blocks[k] = v + noise * scale * rng.standard_normal((n_blocks, N_BINS))
    blocks["phi"] = clean["phi"] + 1e-4 * rng.standard_normal((n_blocks, N_BINS))
    profiles = {k: v.mean(axis=0) for k, v in blocks.items()}
    errors = {k: v.std(axis=0, ddof=1) / np.sqrt(n_blocks) for k, v in blocks.items()}
    profiles["sigma_xy_mop"], errors["sigma_xy_mop"] = profiles["sigma_xy"], errors["sigma_xy"]
    profiles["y"], errors["y"] = y, np.zeros(N_BINS)
    profiles["y_edges"], errors["y_edges"] = y - L / N_BINS / 2, np.zeros(N_BINS)
    fourier = {k: prof.fourier_coefficients(profiles[k], L, mode) for k in FOURIER}
    series = {k: np.arange(4, dtype=float) for k in SERIES}
    cfg = pykolm.KolmogorovConfig(N=4096, phi=phi, amplitude=amplitude, mode=mode, n_blocks=n_blocks)
    return KolmogorovResult(config=cfg, profiles={k: profiles[k] for k in PROFILES},
                            errors={k: errors[k] for k in PROFILES}, fourier=fourier,
                            fourier_err={k: np.abs(v) * 0.01 for k, v in fourier.items()},
                            series=series, steady=dict(steady=True, details="synthetic"),
                            momentum_residual=0.0, momentum_residual_mop=0.0,
                            metadata=dict(L=L, q_n=q, n_bins=N_BINS), blocks=blocks)


def synthetic_study(directory, modes=(1, 2, 3, 4, 5, 6), amplitudes=(1e-2,), phis=(0.80,), seed=0,
                    **kw):
    """(key, result path) of one synthetic result per (phi, A, mode), written
    under directory/runs/KEY/result.h5."""
    rng = np.random.default_rng(seed)
    runs = []
    for phi in phis:
        for A in amplitudes:
            for n in modes:
                key = f"phi{phi:g}-A{A:g}-n{n}"
                path = directory / "runs" / key / "result.h5"
                write_result(path, synthetic_result(n, rng=rng, amplitude=A, phi=phi, **kw))
                runs.append((key, path))
    return runs


def test_alpha_and_eq6_recover_the_known_propagator(tmp_path):
    """alpha(q_n) of each run is the propagator within its error, and Eq. (6)
    with the |q| term gives alpha0, psi, xi back within their errors."""
    runs = synthetic_study(tmp_path)
    frames = sa.tables(sa.analyze_runs(runs, LAW))
    alpha = frames["alpha"]
    pull = (alpha["alpha_xy"] - true_alpha(alpha["q_n"])) / alpha["alpha_xy_err"]
    assert np.all(np.abs(pull) < 4), pull.tolist()
    assert np.all(np.abs(alpha["alpha_xy_phase"]) < 0.05)
    assert np.allclose(alpha["q_n"], 2 * np.pi * alpha["mode"] / L)
    eq6 = frames["eq6"].set_index("model")
    fit = eq6.loc["with_abs_q"]
    for name in ("alpha0", "psi", "xi"):
        assert abs(fit[name] - TRUE[name]) < 3 * fit[f"{name}_err"], (name, fit[name], fit[f"{name}_err"])
        assert fit[f"{name}_err"] < 0.3 * TRUE[name]   # a measurement, not a bound
    # the data hold a |q| term: the AIC prefers the model with it
    assert bool(fit["preferred"]) and not bool(eq6.loc["without_abs_q", "preferred"])
    assert eq6.loc["without_abs_q", "delta_aic"] > 10
    assert frames["lengths"]["eq6_psi"].iloc[0] == pytest.approx(fit["psi"])


def test_without_a_linear_term_the_aic_prefers_the_quadratic_model(tmp_path):
    runs = synthetic_study(tmp_path, propagator=lambda q: 1.0 - (1.2 * q) ** 2)
    eq6 = sa.tables(sa.analyze_runs(runs, LAW))["eq6"].set_index("model")
    assert bool(eq6.loc["without_abs_q", "preferred"])
    quad = eq6.loc["without_abs_q"]
    assert abs(quad["xi"] - 1.2) < 3 * quad["xi_err"] and quad["psi"] == 0.0
    lin = eq6.loc["with_abs_q"]
    assert abs(lin["psi"]) < 3 * lin["psi_err"]
    assert 0 < eq6.loc["with_abs_q", "delta_aic"] < 3   # one parameter more, chi2 about 1 lower


def test_a_propagator_rising_with_q_gives_a_negative_xi_squared_and_says_so(tmp_path):
    """alpha = 1 + (0.8 q)^2: the q^2 coefficient is kept (xi_squared ~ -0.64)
    with its error, xi is NaN and status says why."""
    runs = synthetic_study(tmp_path, propagator=lambda q: 1.0 + (0.8 * q) ** 2)
    quad = sa.tables(sa.analyze_runs(runs, LAW))["eq6"].set_index("model").loc["without_abs_q"]
    assert abs(quad["xi_squared"] + 0.64) < 3 * quad["xi_squared_err"] < 0.3
    assert np.isnan(quad["xi"]) and np.isnan(quad["xi_err"])
    assert quad["status"] == (f"fitted; xi = NaN: xi_squared = {quad['xi_squared']:.3g} < 0 "
                              "(alpha rises with q^2 instead of falling)")


def test_the_nonlocal_fits_recover_xi_of_a_second_order_material(tmp_path):
    """sigma_xy filtered by the 2nd-order symbol 1 / (1 + xi^2 q^2): the
    2nd-order fit gives xi back within its error at every mode."""
    xi = 1.3
    runs = synthetic_study(tmp_path, modes=(1, 2, 3), noise=0.003,
                           propagator=lambda q: 1.0 / nonlocal_symbol(q, xi, None))
    fits = sa.tables(sa.analyze_runs(runs, LAW))["nonlocal_fits"]
    assert (fits["error"] == "").all()
    assert np.all(np.abs(fits["xi_2nd"] - xi) < 4 * fits["xi_err_2nd"]), fits[["xi_2nd", "xi_err_2nd"]]
    assert set(fits["best"]) <= {"2nd", "4th"}
    assert np.all(fits["aic_local"] > fits["aic_2nd"])


def test_alpha_yy_is_zero_for_a_uniform_normal_stress(tmp_path):
    """The synthetic sigma_yy is uniform (the y balance): alpha_yy at 2 q_n
    is 0 within its error, while the local normal stress is modulated."""
    runs = synthetic_study(tmp_path, modes=(1, 2, 3))
    alpha = sa.tables(sa.analyze_runs(runs, LAW))["alpha"]
    assert np.allclose(alpha["q_2n"], 2 * alpha["q_n"])
    assert np.all(np.abs(alpha["alpha_yy"]) < 4 * alpha["alpha_yy_err"])
    assert np.all(alpha["sigma_yy_local_2q_n"] > 0)


def test_local_profiles_are_written_into_each_result_and_rewritten_identically(tmp_path):
    runs = synthetic_study(tmp_path, modes=(1, 2))
    analyses = sa.analyze_runs(runs, LAW)
    path = runs[0][1]
    first = path.read_bytes()
    with h5py.File(path, "r") as f:
        d = f["profiles/sigma_local"]
        assert d.attrs["units"] == "k" and "local shear stress" in d.attrs["description"]
        assert "profiles/sigma_yy_local_err" in f and "blocks/sigma_xy" in f and "series/step" in f
    result = load_result(path)
    np.testing.assert_allclose(result.profiles["sigma_local"], analyses[0].sigma_local)
    np.testing.assert_allclose(
        result.profiles["sigma_local"],
        pykolm.local_stress({k: v.mean(axis=0) for k, v in result.blocks.items()}, LAW.sigma_xy))
    np.testing.assert_allclose(result.profiles["sigma_yy_local"],
                               np.abs(LAW.sigma_yy.stress(result.profiles["phi"],
                                                          result.profiles["shear_rate"])), rtol=1e-12)
    assert np.all(result.errors["sigma_local"] > 0)
    sa.analyze_runs(runs, LAW)
    assert path.read_bytes() == first


def test_analysis_files_are_identical_when_written_twice(tmp_path):
    runs = synthetic_study(tmp_path, modes=(1, 2, 3), amplitudes=(1e-2, 1e-3))
    attrs = dict(law_file="law.json", law_phi_J=PHI_J)
    outputs = []
    for out in (tmp_path / "a", tmp_path / "b"):
        frames = sa.tables(sa.analyze_runs(runs, LAW))
        written = sa.write_analysis(out, frames, attrs)
        outputs.append({p.name: p.read_bytes() for p in written})
    assert outputs[0] == outputs[1]
    assert set(outputs[0]) == {f"{t}.csv" for t in sa.TABLES} | {"analysis.h5"}
    back = sa.read_analysis(tmp_path / "a" / "analysis.h5")
    np.testing.assert_array_equal(back["alpha"]["alpha_xy"], frames["alpha"]["alpha_xy"])
    assert list(back["eq6"]["model"]) == list(frames["eq6"]["model"])
    with h5py.File(tmp_path / "a" / "analysis.h5", "r") as f:
        assert f.attrs["law_phi_J"] == PHI_J
        assert f["alpha/alpha_xy_err"].attrs["description"].startswith("jackknife")
        assert f["eq6/psi"].attrs["units"] == "d0"
    assert len(back["eq6"]) == 4   # two groups (one per A), two models each


def test_an_interrupted_write_leaves_no_half_written_file(tmp_path, monkeypatch):
    runs = synthetic_study(tmp_path, modes=(1, 2, 3))
    frames = sa.tables(sa.analyze_runs(runs, LAW))
    out = tmp_path / "out"
    sa.write_analysis(out, frames, {})
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    calls = []

    def interrupt(series):
        calls.append(1)
        if len(calls) == 5:
            raise KeyboardInterrupt
        return original(series)

    original = sa._column
    monkeypatch.setattr(sa, "_column", interrupt)
    frames["alpha"].loc[0, "alpha_xy"] = 99.0
    with pytest.raises(KeyboardInterrupt):
        sa.write_analysis(out, frames, {})
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(after) == set(before)   # no temporary file left
    assert after["analysis.h5"] == before["analysis.h5"]


@pytest.mark.parametrize("flags", [[True, False, np.nan], [1.0, 0.0, np.nan]],
                         ids=["as analysed", "as read back from analysis.h5"])
def test_lengths_are_the_means_of_the_runs_off_their_bounds(flags):
    """Of a group's three runs, the first fit sits on a bound and the third has
    none: the lengths are those of the second run (the only one left)."""
    import pandas as pd

    group = dict(phi=0.8, amplitude=1e-2, N=100)
    fits = pd.DataFrame([dict(key=str(i), **group, mode=i + 1,
                              **{f"{c}_{o}": v for o in ("2nd", "4th")
                                 for c, v in (("xi", xi), ("xi_err", 0.1), ("at_bound", flag))},
                              zeta_4th=xi / 2, zeta_low_4th=xi / 2 - 0.2, zeta_high_4th=xi / 2 + 0.2)
                         for i, (xi, flag) in enumerate(zip([9.0, 2.0, np.nan], flags))],
                        columns=list(sa.COLUMNS["nonlocal_fits"]))
    eq6 = pd.DataFrame(columns=list(sa.COLUMNS["eq6"]))
    row = sa.lengths_table(eq6, fits).iloc[0]
    assert row["n_runs"] == 3
    assert (row["xi_2nd"], row["xi_2nd_err"], row["xi_4th"]) == (2.0, 0.1, 2.0)
    assert (row["zeta_4th"], row["zeta_4th_err"]) == pytest.approx((1.0, 0.2))
    assert np.isnan(row["eq6_xi"])


def test_a_run_that_cannot_be_analysed_leaves_every_result_as_it_was(tmp_path):
    runs = synthetic_study(tmp_path, modes=(1, 2, 3))
    runs[-1][1].write_bytes(b"a damaged result")   # the last in key order
    before = {key: path.read_bytes() for key, path in runs}
    with pytest.raises(ValueError, match="not an HDF5 file"):
        sa.analyze_runs(runs, LAW)
    assert {key: path.read_bytes() for key, path in runs} == before


def law_of_file(path, etabar):
    """LAW with another shear prefactor and the origin load_law gives a law of a file."""
    return types.SimpleNamespace(
        sigma_xy=LocalLaw(etabar=etabar, a=0.3, b=2.0, c=10.0, phi_J=PHI_J), sigma_yy=LAW.sigma_yy,
        phi_J=PHI_J, origin={"path": str(path), "sha256": f"{etabar:064.0f}"})


def test_the_local_profiles_name_their_law_and_another_law_replaces_them(tmp_path):
    runs = synthetic_study(tmp_path, modes=(1,))
    path = runs[0][1]
    first, second = law_of_file("one.json", 2.0), law_of_file("two.json", 3.0)
    (a,) = sa.analyze_runs(runs, first, write=False)
    assert sa.write_local_profiles(a, first) is None          # none there before
    assert sa.write_local_profiles(a, first) is None          # the same law again
    with h5py.File(path, "r") as f:
        for name in sa.LOCAL_PROFILES:
            attrs = f[f"profiles/{name}"].attrs
            assert (attrs["law_sha256"], attrs["law_phi_J"], attrs["law_file"]) == (
                first.origin["sha256"], PHI_J, "one.json")
    (b,) = sa.analyze_runs(runs, second, write=False)
    assert sa.write_local_profiles(b, second) == dict(law_sha256=first.origin["sha256"],
                                                      law_phi_J=PHI_J, law_file="one.json")
    result = load_result(path)
    np.testing.assert_allclose(result.profiles["sigma_local"], 1.5 * a.sigma_local, rtol=1e-12)
    assert sa.law_attributes(LAW) == dict(law_sha256="", law_phi_J=PHI_J, law_file="")


def test_each_run_names_the_definition_of_its_aics(tmp_path):
    """A run with an error > 0 in every bin has weighted fits, AIC = chi2 + 2 k;
    one with a zero error has unweighted fits, AIC = n ln(chi2 / n) + 2 k; the
    column says which, per run."""
    runs = synthetic_study(tmp_path, modes=(1, 2))
    with h5py.File(runs[1][1], "r+") as f:
        f["profiles/sigma_xy_err"][0] = 0.0
    frame = sa.nonlocal_table(sa.analyze_runs(runs, LAW, write=False))
    assert list(frame["aic_definition"]) == ["chi2 + 2 k", "n ln(chi2 / n) + 2 k"]
    n = N_BINS
    for row, formula in zip(frame.itertuples(), (lambda chi2, k: chi2 + 2 * k,
                                                 lambda chi2, k: n * np.log(chi2 / n) + 2 * k)):
        for order, k in (("local", 0), ("2nd", 1), ("4th", 2)):
            assert getattr(row, f"aic_{order}") == pytest.approx(formula(getattr(row, f"chi2_{order}"), k))
    assert "aic_definition" in sa.COLUMNS["nonlocal_fits"]["aic_local"][1]
