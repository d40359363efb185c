"""The analysis of a study of Kolmogorov runs with a calibrated local law
(``pykolm analyze``; Saitoh & Tighe, PRL 122, 188001, Figs. 3 and 4).

For each run (:func:`analyze_run`): the local stresses sigma_L(y) (shear) and
sigma_yy,L(y) (normal) of its measured phi(y) and gdot(y) with jackknife
errors, written into its result.h5 as profiles/sigma_local(_err) and
profiles/sigma_yy_local(_err) (so ``pykolm fit`` reads them), each with the
attributes law_sha256, law_phi_J and law_file naming the law that made it
(:func:`write_local_profiles`; a run is shared by the studies that hold it,
and the last analysis's law is the one recorded); alpha(q_n) and
alpha_yy(2 q_n) (pykolm.analysis.propagator); the local, second- and
fourth-order non-local models fitted to its sigma_xy(y) (pykolm.fem.compare_models).

Over the runs of one (phi, A, N) (:func:`eq6_table`): Eq. (6), alpha0 +
psi |q| - (xi q)^2, fitted with and without the |q| term, ranked by AIC =
chi2 + 2 k (k = 3, 2 parameters; chi2 weighted by the jackknife errors).
:func:`lengths_table` gathers per group what Fig. 4b-c draws: psi and xi of
Eq. (6) and the non-local xi and zeta (inverse-variance means over the
group's runs). :func:`write_analysis` writes the tables into analysis.h5 and
one CSV each, atomically and without timestamps, so the same study and law
give the same files.

The law is any object with ``sigma_xy`` and ``sigma_yy`` laws (each with
``stress(phi, gdot)``, odd in gdot) and ``phi_J``, such as the CalibratedLaw
of pykolm.analysis.law.load_law. The analysis layer reads no catalogue: the
caller passes the runs as (key, result path) pairs.
"""
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .propagator import fit_propagator, local_stress_blocks, propagator_from_blocks
from ..runs.atomic import atomic_path
from ..runs.profiles import fourier_coefficients
from ..runs.results import add_profiles, load_result, profile_attributes

# the profiles written into each result.h5: name -> (units, description)
LOCAL_PROFILES = {
    "sigma_local": ("k", "local shear stress sigma_L = eta_s(phi, |gdot|) gdot of the measured "
                         "phi(y) and shear_rate(y) (the calibrated law of the analysis)"),
    "sigma_local_err": ("k", "jackknife standard error over the blocks of: sigma_local"),
    "sigma_yy_local": ("k", "local normal stress eta_c(phi, |gdot|) |gdot| of the measured "
                            "phi(y) and shear_rate(y) (the calibrated law of the analysis)"),
    "sigma_yy_local_err": ("k", "jackknife standard error over the blocks of: sigma_yy_local"),
}
# the attributes of each local profile that name the law that made it (the
# profiles of a run's result are shared by every study that holds the run)
LAW_ATTRIBUTES = {"law_sha256": "SHA-256 of the law file (empty for a law of no file)",
                  "law_phi_J": "the law's phi_J",
                  "law_file": "path of the law file as the analysis was given it"}
# the groups of runs that share a propagator curve
GROUP = ("phi", "amplitude", "N")
EQ6_MODELS = {"with_abs_q": True, "without_abs_q": False}
NONLOCAL_ORDERS = ("local", "2nd", "4th")


@dataclass
class RunAnalysis:
    """One run analysed: its key and result (a KolmogorovResult), the local
    stresses (sigma_local, sigma_yy_local) and their jackknife errors on its
    bins, alpha_xy and alpha_yy (PropagatorPoint; alpha_yy None where the bins
    do not resolve 2 q_n), the non-local fits (a fem.ModelComparison, None
    with nonlocal_error saying why)."""

    key: str
    path: Path
    result: object
    sigma_local: np.ndarray
    sigma_local_err: np.ndarray
    sigma_yy_local: np.ndarray
    sigma_yy_local_err: np.ndarray
    alpha_xy: object
    alpha_yy: object
    nonlocal_fits: object
    nonlocal_error: str = ""

    @property
    def config(self):
        return self.result.config

    @property
    def L(self):
        return float(self.result.metadata["L"])

    @property
    def mean_phi(self):
        return float(np.mean(self.result.profiles["phi"]))


def analyze_run(key, path, law, *, write=True, n_elements=None):
    """:class:`RunAnalysis` of the Kolmogorov result at `path` with the
    calibrated law `law`; write=True then adds its local stresses to the
    result file (:func:`write_local_profiles`)."""
    path = Path(path)
    result = load_result(path)
    if result.blocks is None:
        raise ValueError(f"{str(path)!r} holds no per-block profiles: alpha and the errors of "
                         "the local stress need them (rerun or resume the run)")
    blocks, L, mode = result.blocks, float(result.metadata["L"]), result.config.mode
    sigma_l, sigma_l_err = local_stress_blocks(blocks, law.sigma_xy, "xy")
    sigma_yy_l, sigma_yy_l_err = local_stress_blocks(blocks, law.sigma_yy, "yy")
    alpha_xy = propagator_from_blocks(blocks, L, mode, law.sigma_xy, "xy")
    n_bins = len(result.profiles["y"])
    alpha_yy = (propagator_from_blocks(blocks, L, mode, law.sigma_yy, "yy")
                if 4 * mode < n_bins else None)
    fits, why = None, ""
    try:
        from ..fem import compare_models
        err = result.errors.get("sigma_xy")
        fits = compare_models(result.profiles["y"], result.profiles["sigma_xy"], sigma_l, L,
                              sigma_err=err if err is not None and np.all(err > 0) else None,
                              n_elements=n_elements)
    except (ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
        why = " ".join(str(exc).split())
    analysis = RunAnalysis(key=str(key), path=path, result=result, sigma_local=sigma_l,
                           sigma_local_err=sigma_l_err, sigma_yy_local=sigma_yy_l,
                           sigma_yy_local_err=sigma_yy_l_err, alpha_xy=alpha_xy,
                           alpha_yy=alpha_yy, nonlocal_fits=fits, nonlocal_error=why)
    if write:
        write_local_profiles(analysis, law)
    return analysis


def law_attributes(law):
    """The LAW_ATTRIBUTES of `law`: its file's SHA-256 and path (its origin,
    as load_law records it; empty without one) and its phi_J."""
    origin = getattr(law, "origin", None) or {}
    return {"law_sha256": str(origin.get("sha256", "")), "law_phi_J": float(law.phi_J),
            "law_file": str(origin.get("path", ""))}


def write_local_profiles(analysis, law):
    """Write the local stresses of `analysis` (a RunAnalysis made with `law`)
    into its result file as LOCAL_PROFILES, each with the law's
    LAW_ATTRIBUTES; the same law gives the same file again. Returns the
    LAW_ATTRIBUTES of the local profiles the file held before where a law of
    another SHA-256 (or an unrecorded one) made them, else None."""
    before = profile_attributes(analysis.path, "sigma_local")
    attributes = law_attributes(law)
    arrays = dict(sigma_local=analysis.sigma_local, sigma_local_err=analysis.sigma_local_err,
                  sigma_yy_local=analysis.sigma_yy_local,
                  sigma_yy_local_err=analysis.sigma_yy_local_err)
    add_profiles(analysis.path, {k: (v, *LOCAL_PROFILES[k]) for k, v in arrays.items()},
                 attributes={k: attributes for k in arrays})
    if before and before.get("law_sha256") != attributes["law_sha256"]:
        return {k: before.get(k, "") for k in LAW_ATTRIBUTES}
    return None


def analyze_runs(runs, law, *, write=True, n_elements=None, progress=None):
    """:class:`RunAnalysis` of each (key, result path) of `runs`, in key
    order; progress(i, n, key) is called before each run where given. With
    write=True the local stresses are written (:func:`write_local_profiles`)
    once every run is analysed, so a run that cannot be analysed leaves
    every file as it was."""
    runs = sorted((str(k), Path(p)) for k, p in runs)
    out = []
    for i, (key, path) in enumerate(runs):
        if progress is not None:
            progress(i, len(runs), key)
        out.append(analyze_run(key, path, law, write=False, n_elements=n_elements))
    if write:
        for analysis in out:
            write_local_profiles(analysis, law)
    return out


# --------------------------------------------------------------------------- tables

def runs_table(analyses):
    """One row per run: key, its parameters and what its result says of itself."""
    import pandas as pd

    rows = []
    for a in analyses:
        cfg, meta = a.config, a.result.metadata
        rows.append(dict(key=a.key, N=int(cfg.N), phi=float(cfg.phi), amplitude=float(cfg.amplitude),
                         mode=int(cfg.mode), seed=int(cfg.seed), L=a.L,
                         n_bins=int(len(a.result.profiles["y"])), n_blocks=int(cfg.n_blocks),
                         mean_phi=a.mean_phi, steady=bool(a.result.steady["steady"]),
                         momentum_residual=float(a.result.momentum_residual),
                         pykolm_version=str(meta.get("pykolm_version", ""))))
    return pd.DataFrame(rows, columns=list(COLUMNS["runs"]))


def alpha_table(analyses):
    """One row per run: alpha_xy(q_n) and alpha_yy(2 q_n) with their jackknife
    errors and phases, and the size of the local stresses' components there."""
    import pandas as pd

    rows = []
    for a in analyses:
        cfg, L = a.config, a.L
        yy = a.alpha_yy
        c_xy = fourier_coefficients(a.sigma_local, L, cfg.mode, harmonics=1)[0]
        c_yy = fourier_coefficients(a.sigma_yy_local, L, cfg.mode, harmonics=2)[1]
        nan = float("nan")
        rows.append(dict(key=a.key, phi=float(cfg.phi), amplitude=float(cfg.amplitude), N=int(cfg.N),
                         mode=int(cfg.mode), q_n=a.alpha_xy.q, alpha_xy=a.alpha_xy.alpha,
                         alpha_xy_err=a.alpha_xy.alpha_err, alpha_xy_phase=a.alpha_xy.phase,
                         sigma_local_q_n=float(abs(c_xy)), q_2n=2 * a.alpha_xy.q,
                         alpha_yy=yy.alpha if yy else nan, alpha_yy_err=yy.alpha_err if yy else nan,
                         alpha_yy_phase=yy.phase if yy else nan,
                         sigma_yy_local_2q_n=float(abs(c_yy))))
    return pd.DataFrame(rows, columns=list(COLUMNS["alpha"]))


def _groups(frame):
    """(phi, amplitude, N) -> rows of `frame`, in sorted order."""
    return sorted(frame.groupby(list(GROUP), sort=True), key=lambda g: g[0]) if len(frame) else []


def _fitted_status(xi_squared):
    """`status` of a fitted Eq. (6) row: xi is real only where xi_squared >= 0."""
    if xi_squared >= 0:
        return "fitted"
    return (f"fitted; xi = NaN: xi_squared = {xi_squared:.3g} < 0 (alpha rises with q^2 instead "
            "of falling)")


def eq6_table(alpha):
    """Eq. (6) fitted per (phi, A, N) to the alpha_xy(q_n) of `alpha`
    (alpha_table), with and without the |q| term: one row per group and
    model, parameters with errors, chi2, dof, AIC = chi2 + 2 k, delta_aic to
    the group's better model and `preferred` (the lower AIC). The fitted
    coefficient of -q^2 is `xi_squared` (any sign); xi = sqrt(xi_squared) is
    NaN where it is negative, `status` saying so. A group with
    too few distinct q for a model gets NaNs and `status` saying so; points
    with a NaN alpha or a zero error are left out."""
    import pandas as pd

    rows = []
    for (phi, A, N), g in _groups(alpha):
        ok = g[np.isfinite(g["alpha_xy"]) & (g["alpha_xy_err"] > 0)]
        fitted = {}
        for model, linear in EQ6_MODELS.items():
            row = dict(phi=phi, amplitude=A, N=int(N), model=model, n_points=len(ok),
                       n_q=int(ok["q_n"].nunique()))
            k = 3 if linear else 2
            if row["n_q"] < k:
                row["status"] = f"not fitted: {row['n_q']} distinct q_n, the model needs {k}"
                rows.append(row)
                continue
            fit = fit_propagator(ok["q_n"].to_numpy(), ok["alpha_xy"].to_numpy(),
                                 ok["alpha_xy_err"].to_numpy(), linear_term=linear)
            row.update(alpha0=fit.alpha0, alpha0_err=fit.alpha0_err, psi=fit.psi,
                       psi_err=fit.psi_err if linear else 0.0, xi_squared=fit.xi2,
                       xi_squared_err=fit.xi2_err, xi=fit.xi, xi_err=fit.xi_err, chi2=fit.chi2,
                       dof=fit.dof, aic=fit.chi2 + 2 * k, status=_fitted_status(fit.xi2))
            fitted[model] = row["aic"]
            rows.append(row)
        best = min(fitted, key=fitted.get) if fitted else None
        for row in rows[-len(EQ6_MODELS):]:
            row["preferred"] = row["model"] == best
            row["delta_aic"] = row["aic"] - fitted[best] if row["model"] in fitted else float("nan")
    return pd.DataFrame(rows, columns=list(COLUMNS["eq6"]))


def nonlocal_table(analyses):
    """One row per run: the local, second- and fourth-order models fitted to
    its sigma_xy(y) (xi, zeta with errors, zeta's 1 s.e. range, chi2, dof,
    AIC, at_bound, the best model) and aic_definition, the formula of its
    AICs (fem.fitting.AIC_DEFINITIONS: weighted by sigma_xy_err or not); `error`
    says why a run has none."""
    import pandas as pd

    rows = []
    for a in analyses:
        cfg = a.config
        row = dict(key=a.key, phi=float(cfg.phi), amplitude=float(cfg.amplitude), N=int(cfg.N),
                   mode=int(cfg.mode), error=a.nonlocal_error)
        if a.nonlocal_fits is not None:
            fits = a.nonlocal_fits.fits
            row["best"] = a.nonlocal_fits.best
            row["aic_definition"] = next(iter(fits.values())).aic_definition   # one weighting for all
            for name in NONLOCAL_ORDERS:
                f = fits.get(name)
                if f is None:
                    continue
                row.update({f"chi2_{name}": f.chi2, f"dof_{name}": f.dof, f"aic_{name}": f.aic})
                if f.xi is not None:
                    row.update({f"xi_{name}": f.xi, f"xi_err_{name}": f.xi_err,
                                f"at_bound_{name}": bool(f.at_bound)})
                if f.zeta is not None:
                    low, high = f.zeta_range
                    row.update({f"zeta_{name}": f.zeta, f"zeta_low_{name}": low,
                                f"zeta_high_{name}": high})
        rows.append(row)
    frame = pd.DataFrame(rows, columns=list(COLUMNS["nonlocal_fits"]))
    for text in ("best", "aic_definition"):
        frame[text] = frame[text].fillna("")
    return frame


def _weighted_mean(values, errors):
    """Inverse-variance mean and its error of the finite values with finite
    errors > 0, (NaN, NaN) without any."""
    v, e = np.asarray(values, dtype=float), np.asarray(errors, dtype=float)
    ok = np.isfinite(v) & np.isfinite(e) & (e > 0)
    if not ok.any():
        return float("nan"), float("nan")
    w = 1.0 / e[ok] ** 2
    return float(np.sum(w * v[ok]) / w.sum()), float(1.0 / math.sqrt(w.sum()))


def _off_bound(fits, order):
    """The rows of `fits` (nonlocal_table) whose `order` fit is not on a
    bound: at_bound_ORDER is False, or NaN (no fit; its xi is NaN too)."""
    return fits[~fits[f"at_bound_{order}"].eq(True)]


def lengths_table(eq6, nonlocal_fits):
    """Per (phi, A, N): psi, xi (with errors) of Eq. (6) with the |q| term and
    xi of the model without it, and the non-local xi (2nd, 4th order) and
    zeta (4th; error half its 1 s.e. range) as inverse-variance means over
    the group's runs (runs whose fit sits on a bound left out): Fig. 4b-c."""
    import pandas as pd

    rows = []
    for (phi, A, N), g in _groups(nonlocal_fits):
        row = dict(phi=phi, amplitude=A, N=int(N), n_runs=len(g))
        sel = eq6[(eq6["phi"] == phi) & (eq6["amplitude"] == A) & (eq6["N"] == N)]
        for model, prefix in (("with_abs_q", "eq6"), ("without_abs_q", "eq6_quadratic")):
            m = sel[sel["model"] == model]
            names = ("psi", "xi") if model == "with_abs_q" else ("xi",)
            for name in names:
                for col in (name, f"{name}_err"):
                    row[f"{prefix}_{col}"] = float(m[col].iloc[0]) if len(m) else float("nan")
        for name in ("2nd", "4th"):
            free = _off_bound(g, name)
            row[f"xi_{name}"], row[f"xi_{name}_err"] = _weighted_mean(free[f"xi_{name}"],
                                                                      free[f"xi_err_{name}"])
        free = _off_bound(g, "4th")
        row["zeta_4th"], row["zeta_4th_err"] = _weighted_mean(
            free["zeta_4th"], (free["zeta_high_4th"] - free["zeta_low_4th"]) / 2)
        rows.append(row)
    return pd.DataFrame(rows, columns=list(COLUMNS["lengths"]))


# --------------------------------------------------------------------------- the files

# table -> column -> (units, description), in the order the columns are written
_RUN_ID = {"key": ("", "the run's key in the study (its folder runs/KEY)")}
_GROUP_ID = {"phi": ("1", "area fraction of the run config"),
             "amplitude": ("d0/t0", "forcing amplitude A of u = A sin(q_n y)"),
             "N": ("1", "number of disks")}
COLUMNS = {
    "runs": {**_RUN_ID, "N": _GROUP_ID["N"], "phi": _GROUP_ID["phi"],
             "amplitude": _GROUP_ID["amplitude"], "mode": ("1", "flow mode n, q_n = 2 pi n / L"),
             "seed": ("1", "random seed"), "L": ("d0", "box length"),
             "n_bins": ("1", "bins of the profiles"), "n_blocks": ("1", "blocks of the window"),
             "mean_phi": ("1", "mean of the measured phi(y)"),
             "steady": ("1", "the run's steady-state verdict"),
             "momentum_residual": ("1", "the run's momentum-balance residual (Irving-Kirkwood)"),
             "pykolm_version": ("", "pykolm version that ran the run")},
    "alpha": {**_RUN_ID, **_GROUP_ID, "mode": ("1", "flow mode n"),
              "q_n": ("1/d0", "imposed wave number 2 pi n / L"),
              "alpha_xy": ("1", "Re sigma_hat_xy(q_n) / sigma_hat_L(q_n): the propagator (Eq. 6)"),
              "alpha_xy_err": ("1", "jackknife standard error over the blocks of: alpha_xy"),
              "alpha_xy_phase": ("rad", "argument of sigma_hat_xy(q_n) / sigma_hat_L(q_n)"),
              "sigma_local_q_n": ("k", "|c_1| of sigma_local: the local stress's component at q_n"),
              "q_2n": ("1/d0", "2 q_n, the normal stress's leading wave number"),
              "alpha_yy": ("1", "Re sigma_hat_yy(2 q_n) / sigma_hat_yy,L(2 q_n) (NaN where the "
                                "bins do not resolve 2 q_n)"),
              "alpha_yy_err": ("1", "jackknife standard error over the blocks of: alpha_yy"),
              "alpha_yy_phase": ("rad", "argument of sigma_hat_yy(2 q_n) / sigma_hat_yy,L(2 q_n)"),
              "sigma_yy_local_2q_n": ("k", "|c_2| of sigma_yy_local: the local normal stress's "
                                           "component at 2 q_n")},
    "eq6": {**_GROUP_ID, "model": ("", "with_abs_q: alpha0 + psi |q| - (xi q)^2; without_abs_q: "
                                       "alpha0 - (xi q)^2"),
            "n_points": ("1", "runs fitted (finite alpha_xy with an error > 0)"),
            "n_q": ("1", "distinct q_n among them"),
            "alpha0": ("1", "alpha at q = 0"), "alpha0_err": ("1", "standard error of: alpha0"),
            "psi": ("d0", "coefficient of |q| (0 without it)"),
            "psi_err": ("d0", "standard error of: psi (0 without the term)"),
            "xi_squared": ("d0^2", "fitted coefficient of -q^2 (xi^2; negative where alpha "
                                   "rises with q^2)"),
            "xi_squared_err": ("d0^2", "standard error of: xi_squared"),
            "xi": ("d0", "sqrt(xi_squared) (NaN where xi_squared < 0, status saying so)"),
            "xi_err": ("d0", "xi_squared_err / (2 xi)"),
            "chi2": ("1", "sum of ((fit - alpha_xy) / alpha_xy_err)^2"), "dof": ("1", "n_points - k"),
            "aic": ("1", "chi2 + 2 k, k = 3 with |q|, 2 without"),
            "delta_aic": ("1", "aic minus the group's lower aic"),
            "preferred": ("1", "the model of the group's lower aic"),
            "status": ("", "fitted (with why xi is NaN where xi_squared < 0), or why not")},
    "nonlocal_fits": {**_RUN_ID, **_GROUP_ID, "mode": ("1", "flow mode n"),
                 "best": ("", "the model of the lowest AIC (local, 2nd, 4th)"),
                 "aic_definition": ("", "the run's AIC: 'chi2 + 2 k' (chi2 weighted by "
                                        "sigma_xy_err) or 'n ln(chi2 / n) + 2 k' (some "
                                        "sigma_xy_err <= 0: chi2 unweighted, n the bins); "
                                        "compare AICs of one definition only"),
                 **{f"{c}_{o}": u for o in NONLOCAL_ORDERS for c, u in (
                     ("chi2", ("1", f"chi2 of the {o} model fitted to sigma_xy(y): weighted by "
                                    "sigma_xy_err, or the plain residual sum of squares (k^2) "
                                    "where aic_definition is n ln(chi2 / n) + 2 k")),
                     ("dof", ("1", f"bins minus parameters of the {o} model")),
                     ("aic", ("1", f"AIC of the {o} model, as aic_definition says (k = its "
                                   "parameters)")))},
                 **{f"{c}_{o}": u for o in ("2nd", "4th") for c, u in (
                     ("xi", ("d0", f"xi of the {o}-order model")),
                     ("xi_err", ("d0", f"standard error of xi ({o} order)")),
                     ("at_bound", ("1", f"the {o}-order optimum sits on a bound (errors not "
                                        "meaningful)")))},
                 "zeta_4th": ("d0", "zeta of the 4th-order model"),
                 "zeta_low_4th": ("d0", "lower end of zeta's 1 s.e. range (from zeta^4 +- err)"),
                 "zeta_high_4th": ("d0", "upper end of zeta's 1 s.e. range"),
                 "error": ("", "why the run has no fits (empty when fitted)")},
    "lengths": {**_GROUP_ID, "n_runs": ("1", "runs of the group"),
                "eq6_psi": ("d0", "psi of Eq. (6) with the |q| term"),
                "eq6_psi_err": ("d0", "standard error of: eq6_psi"),
                "eq6_xi": ("d0", "xi of Eq. (6) with the |q| term"),
                "eq6_xi_err": ("d0", "standard error of: eq6_xi"),
                "eq6_quadratic_xi": ("d0", "xi of Eq. (6) without the |q| term"),
                "eq6_quadratic_xi_err": ("d0", "standard error of: eq6_quadratic_xi"),
                "xi_2nd": ("d0", "inverse-variance mean over the runs of the 2nd-order xi"),
                "xi_2nd_err": ("d0", "its standard error"),
                "xi_4th": ("d0", "inverse-variance mean over the runs of the 4th-order xi"),
                "xi_4th_err": ("d0", "its standard error"),
                "zeta_4th": ("d0", "inverse-variance mean of the 4th-order zeta"),
                "zeta_4th_err": ("d0", "its standard error (from half the 1 s.e. ranges)")},
}
TABLES = tuple(COLUMNS)
TABLE_TEXT = {
    "runs": "the Kolmogorov runs analysed, one row each",
    "alpha": "alpha_xy(q_n) and alpha_yy(2 q_n) of each run, with jackknife errors",
    "eq6": "Eq. (6) fitted per (phi, amplitude, N), with and without the |q| term",
    "nonlocal_fits": "the local, 2nd- and 4th-order models fitted to each run's sigma_xy(y)",
    "lengths": "the non-local lengths per (phi, amplitude, N) (Fig. 4b-c)",
}
ANALYSIS = "analysis.h5"


def tables(analyses):
    """name -> DataFrame of every table of the analysis of `analyses`."""
    alpha = alpha_table(analyses)
    eq6 = eq6_table(alpha)
    fits = nonlocal_table(analyses)
    return {"runs": runs_table(analyses), "alpha": alpha, "eq6": eq6, "nonlocal_fits": fits,
            "lengths": lengths_table(eq6, fits)}


def write_analysis(directory, frames, attributes):
    """DIR/analysis.h5 (one group per table of `frames`, one dataset per
    column with its units and description, the group's `columns` attribute
    giving their order; file attributes `attributes`) and DIR/NAME.csv per
    table, each written atomically; returns the paths written."""
    import h5py

    directory = Path(directory)
    written = []
    for name, frame in frames.items():
        with atomic_path(directory / f"{name}.csv") as tmp:
            frame.to_csv(tmp, index=False, float_format="%.17g")
        written.append(directory / f"{name}.csv")
    with atomic_path(directory / ANALYSIS) as tmp, h5py.File(tmp, "w") as f:
        for k, v in attributes.items():
            f.attrs[k] = v
        for name, frame in frames.items():
            g = f.create_group(name)
            g.attrs["description"] = TABLE_TEXT.get(name, name)
            g.attrs["columns"] = list(frame.columns)
            for col in frame.columns:
                g[col] = _column(frame[col])
                units, meaning = COLUMNS.get(name, {}).get(col, ("", col))
                g[col].attrs["units"] = units
                g[col].attrs["description"] = meaning
    written.append(directory / ANALYSIS)
    return written


def _column(series):
    """A DataFrame column as an HDF5-storable array: numbers as float64 or
    int64 (bool as int8), text as UTF-8 strings."""
    import h5py

    if series.dtype == bool:
        return series.to_numpy().astype(np.int8)
    if series.dtype.kind in "iu":
        return series.to_numpy().astype(np.int64)
    if series.dtype.kind == "f":
        return series.to_numpy().astype(np.float64)
    values = series.to_numpy()
    if all(isinstance(v, (bool, np.bool_)) or v is None or (isinstance(v, float) and math.isnan(v))
           for v in values):   # a flag column with gaps (NaN where a model was not fitted)
        return np.array([np.nan if v is None or (isinstance(v, float) and math.isnan(v))
                         else float(v) for v in values])
    return np.array(["" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)
                     for v in values], dtype=h5py.string_dtype())


def read_analysis(path):
    """name -> DataFrame of the tables of an analysis.h5, columns in their order."""
    import h5py
    import pandas as pd

    frames = {}
    with h5py.File(path, "r") as f:
        for name in f:
            g = f[name]
            cols = [str(c) for c in g.attrs["columns"]]
            data = {}
            for c in cols:
                v = g[c][()]
                data[c] = g[c].asstr()[()] if v.dtype.kind in "OS" else v
            frames[name] = pd.DataFrame(data, columns=cols)
    return frames
