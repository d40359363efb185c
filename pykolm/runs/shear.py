"""Simple shear as one call: random packing -> FIRE -> Lees-Edwards shear ->
samples spread evenly over a strain window -> steady stresses with block
errors, the power balance and a steady-state verdict, in files.

The sampling protocol (sample_steps, measure, window_statistics) is the one
of every simple-shear measurement in pykolm (pykolm.analysis.rheology.run_shear too).
The run advances in chunks that end on sample and checkpoint steps; a
checkpoint holds the engine state and every sample so far, so a resumed run
is bit-identical to an uninterrupted one.
"""
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _core
from . import checkpoint
from .._version import __version__, source_revision
from ..engine.flows import SimpleShear
from .atomic import OutputExistsError, atomic_path, remove_leftovers
from .profiles import block_statistics, too_few_blocks, trend_test
from .results import ResultReader, describe, open_result, write_attributes, write_state
from .shear_config import ShearConfig
from ..engine.simulate import Simulation
from ..engine.state import State

__all__ = ["CHECKPOINT", "CONFIG", "RESULT", "SERIES", "ShearConfig", "ShearResult", "load_shear_result",
           "measure", "measure_shear", "run_shear_job", "sample_steps", "window_statistics"]

RESULT = "result.h5"
CHECKPOINT = checkpoint.NAME
CONFIG = "config.toml"
# what a run's config.toml says first: the folder it is in is the run's output
CONFIG_HEADER = ("# the config of the shear run in this folder (its output: this folder);\n"
                 "# continue it with `pykolm shear --resume -o FOLDER`\n")
KIND = "pykolm simple-shear result"   # the result file's `kind` attribute
#: name -> (units, meaning) of each sample's columns, in order
SERIES = {
    "step": ("1", "step of the sample"),
    "strain": ("1", "strain gdot t of the sample"),
    "sigma_xy": ("k", "shear stress of the box, -(1/L^2) sum f_x y_ij (> 0 for gdot > 0)"),
    "sigma_yy": ("k", "normal stress of the box, (1/L^2) sum f_y y_ij (pressure-like, > 0)"),
    "pressure": ("k", "pressure (sigma_xx + sigma_yy) / 2"),
    "energy": ("k d0^2", "contact energy U"),
    "n_contacts": ("1", "number of overlapping pairs"),
    "power": ("k d0^2/t0", "dissipation power sum_i |F_i|^2 / eta"),
}
#: the steady (window) means, each with a block standard error NAME_err
STEADY = {
    "sigma_xy": ("k", "shear stress"),
    "sigma_yy": ("k", "normal stress (pressure-like)"),
    "pressure": ("k", "pressure (sigma_xx + sigma_yy) / 2"),
    "contact_number": ("1", "contacts per disk, 2 n_contacts / N (rattlers included)"),
}
#: every entry of a run's checkpoint (pykolm.runs.checkpoint's format): the run's
#: records, the samples so far as rows of SERIES, and the Simulation's
CHECKPOINT_KEYS = ("pykolm_version", "config_json", "fire_json", "sources_json", "series", "wall",
                   "resumed") + checkpoint.SIMULATION_ENTRIES


# --------------------------------------------------------------------------- the protocol

def sample_steps(start, end, samples):
    """Steps of the samples: the window's `samples` at start + (k + 1)
    (end - start) / samples, rounded (k = 0 .. samples - 1, so they reach
    its end), preceded by the transient's at the same spacing counted back
    from `start` (which is one of them: its energy starts dU/dt)."""
    spacing = (end - start) / samples
    back = np.rint(np.arange(int(start // spacing), -1, -1) * spacing).astype(np.int64)
    window = start + np.rint(np.arange(1, samples + 1) * spacing).astype(np.int64)
    return np.concatenate([start - back, window])


def measure(sim):
    """One sample of `sim` (a Simulation under SimpleShear): the SERIES columns."""
    c = sim.contacts()
    return (sim.step, sim.strain, c.stress[0, 1], c.stress[1, 1], c.pressure, c.energy,
            c.n_contacts, np.sum(c.forces ** 2))


def window_statistics(series, window_steps, *, rate, dt, L, N, n_blocks):
    """The steady numbers of a series (SERIES name -> array) whose samples
    after window_steps[0] are the window's and one of which is at
    window_steps[0]: the STEADY means and block standard errors, the block
    means, and the power balance sigma_xy gdot L^2 = <sum F^2>/eta + dU/dt:
    energy_drift = (Delta U / T) / (sigma_xy gdot L^2) over the window,
    power_residual = |work - <power> - Delta U / T| / work."""
    start, end = window_steps
    step = np.asarray(series["step"])
    inside = step > start
    values = dict(sigma_xy=series["sigma_xy"], sigma_yy=series["sigma_yy"], pressure=series["pressure"],
                  contact_number=2.0 * np.asarray(series["n_contacts"], dtype=float) / N)
    blocks = {k: np.asarray(v)[inside].reshape(n_blocks, -1).mean(axis=1) for k, v in values.items()}
    mean, err = block_statistics([{k: v[b] for k, v in blocks.items()} for b in range(n_blocks)])
    work = float(mean["sigma_xy"]) * rate * L ** 2
    energy = np.asarray(series["energy"])
    change = (energy[inside][-1] - energy[step == start][0]) / ((end - start) * dt)
    power = np.asarray(series["power"])[inside].mean()
    steady = steady_state_check({k: blocks[k] for k in ("sigma_xy", "sigma_yy")})
    return dict(mean={k: float(v) for k, v in mean.items()}, err={k: float(v) for k, v in err.items()},
                blocks=blocks, energy_drift=float(change / work),
                power_residual=float(abs(work - power - change) / abs(work)), steady=steady)


def steady_state_check(blocks, n_sigma=3.0, tolerance=0.02):
    """The steady-state verdict of the window's block means (name ->
    (n_blocks,)): each name's by pykolm.runs.profiles.trend_test; fewer than 4
    blocks leave it undetermined."""
    undetermined = too_few_blocks(len(next(iter(blocks.values()))))
    if undetermined:
        return undetermined
    tests = [trend_test(name, values, n_sigma, tolerance) for name, values in blocks.items()]
    return dict(steady=all(ok for ok, _ in tests), details="; ".join(line for _, line in tests))


# --------------------------------------------------------------------------- results

@dataclass
class ShearResult:
    """The steady state of a simple-shear run (units in SERIES and STEADY).

    mean / err: STEADY name -> window mean and block standard error; blocks:
    name -> (n_blocks,) block means; series: SERIES name -> array over every
    sample (transient and window; `step` int64); steady: {'steady': bool,
    'details': str}; energy_drift, power_residual: see window_statistics;
    metadata: version, source, L, steps, window_steps, wall time, FIRE
    outcome, ...; final_state: the State at the last sample (the window's end).
    """

    config: ShearConfig
    mean: dict
    err: dict
    blocks: dict
    series: dict
    steady: dict
    energy_drift: float
    power_residual: float
    metadata: dict
    final_state: State

    @property
    def window(self):
        """The strain window as run (its edges on steps)."""
        start, end = self.metadata["window_steps"]
        return (start * self.config.rate * self.config.dt, end * self.config.rate * self.config.dt)


def write_shear_result(path, result):
    """result.h5: attributes every parameter ("none" for None), the metadata,
    kind, units, the verdict and the power balance; groups steady/ (means and
    NAME_err), blocks/, series/ and snapshot/ (the final state)."""
    import h5py

    config = result.config.to_dict()
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        write_attributes(f, result, {k: config.get(k, "none") for k in result.config.__dataclass_fields__},
                         kind=KIND, energy_drift=result.energy_drift, power_residual=result.power_residual)
        g = f.create_group("steady")
        for k, (units, meaning) in STEADY.items():
            g[k] = result.mean[k]
            describe(g[k], units, f"window mean of the {meaning}")
            g[k + "_err"] = result.err[k]
            describe(g[k + "_err"], units, f"block standard error of the {meaning}")
        g = f.create_group("blocks")
        g.attrs["layout"] = "(n_blocks,): the mean of each block of the window, in order"
        for k, v in result.blocks.items():
            g[k] = v
            describe(g[k], STEADY[k][0], f"per block: {STEADY[k][1]}")
        g = f.create_group("series")
        g.attrs["layout"] = "one row per sample; those with step > window_steps[0] are the window's"
        for k, (units, meaning) in SERIES.items():
            g[k] = result.series[k]
            describe(g[k], units, meaning)
        write_state(f.create_group("snapshot"), result.final_state)


def load_shear_result(path):
    """The ShearResult in a result.h5 written by run_shear_job; a missing,
    foreign or damaged file raises (FileNotFoundError, ValueError) naming it."""
    refusal = f"{str(Path(path))!r} is not a readable pykolm simple-shear result"
    check = ResultReader(refusal)
    with open_result(path, refusal) as f:
        if f.attrs.get("kind") != KIND:
            raise ValueError(f"{str(Path(path))!r} is not a pykolm simple-shear result (its kind "
                             f"attribute is {f.attrs.get('kind')!r}, expected {KIND!r})")
        try:
            config = check.config(f, ShearConfig)
            n_blocks, n_samples = config.n_blocks, len(check.dataset(f, "series/step", (None,)))
            mean = {k: float(check.dataset(f, f"steady/{k}", ())) for k in STEADY}
            err = {k: float(check.dataset(f, f"steady/{k}_err", ())) for k in STEADY}
            blocks = {k: check.dataset(f, f"blocks/{k}", (n_blocks,)) for k in STEADY}
            series = {k: check.dataset(f, f"series/{k}", (n_samples,)) for k in SERIES}
            skip = set(ShearConfig.__dataclass_fields__) | {
                "kind", "units", "config_json", "steady", "steady_details", "energy_drift", "power_residual"}
            return ShearResult(
                config=config, mean=mean, err=err, blocks=blocks, series=series, steady=check.steady(f),
                energy_drift=float(check.attribute(f, "energy_drift")),
                power_residual=float(check.attribute(f, "power_residual")),
                metadata=check.metadata(f, skip), final_state=check.state(f))
        except (KeyError, TypeError) as exc:   # what the checks do not foresee
            what = f"missing entry {exc}" if isinstance(exc, KeyError) else str(exc)
            check.fail(what)


# --------------------------------------------------------------------------- the run

def measure_shear(config=None, *, progress=False):
    """Run the protocol of `config` (a ShearConfig or a dict) in memory, no
    files and no checkpoints; returns the ShearResult."""
    cfg = config if isinstance(config, ShearConfig) else ShearConfig.from_dict(config or {})
    if cfg.threads is not None:
        _core.set_num_threads(cfg.threads)
    return _Run(cfg, None).execute(progress)


def run_shear_job(config=None, *, output=None, resume=False, force=False, progress=True):
    """Run the simple-shear protocol of `config` (a ShearConfig or a dict;
    default ShearConfig()) and write into the output directory config.toml,
    checkpoint.npz (the relaxed packing, then every checkpoint_interval steps)
    and result.h5. Returns the ShearResult.

    resume: continue from output/checkpoint.npz (the config must match, but
    for output, threads and skin). force: overwrite an existing output.
    Bad input is refused (ConfigError, ValueError, OutputExistsError) before
    anything is written.
    """
    cfg = config if isinstance(config, ShearConfig) else ShearConfig.from_dict(config or {})
    out = Path(output if output is not None else cfg.output)
    cfg = cfg.replace(output=str(out.resolve()))
    if resume and force:
        raise ValueError("resume and force exclude each other: choose one")
    if out.exists() and not out.is_dir():
        raise ValueError(f"output={str(out)!r} is not accepted: it is a file; the output is a directory")
    if resume:
        if not (out / CHECKPOINT).is_file():
            raise ValueError(f"cannot resume: no {CHECKPOINT} in {str(out)!r}")
        what = f"cannot resume {str(out)!r}: its {CHECKPOINT}"
        ck = checkpoint.read_checkpoint(out / CHECKPOINT, what, keys=CHECKPOINT_KEYS)
        saved = _resumable_checkpoint(ck, what)
        a, b = _run_keys(saved.to_dict()), _run_keys(cfg.to_dict())
        if a != b:
            diff = "; ".join(f"{k}: checkpoint {a.get(k)!r}, config {b.get(k)!r}"
                             for k in sorted(a.keys() | b.keys()) if a.get(k) != b.get(k))
            raise ValueError(f"cannot resume {str(out)!r}: the config differs from the checkpoint's ({diff})")
        cfg = cfg.replace(skin=saved.skin)  # the list goes on with the checkpoint's skin
    else:
        cfg.check_new_run()
        if out.exists() and any(out.iterdir()) and not force:
            raise OutputExistsError(f"output directory {str(out)!r} exists: use --force to overwrite "
                                    "or --resume to continue")
        out.mkdir(parents=True, exist_ok=True)
        for name in (CHECKPOINT, RESULT):
            (out / name).unlink(missing_ok=True)
        with atomic_path(out / CONFIG) as tmp:
            tmp.write_text(CONFIG_HEADER + cfg.to_toml(without=("output",)), encoding="utf-8")
        ck = None
    for name in (CHECKPOINT, RESULT, CONFIG):
        remove_leftovers(out / name)
    if cfg.threads is not None:
        _core.set_num_threads(cfg.threads)
    result = _Run(cfg, ck, out / CHECKPOINT).execute(progress)
    write_shear_result(out / RESULT, result)
    return result


def _run_keys(d):
    # threads and skin change the speed only; output is where the run is
    return {k: v for k, v in d.items() if k not in ("output", "threads", "skin")}


def _resumable_checkpoint(ck, what):
    """The ShearConfig a checkpoint was written for, once its parts are seen
    to fit it: a damaged or edited file is refused by name."""
    try:
        saved = ShearConfig.from_dict(json.loads(str(ck["config_json"])))
        for key in ("fire_json", "sources_json"):
            json.loads(str(ck[key]))
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{what} is damaged: {exc}") from None
    steps = sample_steps(*saved.window_steps, saved.samples)
    checks = [("sim_x", np.shape(ck["sim_x"]) == (saved.N,), f"{saved.N} positions"),
              ("sim_dt", np.shape(ck["sim_dt"]) == () and float(ck["sim_dt"]) == saved.dt, f"dt = {saved.dt!r}"),
              ("series", np.ndim(ck["series"]) == 2 and np.shape(ck["series"])[1] == len(SERIES)
               and len(ck["series"]) <= len(steps), f"at most {len(steps)} rows of {len(SERIES)} columns"),
              ("sim_step", np.shape(ck["sim_step"]) == () and 0 <= int(ck["sim_step"]) <= saved.window_steps[1],
               f"a step in 0 .. {saved.window_steps[1]}")]
    for key, ok, expected in checks:
        if not ok:
            raise ValueError(f"{what} is damaged or not its config's run: {key} does not hold {expected}")
    return saved


class _Run:
    def __init__(self, cfg, ck, checkpoint_path=None):
        self.cfg, self.path = cfg, checkpoint_path
        self.flow = SimpleShear(cfg.rate)
        self.window_steps = cfg.window_steps
        self.steps = sample_steps(*self.window_steps, cfg.samples)
        if ck is None:
            t0 = time.perf_counter()
            relaxed, self.fire_info = cfg.relaxed_packing()
            self.sim = Simulation(relaxed, self.flow, dt=cfg.dt, skin=cfg.skin)
            self.rows = []
            self.wall, self.resumed, self.sources = time.perf_counter() - t0, 0, []
        else:
            self.fire_info = json.loads(str(ck["fire_json"]))
            self.sim = Simulation.from_checkpoint(checkpoint.simulation_part(ck), self.flow)
            self.rows = [tuple(r) for r in ck["series"]]
            self.wall, self.resumed = float(ck["wall"]), int(ck["resumed"]) + 1
            self.sources = json.loads(str(ck["sources_json"]))
        source = source_revision()   # as this part of the run starts
        if not self.sources or self.sources[-1] != source:
            self.sources.append(source)

    def checkpoint(self):
        if self.path is None:
            return
        data = {"sim_" + k: np.asarray(v) for k, v in self.sim.checkpoint().items()}
        data.update(series=np.array(self.rows, dtype=float).reshape(-1, len(SERIES)), wall=self.wall,
                    resumed=self.resumed, config_json=json.dumps(self.cfg.to_dict()),
                    fire_json=json.dumps(self.fire_info), sources_json=json.dumps(self.sources))
        checkpoint.write_checkpoint(self.path, data)

    def execute(self, progress):
        from tqdm.auto import tqdm
        end, every = self.window_steps[1], self.cfg.checkpoint_interval
        sampled = set(self.steps.tolist())
        targets = sorted(s for s in sampled | set(range(every, end, every)) | {end} if s > self.sim.step)
        if self.sim.step == 0:
            if 0 in sampled and not self.rows:
                self.rows.append(measure(self.sim))
            self.checkpoint()   # the relaxed packing: a resumed run skips FIRE
        bar = tqdm(total=end, initial=self.sim.step, disable=not progress, unit="step",
                   unit_scale=True, dynamic_ncols=True, desc="simple shear")
        try:
            for target in targets:
                t0 = time.perf_counter()
                steps = target - self.sim.step
                self.sim.run(steps)
                if target in sampled:
                    self.rows.append(measure(self.sim))
                checkpoint.close_chunk(self, t0, steps, end, bar, f"strain {self.sim.strain:.3g}")
        finally:
            bar.close()
        return self.finish()

    def finish(self):
        cfg, L = self.cfg, self.sim.L
        table = np.array(self.rows, dtype=float).reshape(-1, len(SERIES))
        series = {k: table[:, j] for j, k in enumerate(SERIES)}
        series["step"] = series["step"].astype(np.int64)
        series["n_contacts"] = series["n_contacts"].astype(np.int64)
        stats = window_statistics(series, self.window_steps, rate=cfg.rate, dt=cfg.dt, L=L, N=cfg.N,
                                  n_blocks=cfg.n_blocks)
        metadata = dict(pykolm_version=__version__, pykolm_source=" then ".join(self.sources),
                        wall_time=self.wall, threads_used=_core.get_num_threads(), L=L,
                        steps=self.sim.step, window_steps=list(self.window_steps),
                        checkpoint_interval=cfg.checkpoint_interval, n_rebuilds=self.sim.n_rebuilds,
                        resumed=self.resumed, **self.fire_info)
        return ShearResult(config=cfg, mean=stats["mean"], err=stats["err"], blocks=stats["blocks"],
                           series=series, steady=stats["steady"], energy_drift=stats["energy_drift"],
                           power_residual=stats["power_residual"], metadata=metadata,
                           final_state=self.sim.state)
