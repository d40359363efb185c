"""docs/REPRODUCTION.md from a study's files: the paper's figures beside ours and each
claim of Saitoh & Tighe, PRL 122, 188001 (2019) beside our number.

    python examples/reproduce_paper/report.py STUDY_DIR [--law LAW.json] [--analysis DIR]
                                              [-o PAGE.md] [--figures DIR]

STUDY_DIR is a sweep directory (`pykolm sweep`) holding the Kolmogorov runs; the law
defaults to STUDY_DIR/law.json (`pykolm calibrate`), the analysis to STUDY_DIR/analysis
(`pykolm analyze`: analysis.h5, or its CSVs), the page to docs/REPRODUCTION.md of this
repository and its figures (PNG) to a folder `reproduction/` beside the page. The shear
runs behind the law are read from the sweep directory law.json names, where it exists.

Every number on the page comes from those files: the template below holds the prose and
the paper's own numbers only. Figs. 1a and 2a-d are drawn from the runs' result.h5 (a
sweep run writes no figures of its own); the others are the PNGs of `pykolm analyze` and
`pykolm calibrate`, copied.
"""
import argparse
import json
import math
import os
import re
import shutil
import sys
from pathlib import Path

import numpy as np

from pykolm.analysis.paper_figures import seed_mean   # the seed averaging of the figures

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
DEFAULT_PAGE = REPO / "docs" / "REPRODUCTION.md"
FIGURE_PATTERNS = ("fig*.png", "law_*.png")
# the paper's system: N = 131072 disks, modes n = 1..20 (its text)
PAPER_N = 131072
PAPER_MODES = 20
PAPER_PHI_J = 0.842
# a bin is in a plug where |gdot| is below this fraction of the profile's largest |gdot|
PLUG_FRACTION = 0.1


# --- inputs -------------------------------------------------------------------------

class Inputs:
    """The files of one study: catalogue, law, analysis tables and their paths."""

    def __init__(self, study, law_path=None, analysis=None):
        import pykolm
        from pykolm.analysis.law import load_law

        self.study = Path(study)
        if not (self.study / "runs").is_dir():
            raise SystemExit(f"report.py: error: study {str(self.study)!r} is not a sweep "
                             "directory (no runs/ in it)")
        self.law_path = Path(law_path) if law_path else self.study / "law.json"
        self.analysis = Path(analysis) if analysis else self.study / "analysis"
        for what, path in (("law", self.law_path), ("analysis", self.analysis)):
            if not path.exists():
                raise SystemExit(f"report.py: error: {what} {str(path)!r} does not exist")
        self.catalogue = pykolm.load_sweep(self.study)
        self.law_json = json.loads(self.law_path.read_text())
        import warnings
        with warnings.catch_warnings():   # a rejected law loads with a warning; the page says so
            warnings.simplefilter("ignore", RuntimeWarning)
            self.law = load_law(self.law_path)
        self.tables = read_tables(self.analysis)
        shear_dir = Path(self.law_json.get("source", {}).get("sweep", ""))
        self.shear = (pykolm.load_sweep(shear_dir) if shear_dir.parts and (shear_dir / "runs").is_dir()
                      else self.catalogue)
        self.shear_dir = shear_dir if self.shear is not self.catalogue else self.study
        sweep_json = self.study / "sweep.json"
        self.sweep_info = json.loads(sweep_json.read_text()) if sweep_json.exists() else {}

    @property
    def kolmogorov(self):
        c = self.catalogue
        return c[(c["kind"] == "kolmogorov") & (c["status"] == "done")]

    @property
    def phi_J(self):
        return float(self.law_json["phi_J"])


def read_tables(directory):
    """name -> DataFrame of `pykolm analyze`'s tables: analysis.h5, else the CSVs."""
    import pandas as pd
    from pykolm.analysis.study_analysis import read_analysis

    directory = Path(directory)
    if (directory / "analysis.h5").exists():
        return read_analysis(directory / "analysis.h5")
    names = ("runs", "alpha", "eq6", "nonlocal_fits", "lengths")
    missing = [n for n in names if not (directory / f"{n}.csv").exists()]
    if missing:
        raise SystemExit(f"report.py: error: {str(directory)!r} holds neither analysis.h5 nor "
                         f"{', '.join(m + '.csv' for m in missing)}")
    return {n: pd.read_csv(directory / f"{n}.csv") for n in names}


def machine():
    """(CPU model name, logical core count) of this machine from /proc/cpuinfo."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return "unknown CPU", os.cpu_count() or 0
    models = re.findall(r"^model name\s*:\s*(.+)$", text, flags=re.M)
    cores = len(re.findall(r"^processor\s*:", text, flags=re.M))
    return (models[0].strip() if models else "unknown CPU"), cores


# --- formatting -----------------------------------------------------------------------

def num(x, digits=3):
    """x with `digits` significant digits; 'n/a' for NaN or None."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{float(x):.{digits}g}"


def pm(x, err):
    """'x +- err' with the error to two significant digits and x to the same place."""
    if x is None or not np.isfinite(x):
        return "n/a"
    if err is None or not np.isfinite(err) or err <= 0:
        return f"{x:.4g}"
    place = 1 - int(math.floor(math.log10(err)))
    if place <= 0:
        return f"{x:.0f} +- {err:.0f}"
    return f"{x:.{place}f} +- {err:.{place}f}"


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def same(series, value):
    return np.isclose(series.astype(float), float(value), rtol=0, atol=1e-9)


def group_label(phi, amplitude, N):
    return f"phi = {num(phi)}, A = {num(amplitude)}, N = {int(N)}"


# --- the study ------------------------------------------------------------------------

def reference_group(inputs):
    """(phi, A, N) of Figs. 1b, 2 and 3a: phi nearest 0.82, the smallest A, the largest N,
    among the groups with the most modes."""
    k = inputs.kolmogorov
    if k.empty:
        return None
    modes = k.groupby(["phi", "amplitude", "N"])["mode"].nunique().reset_index()
    modes["dphi"] = (modes["phi"] - 0.82).abs().round(9)
    modes = modes.sort_values(["dphi", "amplitude", "N", "mode"], ascending=[True, True, False, False])
    best = modes.iloc[0]
    return float(best["phi"]), float(best["amplitude"]), int(best["N"])


def in_group(frame, group):
    phi, A, N = group
    return frame[same(frame["phi"], phi) & same(frame["amplitude"], A) & (frame["N"] == N)]


def study_section(inputs):
    c = inputs.catalogue
    rows = []
    for kind, part in c.groupby("kind"):
        done = part[part["status"] == "done"]
        axes = {name: sorted(set(np.round(part[name].astype(float), 9).tolist()))
                for name in ("N", "phi", "amplitude" if kind == "kolmogorov" else "rate")
                if name in part}
        extra = {"modes": sorted(set(part["mode"].astype(int)))} if kind == "kolmogorov" else {}
        rows.append([kind, f"{len(done)} of {len(part)}",
                     "; ".join(f"{k} {', '.join(f'{v:g}' for v in vals)}"
                               for k, vals in {**axes, **extra}.items()),
                     ", ".join(str(int(s)) for s in sorted(set(part["seed"])))])
    done = c[c["status"] == "done"]
    versions = sorted(set(done["pykolm_version"].dropna().astype(str)))
    sources = sorted(set(done["pykolm_source"].dropna().astype(str)))
    separate_shear = inputs.shear is not inputs.catalogue
    rate = (done[done["kind"] == "kolmogorov"]["wall_time"].sum()
            / max(done[done["kind"] == "kolmogorov"]["particle_steps"].sum(), 1))
    shear_done = inputs.shear[(inputs.shear["kind"] == "shear") & (inputs.shear["status"] == "done")]
    return {
        "study_name": inputs.study.name,
        "study_points": len(c),
        "study_done": len(done),
        "kolmogorov_N": ", ".join(str(int(n)) for n in sorted(set(inputs.kolmogorov["N"]))) or "none",
        "study_table": table(["kind", "done", "axes", "seeds"], rows),
        "versions": ", ".join(versions) or "unknown",
        "sources": ", ".join(sources) or "unknown",
        "wall_kolmogorov": num(done[done["kind"] == "kolmogorov"]["wall_time"].sum() / 3600),
        "wall_shear": num(shear_done["wall_time"].sum() / 3600),
        "cpu_hours": num((cpu_seconds(done) + separate_shear * cpu_seconds(shear_done)) / 3600),
        "workers": inputs.sweep_info.get("workers", "?"),
        "threads": inputs.sweep_info.get("threads_per_worker", "?"),
        "ns_per_step": num(rate * 1e9),
        "rate": rate,
    }


def cpu_seconds(runs):
    return float((runs["wall_time"] * runs["threads_used"]).sum())


def cost_of(sweep_file, seconds_per_particle_step):
    """(particle-steps, CPU-hours at the given rate) of a sweep file's points."""
    from pykolm.study.sweep import load_sweep_file

    steps = sum(p.particle_steps for p in load_sweep_file(sweep_file).points)
    return steps, steps * seconds_per_particle_step / 3600


def shown_path(path):
    """`path` relative to the repository where it lies inside it."""
    path = Path(path).resolve()
    return path.relative_to(REPO) if path.is_relative_to(REPO) else path


def commands_section(inputs, page):
    sweep_file = inputs.sweep_info.get("sweep_file", "SWEEP.toml")
    analysis = inputs.analysis
    lines = [f"pykolm sweep {sweep_file} -o {inputs.study}",
             f"pykolm calibrate {inputs.shear_dir} -o {inputs.law_path}",
             f"pykolm analyze {inputs.study} --law {inputs.law_path} -o {analysis} --accept-rejected-law",
             f"python examples/reproduce_paper/report.py {inputs.study} --law {inputs.law_path} "
             f"--analysis {analysis} -o {shown_path(page)}"]
    return "\n".join(lines)


# --- the law ----------------------------------------------------------------------------

def law_section(inputs):
    lj = inputs.law_json
    law = inputs.law
    used = lj["points"]["used"]
    phi = np.array([p["phi"] for p in used])
    rate = np.array([p["rate"] for p in used])
    rows, worst = [], {}
    import warnings
    for name, sub in (("sigma_xy", law.sigma_xy), ("sigma_yy", law.sigma_yy)):
        fit = lj[name]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = sub.stress(phi, rate)
        measured = np.array([p[name] for p in used])
        worst[name] = float(np.max(np.abs(measured / model - 1)))
        rows.append([name, f"{num(fit['chi2'], 4)}/{fit['dof']}", num(fit["chi2"] / fit["dof"]),
                     num(fit["p_value"], 2), "rejected" if fit["rejected"] else "accepted",
                     f"{100 * worst[name]:.1f}%"])
    lo, hi = lj["phi_J_interval"]
    return {
        "phi_J": f"{lj['phi_J']:.5f}",
        "phi_J_lo": f"{lo:.5f}", "phi_J_hi": f"{hi:.5f}",
        "law_points": len(used), "law_left_out": len(lj["points"]["left_out"]),
        "law_table": table(["stress", "chi2/dof", "reduced", "p", "verdict", "largest \\|sigma/law - 1\\|"], rows),
        "law_worst": f"{100 * max(worst.values()):.0f}%",
        "law_rejected": any(lj[n]["rejected"] for n in ("sigma_xy", "sigma_yy")),
        "seed_scatter": seed_scatter(inputs.shear),
    }


def seed_scatter(shear):
    """How many (phi, rate) points of the shear runs have two seeds whose sigma_xy differ
    by more than twice their combined block error, of how many with two seeds."""
    s = shear[(shear["kind"] == "shear") & (shear["status"] == "done")]
    beyond, pairs = 0, 0
    for _, g in s.groupby(["phi", "rate"]):
        if len(g) < 2:
            continue
        a, b = g.iloc[0], g.iloc[1]
        pairs += 1
        combined = math.hypot(a["steady_sigma_xy_err"], b["steady_sigma_xy_err"])
        beyond += abs(a["steady_sigma_xy"] - b["steady_sigma_xy"]) > 2 * combined
    return f"{beyond} of {pairs}"


# --- the claims -------------------------------------------------------------------------

def seed_means_by_mode(inputs, group, column):
    """[(mode, rows of the mode, mean, err)] of a group's alpha-table `column`
    (with `column`_err), seeds averaged; modes without a finite value left out."""
    a = in_group(inputs.tables["alpha"], group)
    out = []
    for mode, g in a.groupby("mode"):
        g = g[np.isfinite(g[column].astype(float))]
        if len(g):
            out.append((int(mode), g, *seed_mean(g[column], g[column + "_err"])))
    return out


def alpha_by_mode(inputs, group):
    """[(mode, q_n, alpha_xy, err)] of a group, seeds averaged."""
    return [(mode, float(g["q_n"].iloc[0]), m, e)
            for mode, g, m, e in seed_means_by_mode(inputs, group, "alpha_xy")]


def local_law_claim(inputs, group):
    rows = alpha_by_mode(inputs, group)
    if not rows:
        return {"alpha_table": "(no alpha in this study)", "chi2_one": "n/a", "chi2_const": "n/a",
                "alpha_lo": "n/a", "alpha_hi": "n/a"}
    alpha = np.array([r[2] for r in rows])
    err = np.array([r[3] for r in rows])
    w = 1 / err ** 2
    const = np.sum(w * alpha) / np.sum(w)
    chi2_one = float(np.sum(((alpha - 1) / err) ** 2))
    chi2_const = float(np.sum(((alpha - const) / err) ** 2))
    return {
        "alpha_table": table(["n", "q_n (1/d0)", "alpha_xy(q_n)"],
                             [[m, f"{q:.3f}", pm(v, e)] for m, q, v, e in rows]),
        "chi2_one": f"{num(chi2_one)}/{len(rows)}",
        "chi2_const": f"{num(chi2_const)}/{len(rows) - 1}",
        "alpha_lo": num(alpha.min()), "alpha_hi": num(alpha.max()),
    }


def group_results(inputs, group):
    """mode -> [KolmogorovResult of each seed] of a group's done runs."""
    from pykolm import load_result

    runs = in_group(inputs.kolmogorov, group)
    by_mode = {}
    for _, row in runs.sort_values(["mode", "seed"]).iterrows():
        by_mode.setdefault(int(row["mode"]), []).append(load_result(Path(row["directory"]) / "result.h5"))
    return by_mode


def plug_fraction(shear_rate):
    g = np.abs(np.asarray(shear_rate, float))
    return float(np.mean(g < PLUG_FRACTION * g.max()))


def localisation_claim(inputs, group, results):
    """Shear localisation (plug fraction, |c3/c1| of the shear rate) and the largest phi(y)
    per mode, against phi_J."""
    phi_J = inputs.phi_J
    cat = in_group(inputs.kolmogorov, group)
    rows, above = [], 0
    for mode, runs in results.items():
        fractions = [plug_fraction(r.profiles["shear_rate"]) for r in runs]
        c = cat[cat["mode"] == mode]
        ratio = c["shear_rate_c3"] / c["shear_rate_c1"]
        ratio_err = ratio * np.hypot(c["shear_rate_c3_err"] / c["shear_rate_c3"],
                                     c["shear_rate_c1_err"] / c["shear_rate_c1"])
        r, r_err = seed_mean(ratio, ratio_err)
        phi_max = [(float(np.max(x.profiles["phi"])),
                    float(x.errors["phi"][int(np.argmax(x.profiles["phi"]))])) for x in runs]
        pmax, perr = seed_mean([p for p, _ in phi_max], [e for _, e in phi_max])
        above += pmax - phi_J > 2 * perr
        rows.append([mode, f"{np.mean(fractions):.2f}", pm(r, r_err), pm(pmax, perr),
                     f"{(pmax - phi_J) / perr:+.1f}" if perr > 0 else "n/a"])
    # every Kolmogorov run of the study: its largest phi(y) above phi_J by more than 2 errors
    count, total = 0, 0
    from pykolm import load_result
    for _, row in inputs.kolmogorov.iterrows():
        res = load_result(Path(row["directory"]) / "result.h5")
        i = int(np.argmax(res.profiles["phi"]))
        total += 1
        count += res.profiles["phi"][i] - phi_J > 2 * res.errors["phi"][i]
    cosine = 2 * math.asin(PLUG_FRACTION) / math.pi
    return {
        "loc_table": table(["n", f"plug fraction (\\|gdot\\| < {PLUG_FRACTION:g} max)", "\\|c3/c1\\| of gdot",
                            "max phi(y)", "(max phi - phi_J) / error"], rows),
        "cosine_plug": f"{cosine:.3f}",
        "modes_above": f"{above} of {len(rows)}",
        "runs_above": f"{count} of {total}",
    }


def nonlocal_claims(inputs, group):
    nf = inputs.tables["nonlocal_fits"]
    ok = nf[nf["best"].astype(str).isin(["local", "2nd", "4th"])]

    def reduced(frame, order):
        return frame[f"chi2_{order}"].astype(float) / frame[f"dof_{order}"].astype(float)

    g = in_group(ok, group).sort_values(["mode"])
    rows = []
    for mode, m in g.groupby("mode"):
        rows.append([int(mode), num(reduced(m, "local").mean()), num(reduced(m, "2nd").mean()),
                     num(reduced(m, "4th").mean()), ", ".join(sorted(set(m["best"].astype(str))))])
    best = ok["best"].astype(str)
    at_bound = ok["at_bound_4th"].astype(bool) if "at_bound_4th" in ok else np.zeros(len(ok), bool)
    return {
        "fits_table": table(["n", "chi2/dof local (sigma = sigma_L)", "chi2/dof 2nd", "chi2/dof 4th",
                             "best by AIC"], rows),
        "fits_runs": len(ok),
        "best_4th": int((best == "4th").sum()),
        "best_2nd": int((best == "2nd").sum()),
        "best_local": int((best == "local").sum()),
        "median_local": num(np.median(reduced(ok, "local"))) if len(ok) else "n/a",
        "median_2nd": num(np.median(reduced(ok, "2nd"))) if len(ok) else "n/a",
        "median_4th": num(np.median(reduced(ok, "4th"))) if len(ok) else "n/a",
        "at_bound_4th": int(np.sum(at_bound)),
    }


def eq6_claim(inputs):
    eq6 = inputs.tables["eq6"]
    rows, within, fitted = [], 0, 0
    for _, r in eq6.iterrows():
        fit = str(r["status"]).startswith("fitted")
        rows.append([group_label(r["phi"], r["amplitude"], r["N"]), str(r["model"]),
                     pm(r["alpha0"], r["alpha0_err"]), pm(r["psi"], r["psi_err"]),
                     pm(r["xi"], r["xi_err"]),
                     f"{num(r['chi2'])}/{int(r['dof'])}" if fit else "n/a",
                     num(r["aic"]) if fit else "n/a", "yes" if bool(r["preferred"]) else "",
                     str(r["status"])])
        if bool(r["preferred"]) and np.isfinite(r["alpha0"]):
            fitted += 1
            within += abs(float(r["alpha0"]) - 1) <= 0.1
    return {
        "abs_q_summary": abs_q_summary(eq6),
        "eq6_table": table(["group", "model", "alpha0", "psi (d0)", "xi (d0)", "chi2/dof", "AIC",
                            "preferred", "status"], rows),
        "alpha0_within": f"{within} of {fitted}",
    }


def abs_q_summary(eq6):
    """One line per (phi, N): which model AIC prefers at each A, with the AIC difference."""
    lines = []
    for (phi, N), g in eq6.groupby(["phi", "N"]):
        parts = []
        for A, m in g.groupby("amplitude"):
            pref = m[m["preferred"].astype(bool)]
            if len(pref):
                other = m[~m["preferred"].astype(bool)]["aic"].astype(float)
                gap = float(other.iloc[0] - pref["aic"].iloc[0]) if len(other) else float("nan")
                parts.append(f"A = {num(A)}: {pref['model'].iloc[0]} (Delta AIC {num(gap, 2)})")
        if parts:
            lines.append(f"- phi = {num(phi)}, N = {int(N)}: " + "; ".join(parts))
    return "\n".join(lines) or "- no group has a preferred model"


def lengths_claim(inputs):
    lt = inputs.tables["lengths"]
    rows = []
    for _, r in lt.iterrows():
        rows.append([group_label(r["phi"], r["amplitude"], r["N"]), int(r["n_runs"]),
                     pm(r["eq6_psi"], r["eq6_psi_err"]), pm(r["eq6_xi"], r["eq6_xi_err"]),
                     pm(r["eq6_quadratic_xi"], r["eq6_quadratic_xi_err"]),
                     pm(r["xi_2nd"], r["xi_2nd_err"]), pm(r["xi_4th"], r["xi_4th_err"]),
                     pm(r["zeta_4th"], r["zeta_4th_err"])])
    values = lt[["eq6_psi", "eq6_xi", "eq6_quadratic_xi", "xi_2nd", "xi_4th", "zeta_4th"]].astype(float)
    largest = np.nanmax(np.abs(values.to_numpy())) if np.isfinite(values.to_numpy()).any() else float("nan")
    return {
        "lengths_table": table(["group", "runs", "psi (Eq. 6)", "xi (Eq. 6)", "xi (Eq. 6, no \\|q\\|)",
                                "xi (2nd order)", "xi (4th order)", "zeta (4th order)"], rows),
        "largest_length": num(largest),
    }


# --- beyond the paper ---------------------------------------------------------------------

def normal_stress_section(inputs, group):
    rows = [[mode, f"{float(g['q_2n'].iloc[0]):.3f}", pm(m, e), num(g["sigma_yy_local_2q_n"].astype(float).mean())]
            for mode, g, m, e in seed_means_by_mode(inputs, group, "alpha_yy")]
    if not rows:
        return "Not run yet: `pykolm analyze` measures alpha_yy(2 q_n) in every Kolmogorov run."
    return ("Measured by `pykolm analyze` in every run (its own figure is not drawn yet); "
            f"{group_label(*group)}, seeds averaged:\n\n"
            + table(["n", "2 q_n (1/d0)", "alpha_yy(2 q_n)", "\\|sigma_yy,L(2 q_n)\\| (k)"], rows))


def above_jamming_section(inputs):
    k = inputs.kolmogorov
    phis = sorted(set(np.round(k[k["phi"] > inputs.phi_J]["phi"].astype(float), 9)))
    if not phis:
        return None
    eq6 = inputs.tables["eq6"]
    rows = eq6[eq6["phi"].astype(float) > inputs.phi_J]
    return (f"Kolmogorov runs at phi = {', '.join(num(p) for p in phis)} (> phi_J = "
            f"{inputs.phi_J:.4f}); Eq. (6) there:\n\n"
            + table(["group", "model", "alpha0", "psi", "xi", "preferred"],
                    [[group_label(r["phi"], r["amplitude"], r["N"]), r["model"],
                      pm(r["alpha0"], r["alpha0_err"]), pm(r["psi"], r["psi_err"]),
                      pm(r["xi"], r["xi_err"]), "yes" if bool(r["preferred"]) else ""]
                     for _, r in rows.iterrows()]))


def abs_q_section(inputs, group, min_seeds=4):
    runs = in_group(inputs.kolmogorov, group)
    seeds = runs["seed"].nunique() if len(runs) else 0
    if seeds < min_seeds:
        return None
    eq6 = in_group(inputs.tables["eq6"], group)
    with_q = eq6[eq6["model"] == "with_abs_q"].iloc[0]
    without = eq6[eq6["model"] == "without_abs_q"].iloc[0]
    z = float(with_q["psi"]) / float(with_q["psi_err"])
    verdict = ("psi differs from 0 by more than 3 standard errors" if abs(z) > 3
               else "psi is within 3 standard errors of 0")
    return (f"{group_label(*group)}, {seeds} seeds: psi = {pm(with_q['psi'], with_q['psi_err'])} d0 "
            f"({z:+.1f} standard errors), AIC {num(with_q['aic'])} with |q| against "
            f"{num(without['aic'])} without: {verdict}.")


def finite_size_section(inputs):
    lt = inputs.tables["lengths"]
    rows = []
    for (phi, A), g in lt.groupby(["phi", "amplitude"]):
        if g["N"].nunique() < 2:
            continue
        for _, r in g.sort_values("N").iterrows():
            rows.append([group_label(phi, A, r["N"]), pm(r["eq6_psi"], r["eq6_psi_err"]),
                         pm(r["eq6_xi"], r["eq6_xi_err"]), pm(r["xi_2nd"], r["xi_2nd_err"])])
    if not rows:
        return None
    return table(["group", "psi (Eq. 6)", "xi (Eq. 6)", "xi (2nd order)"], rows)


def not_run(what):
    return f"**Not run yet: beyond.toml.** {what}"


# --- figures ------------------------------------------------------------------------------

def clear_figures(directory):
    directory.mkdir(parents=True, exist_ok=True)
    for pattern in FIGURE_PATTERNS:
        for old in directory.glob(pattern):
            old.unlink()


def copy_figures(inputs, directory):
    """Copy the PNGs of `pykolm analyze` and `pykolm calibrate` into `directory`; returns
    name -> copy."""
    copied = {}
    sources = list((inputs.analysis / "figures").glob("*.png")) + list(inputs.law_path.parent.glob("law_*.png"))
    for src in sorted(sources):
        shutil.copyfile(src, directory / src.name)
        copied[src.name] = directory / src.name
    return copied


def copy_data(inputs, directory):
    """Copy the study's small outputs into `directory`: the catalogue (one row per
    run, rebuilt from the run folders now), law.json and the CSV tables of pykolm
    analyze. The run folders themselves stay out of git."""
    directory.mkdir(parents=True, exist_ok=True)
    inputs.catalogue.drop(columns=["directory"], errors="ignore").to_csv(directory / "catalog.csv", index=False)
    shutil.copyfile(inputs.law_path, directory / "law.json")
    for table in sorted(inputs.analysis.glob("*.csv")):
        shutil.copyfile(table, directory / table.name)


def draw_run_figures(results, directory):
    """Fig. 1a (the n = 2 run, else the lowest mode: its first seed's final state) and
    Fig. 2a-d (every mode's first seed overlaid) into `directory`; returns their paths."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot as plt
    from pykolm.analysis import figures

    if not results:
        return None, None
    mode = 2 if 2 in results else min(results)
    snap = results[mode][0]
    fig1a = directory / "fig1a_snapshot.png"
    cfg = snap.config
    figures.plot_snapshot(snap.final_state, snap.final_velocities, snap.contacts, cfg.amplitude, fig1a,
                          title=rf"$n={cfg.mode}$, $\phi={cfg.phi:g}$, $A={cfg.amplitude:g}$, $N={cfg.N}$",
                          size=5.5, dpi=80)
    plt.close("all")
    fig2 = directory / "fig2_profiles.png"
    figures.plot_profiles([runs[0] for _, runs in sorted(results.items())], fig2, dpi=110)
    plt.close("all")
    return fig1a, fig2


def image(path, page, alt):
    if path is None or not Path(path).exists():
        return f"*({alt}: not in this study)*"
    return f"![{alt}]({os.path.relpath(path, page.parent)})"


def tags(name):
    """{'phi': 0.82, 'A': 0.001, 'N': 16384.0, 'n': 7.0} of a figure's file name."""
    return {k: float(v) for k, v in re.findall(r"(phi|A|N|n)(\d[\d.e+-]*?)(?=_|\.png$)", name)}


def find_figure(copied, prefix, group=None):
    """The copied figure `prefix*.png` nearest `group` (phi, A, N): each tag it has must
    match where some figure matches it; of the rest the highest mode n (the paper's
    Fig. 3b is its largest n)."""
    names = [n for n in copied if n.startswith(prefix)]
    if group is not None:
        for tag, value in zip(("phi", "A", "N"), group):
            matching = [n for n in names if tag in tags(n) and math.isclose(tags(n)[tag], value)]
            names = matching or names
    if not names:
        return None
    return copied[max(names, key=lambda n: (tags(n).get("n", 0), n))]


# --- the page -----------------------------------------------------------------------------

TEMPLATE = """\
# Reproduction of Saitoh & Tighe, PRL 122, 188001 (2019)

<!-- generated by examples/reproduce_paper/report.py from the files of a study; do not edit:
regenerate it (see "How this page was made") -->

This page is written by `examples/reproduce_paper/report.py` from the files of one study:
every number on it is read from the sweep's catalogue, `law.json` and the tables of
`pykolm analyze`. **It was made from the study `{study_name}`** ({study_points} points, {study_done}
done; Kolmogorov runs at N = {kolmogorov_N}). The paper's runs have N = {paper_N} disks
(L = {paper_L} d0) and modes n = 1..{paper_modes}; ours are smaller (L = {our_L} d0), so our
q_n = 2 pi n / L start at {q_min} / d0 and reach {q_max} / d0 (the paper's: {paper_q_min} to
{paper_q_max} / d0).

## The study

{study_table}

- pykolm {versions}, source {sources}.
- Machine (this report's; the study ran on it with {workers} workers x {threads} thread(s)):
  {cpu_model}, {cpu_cores} logical cores.
- Wall time summed over the runs: Kolmogorov {wall_kolmogorov} h, shear {wall_shear} h
  ({cpu_hours} CPU-hours in all); the Kolmogorov runs took {ns_per_step} ns per particle-step.

### How this page was made

```text
{commands}
```

The study's small outputs are beside this page in `reproduction/data/`: the catalogue
(`catalog.csv`, one row per run with its parameters, version, source and summary numbers),
`law.json` and the tables of `pykolm analyze` (`runs.csv`, `alpha.csv`, `eq6.csv`,
`nonlocal_fits.csv`, `lengths.csv`).

One command does the same for the laptop scale (`examples/reproduce_paper/laptop.toml`, into
`reproduction/`), resuming where it stopped (finished runs are skipped):

```text
python examples/reproduce_paper/run.py --scale laptop -o reproduction
```

`--accept-rejected-law` is needed because the data reject Eq. (1) at the precision of our
shear runs (next section): the law stays a description to within {law_worst} of every
calibration point, which is the accuracy of sigma_L and so of alpha = sigma_xy / sigma_L
below.

### What the other scales cost

`pykolm sweep FILE --dry-run` prints every point and an estimate; at the rate the runs
above measured ({ns_per_step} ns per particle-step on one thread):

| sweep file | particle-steps | CPU-hours |
|---|---|---|
{cost_rows}

The dry run's own estimate comes from two short runs made there and then; it is 1.5-2x
high on an idle machine (docs/sweeps.md) and higher on a loaded one. `paper.toml` runs on any
Dask cluster: `python examples/reproduce_paper/run.py --scale paper -o paper --scheduler
tcp://HOST:8786`.

## The local law, Eq. (1)

The simple-shear runs of `{shear_dir}` ({law_points} points used, {law_left_out} left out).
phi_J = **{phi_J}**, profile-likelihood interval [{phi_J_lo}, {phi_J_hi}] (the paper:
phi_J = {paper_phi_J}).

{law_table}

{law_verdict} The two seeds of one (phi, gdot) differ by more than twice their combined
block error at {seed_scatter} points: the block errors do not cover the scatter between
packings, so chi2 measures that scatter as much as the law's shape.

{fig_law_flow} {fig_law_residuals}

## Fig. 1a: a snapshot

The paper: disks coloured by v_x / A, force chains around the nodes of u(y), N = 2048, n = 2.
Ours: the final state of the run below (N as in the study). Look for the force chains
bunched where the imposed flow reverses and the colours flattening between them.

{fig1a}

## Fig. 1b: the local law fails and depends on n

The paper: sigma_xy(y) against gdot(y), both over A, at phi = 0.82 and A = 1e-3: one curve
per n, apart from each other and from Eq. (1) (the n -> 0 limit). Ours, {ref_group}:

{fig1b}

Its number is alpha_xy(q_n) = Re sigma_hat_xy(q_n) / sigma_hat_L(q_n), which the local law
makes 1 at every n:

{alpha_table}

alpha_xy runs from {alpha_lo} to {alpha_hi}; chi2 of alpha = 1 is {chi2_one} (n points), of
one constant alpha for every n {chi2_const}: {fig1b_verdict}

## Fig. 2a-d: the profiles, shear localisation and phi above phi_J

The paper: v_x flattens at the anti-nodes and gdot vanishes there (shear localisation)
as n grows; phi(y) varies most there and rises above phi_J. Ours ({ref_group}, first seed of
each n; the red line of panel (d) is the figure's phi_J = {paper_phi_J}, ours is {phi_J}):

{fig2}

{loc_table}

A cosine shear rate has a plug fraction of {cosine_plug} and no third harmonic; a plug
fraction above it and a growing |c3/c1| are the localisation. The largest phi(y) is above
phi_J by more than two errors in {modes_above} modes here and in {runs_above} Kolmogorov runs
of the study.

## Fig. 3a: migration alone does not explain the profiles

The paper: sigma_xy(y) at n = 20 against the local law fed the measured phi(y) and gdot(y)
(closed diamonds) and the local balance with migration, Eqs. (3)-(4) (dotted): both miss.
Ours, {ref_group}, one panel per n (diamonds: sigma_L of the measured profiles; dotted: the
FEM local balance with migration; lines: the 2nd- and 4th-order fits):

{fig3a}

{fits_table}

The local law with the measured phi and gdot (the diamonds) has a median chi2/dof of
{median_local} over the {fits_runs} fitted runs of the study. The local balance with migration
is drawn in the figure only; `pykolm analyze` stores no chi2 of it.

## Fig. 3b: the fourth order fits where the second fails

The paper: the 4th-order relation follows sigma_xy(y) at n = 20 for every phi, the 2nd
(diffusion type) does not. Ours (one n across phi, written where the study has several phi
at one A):

{fig3b}

Over the study's {fits_runs} runs AIC prefers the 4th order in {best_4th}, the 2nd in
{best_2nd} and the local law in {best_local}; median chi2/dof local {median_local}, 2nd
{median_2nd}, 4th {median_4th}. The 4th-order fit has zeta on a bound in {at_bound_4th} runs.

## Fig. 4a: alpha(0) = 1 +- 0.1 and the |q| term at small A

The paper: alpha(q_n) with Eq. (6), alpha = alpha0 + psi |q| - (xi q)^2; alpha0 = 1 +- 0.1;
at small A a peak that needs the |q| term (the inset's slope 1). Ours:

{fig4a}

{eq6_table}

The preferred model's alpha0 is within 1 +- 0.1 in {alpha0_within} groups. The model AIC
prefers, by amplitude (a difference below about 2 is no real preference):

{abs_q_summary}

## Fig. 4b-c: psi, xi, zeta of a few d0

The paper: the lengths stay of order d0 for every phi and A below jamming, without a
divergence. Ours (inverse-variance means over a group's runs; fits on a bound left out):

{fig4bc}

{lengths_table}

The largest length here is {largest_length} d0.

## Where we differ, and why

{differences}

## Beyond the paper

### The normal-stress propagator

{beyond_normal}

### phi above phi_J

{beyond_above}

### Is the |q| term real?

{beyond_abs_q}

### Finite size

{beyond_size}
"""


def differences(inputs, values):
    items = []
    if values["law_rejected"]:
        items.append(f"- **Eq. (1) is rejected** (chi2/dof above; p < {inputs.law_json['reject_below_p']:g}): "
                     f"its residuals reach {values['law_worst']} and the seeds scatter beyond their "
                     "block errors. The paper reports fitted parameters without a goodness of fit. "
                     "alpha inherits the law's systematic error: alpha0 = 1 +- 0.1 is the test it "
                     "can pass, not alpha0 = 1 to the statistical error.")
    log = inputs.analysis / "analyze.log"
    if log.exists():
        lines = [l for l in log.read_text().splitlines() if l.startswith("run ")]
        outside = sum("outside its calibrated box" in l for l in lines)
        items.append(f"- In {outside} of {len(lines)} runs the law is evaluated outside its "
                     "calibrated box (analyze.log): the plugs' shear rates lie below the slowest "
                     "shear run, where Eq. (1) is extrapolated.")
    items.append(f"- Our box is L = {values['our_L']} d0 against the paper's {values['paper_L']} d0: "
                 f"the same q range needs fewer modes, and the smallest q_n is {values['q_min']} / d0 "
                 f"against {values['paper_q_min']} / d0, so alpha0 is extrapolated from further out.")
    if values["at_bound_4th"]:
        items.append(f"- The 4th-order fit puts zeta on its bound in {values['at_bound_4th']} of "
                     f"{values['fits_runs']} runs: there our profiles determine xi but not zeta.")
    return "\n".join(items)


def write_report(study, *, law=None, analysis=None, page=None, figures=None):
    """Write the page (default docs/REPRODUCTION.md) and its figures; returns the page path."""
    inputs = Inputs(study, law, analysis)
    page = Path(page) if page else DEFAULT_PAGE
    figures = Path(figures) if figures else page.parent / "reproduction"
    clear_figures(figures)
    copied = copy_figures(inputs, figures)
    copy_data(inputs, figures / "data")
    group = reference_group(inputs)
    results = group_results(inputs, group) if group else {}
    fig1a, fig2 = draw_run_figures(results, figures)

    from pykolm.fem import mean_disk_area
    k = inputs.kolmogorov
    our_L = float(k["L"].max()) if len(k) else float("nan")
    paper_L = math.sqrt(PAPER_N * mean_disk_area() / 0.82)
    values = {
        "paper_N": PAPER_N, "paper_modes": PAPER_MODES, "paper_phi_J": PAPER_PHI_J,
        "paper_L": f"{paper_L:.0f}", "our_L": f"{our_L:.0f}",
        "paper_q_min": f"{2 * math.pi / paper_L:.3f}", "paper_q_max": f"{2 * math.pi * PAPER_MODES / paper_L:.2f}",
        "q_min": f"{k['q_n'].min():.3f}" if len(k) else "n/a",
        "q_max": f"{k['q_n'].max():.2f}" if len(k) else "n/a",
        "ref_group": group_label(*group) if group else "no Kolmogorov runs",
        "shear_dir": inputs.shear_dir.name,
    }
    values.update(study_section(inputs))
    values["cpu_model"], values["cpu_cores"] = machine()
    values["commands"] = commands_section(inputs, page)
    cost_rows = []
    for name in ("laptop", "beyond", "paper"):
        steps, hours = cost_of(HERE / f"{name}.toml", values["rate"])
        cost_rows.append(f"| `{name}.toml` | {steps:.3g} | {hours:.3g} |")
    values["cost_rows"] = "\n".join(cost_rows)
    values.update(law_section(inputs))
    values["law_verdict"] = ("The data reject the law for both stresses." if values["law_rejected"]
                             else "The data accept the law.")
    values.update(local_law_claim(inputs, group) if group else local_law_claim(inputs, (0, 0, 0)))
    values["fig1b_verdict"] = fig1b_verdict(values)
    values.update(localisation_claim(inputs, group, results) if group else
                  {"loc_table": "", "cosine_plug": "", "modes_above": "n/a", "runs_above": "n/a"})
    values.update(nonlocal_claims(inputs, group or (0, 0, 0)))
    values.update(eq6_claim(inputs))
    values.update(lengths_claim(inputs))
    values["differences"] = differences(inputs, values)
    fig = {
        "fig_law_flow": (copied.get("law_flow_curves.png"), "law flow curves"),
        "fig_law_residuals": (copied.get("law_residuals.png"), "law residuals"),
        "fig1a": (fig1a, "Fig. 1a, ours"), "fig2": (fig2, "Fig. 2a-d, ours"),
        "fig1b": (find_figure(copied, "fig1b_", group) if group else None, "Fig. 1b, ours"),
        "fig3a": (find_figure(copied, "fig3a_", group) if group else None, "Fig. 3a, ours"),
        "fig3b": (find_figure(copied, "fig3b_", group), "Fig. 3b, ours"),
        "fig4a": (find_figure(copied, "fig4a_", group), "Fig. 4a, ours"),
        "fig4bc": (find_figure(copied, "fig4bc"), "Fig. 4b-c, ours"),
    }
    values.update({name: image(path, page, alt) for name, (path, alt) in fig.items()})
    shown = {Path(path).name for path, _ in fig.values() if path is not None}
    for name, path in copied.items():   # the page's folder holds what the page shows
        if name not in shown:
            path.unlink()
    values["beyond_normal"] = normal_stress_section(inputs, group) if group else not_run("")
    values["beyond_above"] = above_jamming_section(inputs) or not_run(
        "Kolmogorov runs at phi = 0.85 and 0.86 (A = 1e-3, n = 1..7), where the law has a yield "
        "stress: alpha(q_n), Eq. (6) and the non-local lengths above jamming, and whether xi grows "
        "there as the fluidity models' cooperativity length does.")
    ref = group or (0.82, 1e-3, 0)
    values["beyond_abs_q"] = abs_q_section(inputs, ref) or not_run(
        "Four seeds of the phi = 0.82, A = 1e-3 runs (n = 1..7): psi of Eq. (6) with an error "
        "from four independent packings, and the verdict whether it differs from 0 (by its "
        "standard errors and the AIC of the fits with and without |q|).")
    values["beyond_size"] = finite_size_section(inputs) or not_run(
        "phi = 0.82, A = 1e-3 at N = 4096 (n = 1..3) beside N = 16384: psi and xi of Eq. (6) and "
        "the 2nd-order xi at two box sizes over the same q range.")
    text = TEMPLATE.format(**values)
    page.parent.mkdir(parents=True, exist_ok=True)
    tmp = page.with_name(page.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, page)
    return page


def fig1b_verdict(values):
    try:
        chi2, dof = values["chi2_one"].split("/")
        chi2c, dofc = values["chi2_const"].split("/")
        one, const = float(chi2) / int(dof), float(chi2c) / max(int(dofc), 1)
    except ValueError:
        return "too few modes to tell."
    fails = "the local law fails" if one > 3 else "the local law is not excluded"
    depends = "alpha depends on n" if const > 3 else "no n-dependence beyond the errors"
    return f"{fails} (chi2/n = {one:.3g}), and {depends} (chi2/dof = {const:.3g})."


def main(argv=None):
    p = argparse.ArgumentParser(prog="report.py", description=__doc__.split("\n\n")[0])
    p.add_argument("study", metavar="STUDY_DIR", help="the sweep directory of the Kolmogorov runs")
    p.add_argument("--law", metavar="LAW.json", help="default: STUDY_DIR/law.json")
    p.add_argument("--analysis", metavar="DIR", help="pykolm analyze's output (default: STUDY_DIR/analysis)")
    p.add_argument("-o", "--output", metavar="PAGE.md", help=f"default: {DEFAULT_PAGE}")
    p.add_argument("--figures", metavar="DIR", help="where the PNGs go (default: reproduction/ beside the page)")
    args = p.parse_args(argv)
    page = write_report(args.study, law=args.law, analysis=args.analysis, page=args.output,
                        figures=args.figures)
    print(f"report.py: {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
