"""The paper's measurement as one call: random packing -> FIRE -> Kolmogorov
flow -> steady-state window sampled in C -> profiles, files, diagnostics.

The run advances in chunks that end on block edges and checkpoint steps; a
checkpoint holds the full engine state and every accumulated sum, so a
resumed run is bit-identical to an uninterrupted one.
"""
import json
import time
from pathlib import Path

import numpy as np

from .. import _core
from . import profiles
from .._version import __version__, source_revision
from .config import KolmogorovConfig
from ..engine.flows import KolmogorovFlow
from .atomic import OutputExistsError, atomic_path, remove_leftovers
from .checkpoint import (NAME as CHECKPOINT, close_chunk, read_checkpoint, run_config, simulation_part,
                         write_checkpoint)
from .results import KolmogorovResult, write_result
from ..engine.simulate import Simulation
from .snapshots import write_snapshot

RESULT = "result.h5"
SNAPSHOT = "snapshot.gsd"
CONFIG = "config.toml"
# written next to the results by the CLI (pykolm.cli.main.write_figures)
FIGURES = ("snapshot.png", "profiles.png")
# what a run's config.toml says first: the folder it is in is the run's output
CONFIG_HEADER = ("# the config of the run in this folder (its output: this folder);\n"
                 "# continue it with `pykolm run --resume -o FOLDER`\n")


def _resumable_keys(d):
    # threads and skin change the speed only (a resumed run takes the skin the
    # checkpoint's list had); output is where the run is
    return {k: v for k, v in d.items() if k not in ("output", "threads", "skin")}


def run_kolmogorov(config=None, *, output=None, resume=False, force=False, progress=True):
    """Run the Kolmogorov-flow protocol of `config` (a KolmogorovConfig or a
    dict; default KolmogorovConfig()) and write into the output directory
    (`output`, default config.output): config.toml (the config, without an
    output: the folder is the run's), checkpoint.npz (the relaxed packing,
    then every config.checkpoint_interval steps), result.h5 and
    snapshot.gsd. Returns the KolmogorovResult.

    resume: continue from output/checkpoint.npz (the config must match; the
    folder may have moved since it was written).
    force: overwrite an existing output directory.
    A new run's config is checked (KolmogorovConfig.check_new_run) before
    anything is written.
    """
    cfg = config if isinstance(config, KolmogorovConfig) else KolmogorovConfig.from_dict(config or {})
    if resume and force:
        raise ValueError("resume and force exclude each other: choose one")
    out = Path(output if output is not None else cfg.output)
    if out.exists() and not out.is_dir():
        raise ValueError(f"output={str(out)!r} is not accepted: it is a file; the output is a directory")
    # the result records where it was written
    cfg = cfg.replace(output=str(out.resolve()))
    if resume:
        if not (out / CHECKPOINT).is_file():
            raise ValueError(f"cannot resume: no {CHECKPOINT} in {str(out)!r}")
        what = f"cannot resume {str(out)!r}: its {CHECKPOINT}"
        ck = read_checkpoint(out / CHECKPOINT, what)
        saved, own = run_config(ck, what)
        a, b = _resumable_keys(saved), _resumable_keys(cfg.to_dict())
        if a != b:
            diff = "; ".join(f"{k}: checkpoint {a.get(k)!r}, config {b.get(k)!r}"
                             for k in sorted(a.keys() | b.keys()) if a.get(k) != b.get(k))
            raise ValueError(f"cannot resume {str(out)!r}: the config differs from the checkpoint's ({diff})")
        # the resumed run goes on with the checkpoint's skin: record that one
        cfg = cfg.replace(skin=own.skin)
    else:
        cfg.check_new_run()
        if out.exists() and any(out.iterdir()) and not force:
            raise OutputExistsError(f"output directory {str(out)!r} exists: use --force to overwrite or --resume to continue")
        out.mkdir(parents=True, exist_ok=True)
        for name in (CHECKPOINT, RESULT, SNAPSHOT, *FIGURES):
            (out / name).unlink(missing_ok=True)
        with atomic_path(out / CONFIG) as tmp:
            # UTF-8 as TOML is read, whatever the locale
            tmp.write_text(CONFIG_HEADER + cfg.to_toml(without=("output",)), encoding="utf-8")
        ck = None
    for name in (CHECKPOINT, RESULT, SNAPSHOT, CONFIG, *FIGURES):
        remove_leftovers(out / name)
    if cfg.threads is not None:
        _core.set_num_threads(cfg.threads)
    return _Run(cfg, out, ck).execute(progress)


class _Run:
    def __init__(self, cfg, out, ck):
        self.cfg, self.out = cfg, out
        self.flow = KolmogorovFlow(cfg.amplitude, cfg.mode)
        self.start, self.end = cfg.window_steps
        self.block_len = (self.end - self.start) // cfg.n_blocks
        self.n_bins = cfg.n_bins
        if ck is None:
            t0 = time.perf_counter()
            relaxed, self.fire_info = cfg.relaxed_packing()
            self.sim = Simulation(relaxed, self.flow, dt=cfg.dt, skin=cfg.skin)
            self.block_bins = np.zeros((0, self.n_bins, len(_core.BIN_COLUMNS)))
            self.block_samples = np.zeros(0, dtype=np.int64)
            self.current = np.zeros((self.n_bins, len(_core.BIN_COLUMNS)))
            self.current_samples = 0
            self.series = np.zeros((0, len(_core.SERIES_COLUMNS)))
            self.wall = time.perf_counter() - t0
            self.resumed = 0
            self.sources = []
        else:
            self.fire_info = json.loads(str(ck["fire_json"]))
            self.sim = Simulation.from_checkpoint(simulation_part(ck), self.flow)
            self.block_bins = ck["block_bins"]
            self.block_samples = ck["block_samples"]
            self.current = ck["current"]
            self.current_samples = int(ck["current_samples"])
            self.series = ck["series"]
            self.wall = float(ck["wall"])
            self.resumed = int(ck["resumed"]) + 1
            self.sources = json.loads(str(ck["sources_json"]))
        # the source as the run starts (a tree edited or checked out during a
        # long run must not be recorded), once per part that differs
        source = source_revision()
        if not self.sources or self.sources[-1] != source:
            self.sources.append(source)
        self.L = self.sim.L

    def boundaries(self):
        ck = self.cfg.checkpoint_interval
        edges = {self.start + k * self.block_len for k in range(self.cfg.n_blocks + 1)}
        edges |= set(range(ck, self.end, ck))
        return sorted(e for e in edges if e > self.sim.step and e <= self.end)

    def checkpoint(self):
        data = {"sim_" + k: np.asarray(v) for k, v in self.sim.checkpoint().items()}
        data.update(block_bins=self.block_bins, block_samples=self.block_samples,
                    current=self.current, current_samples=self.current_samples,
                    series=self.series, wall=self.wall, resumed=self.resumed,
                    config_json=json.dumps(self.cfg.to_dict(without=("output",))),
                    fire_json=json.dumps(self.fire_info), sources_json=json.dumps(self.sources),
                    pykolm_version=__version__)
        write_checkpoint(self.out / CHECKPOINT, data)

    def execute(self, progress):
        from tqdm.auto import tqdm
        every = self.cfg.sample_every
        targets = self.boundaries()
        longest = max(np.diff([self.sim.step] + targets), default=0)
        # one sampler for the run, emptied after each chunk (chunks end on block edges)
        sampler = _core.BinSampler(self.n_bins, self.L, longest // every + 2)
        if self.sim.step == 0:
            # the relaxed packing: an interrupted run resumes after FIRE, which
            # can take longer than the first checkpoint interval of the flow
            self.checkpoint()
        bar = tqdm(total=self.end, initial=self.sim.step, disable=not progress, unit="step",
                   unit_scale=True, dynamic_ncols=True, desc="Kolmogorov flow")
        try:
            for target in targets:
                t0 = time.perf_counter()
                steps = target - self.sim.step
                sampler.reset()
                self.sim.run(steps, sampler=sampler, every=every)
                bins, n_samples, rows, _ = sampler.read()
                self.series = np.concatenate([self.series, rows])
                if self.sim.step > self.start:
                    self.current += bins
                    self.current_samples += n_samples
                if self.sim.step > self.start and (self.sim.step - self.start) % self.block_len == 0:
                    self.block_bins = np.concatenate([self.block_bins, self.current[None]])
                    self.block_samples = np.append(self.block_samples, self.current_samples)
                    self.current = np.zeros_like(self.current)
                    self.current_samples = 0
                close_chunk(self, t0, steps, self.end, bar, f"A t/d0 = {self.sim.strain:.3g}")
        finally:
            bar.close()
        return self.finish()

    def finish(self):
        cfg, L = self.cfg, self.L
        blocks = [profiles.profiles_from_sums(b, n, L, method=cfg.derivative)
                  for b, n in zip(self.block_bins, self.block_samples)]
        mean, err = profiles.block_statistics(blocks)
        h = L / self.n_bins
        mean["y"] = profiles.bin_centres(L, self.n_bins)
        mean["y_edges"] = np.arange(self.n_bins) * h
        err["y"] = err["y_edges"] = np.zeros(self.n_bins)  # exact bin positions
        fourier, fourier_err = {}, {}
        for name in ("v_x", "shear_rate", "sigma_xy", "sigma_yy", "phi"):
            per_block = profiles.fourier_coefficients([b[name] for b in blocks], L, cfg.mode)
            fourier[name] = profiles.fourier_coefficients(mean[name], L, cfg.mode)
            fourier_err[name] = np.abs(per_block).std(axis=0, ddof=1) / np.sqrt(len(blocks))
        res_ik, res_mop = profiles.momentum_residual(mean, L, cfg.mode)
        s = self.series
        series = {name: s[:, k] for k, name in enumerate(_core.SERIES_COLUMNS)}
        series["step"] = series["step"].astype(np.int64)   # the sampler stores floats, exact to 2^53
        series["time"] = series["step"] * cfg.dt
        series["strain"] = series["time"] * self.flow.strain_rate
        # what the run measured or chose; the parameters are in cfg
        metadata = dict(pykolm_version=__version__, pykolm_source=" then ".join(self.sources),
                        wall_time=self.wall,
                        threads_used=_core.get_num_threads(), L=L, q_n=self.flow.wavenumber(L),
                        n_bins=self.n_bins, checkpoint_interval=cfg.checkpoint_interval,
                        steps=self.sim.step,
                        window_steps=[self.start, self.end], n_rebuilds=self.sim.n_rebuilds,
                        resumed=self.resumed, **self.fire_info)
        state = self.sim.state
        result = KolmogorovResult(
            config=cfg, profiles=mean, errors=err, fourier=fourier, fourier_err=fourier_err,
            series=series, steady=profiles.steady_state_check(blocks, L, cfg.mode),
            momentum_residual=res_ik, momentum_residual_mop=res_mop, metadata=metadata,
            final_state=state, final_velocities=self.sim.velocities,
            contacts=self.sim.contact_pairs(),
            blocks={k: np.array([b[k] for b in blocks]) for k in blocks[0]})
        write_result(self.out / RESULT, result)
        write_snapshot(self.out / SNAPSHOT, state, result.final_velocities, self.sim.step)
        return result
