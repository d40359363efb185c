"""Drive the PyPI LAMMPS wheel on a pykolm configuration (benchmark and cross-check).
Imported by bench_throughput.py, check_lammps_model.py and profile_hotloop.py; the wheel is
installed by benchmarks/setup_lammps.sh.

The model (DESIGN.md section 1) in LAMMPS terms, units lj, dimension 2:

* ``pair_style harmonic/cut``: E = k (rc - r)^2 for r < rc, so k = 0.5 gives the
  unit-stiffness contact f = (Ri + Rj - r) n with energy (1/2) overlap^2; the cutoff of
  each type pair is rc = Ri + Rj.
* ``fix brownian 1.0 SEED gamma_t 1.0 rng none``: noise-free overdamped Euler,
  x += dt F / gamma_t (the temperature must be > 0 but is unused with ``rng none``).
* ``fix addforce v_fx 0 0`` with the atom-style variable fx = eta A sin(q y): the imposed
  Kolmogorov flow u = (A sin(q y), 0), q = 2 pi n / L, enters as the drag force eta u.

LAMMPS's Verlet order (initial_integrate = the move with the current forces, then pair
forces, then post_force = addforce; setup computes both before step 1) makes each step
x(t+dt) = x + dt (u(x) + F(x)/eta), the same explicit Euler step as pykolm.

The wheel (``pip install "lammps[mpi]"``) ships the ``lmp`` binary inside the ``lammps``
package and pulls in the ``mpich`` wheel, whose ``libmpi.so.12`` lives in the venv's
``lib/`` and whose hydra ``mpirun`` lives in the venv's ``bin/``. We call the binary
directly with LD_LIBRARY_PATH set (this is what the venv's ``bin/lmp`` Python shim does,
minus one Python start per rank).
"""
from __future__ import annotations

import glob
import os
import re
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DEFAULT_VENV = HERE / "_work" / "lammps-venv"

LOOP_RE = re.compile(
    r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


@dataclass
class LammpsInstall:
    venv: Path
    lmp: Path        # the real binary
    mpirun: Path
    libdir: Path

    def env(self, omp_threads: int = 1) -> dict:
        env = dict(os.environ)
        old = env.get("LD_LIBRARY_PATH", "")
        env["LD_LIBRARY_PATH"] = str(self.libdir) + (":" + old if old else "")
        env["OMP_NUM_THREADS"] = str(omp_threads)
        return env

    def version(self) -> str:
        """E.g. 'LAMMPS (22 Jul 2025 - Update 4)'."""
        out = subprocess.run([str(self.lmp), "-in", "/dev/null", "-log", "none"], env=self.env(),
                             capture_output=True, text=True, check=True).stdout
        return next(l.strip() for l in out.splitlines() if l.startswith("LAMMPS ("))


def find_lammps(venv: str | Path | None = None, setup: bool = True) -> LammpsInstall:
    """Locate (and with ``setup`` create, via setup_lammps.sh) the LAMMPS venv."""
    venv = Path(venv or os.environ.get("PYKOLM_LAMMPS_VENV", DEFAULT_VENV))
    cands = glob.glob(str(venv / "lib" / "python*" / "site-packages" / "lammps" / "lmp"))
    if not cands and setup:
        subprocess.run(["bash", str(HERE / "setup_lammps.sh")], check=True)
        cands = glob.glob(str(venv / "lib" / "python*" / "site-packages" / "lammps" / "lmp"))
    if not cands:
        raise FileNotFoundError(f"no LAMMPS binary under {venv}; run benchmarks/setup_lammps.sh")
    return LammpsInstall(venv=venv, lmp=Path(cands[0]), mpirun=venv / "bin" / "mpirun",
                         libdir=venv / "lib")


def type_radii(radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Map per-particle radii to LAMMPS types 1..T (sorted radii). Returns (types, Rtype)."""
    rt, types = np.unique(radii, return_inverse=True)
    if len(rt) > 4:
        raise ValueError(f"expected a few distinct radii, got {len(rt)}")
    return types.astype(np.int64) + 1, rt


def write_data(path: str | Path, positions: np.ndarray, radii: np.ndarray, L: float) -> np.ndarray:
    """Write a 2D LAMMPS data file (atom_style atomic, one type per radius).

    Box [0, L) x [0, L), z in [-0.5, 0.5], all z = 0; coordinates with 17 significant
    digits (exact round trip). Returns the per-type radii.
    """
    pos = np.asarray(positions, dtype=np.float64)
    types, rt = type_radii(np.asarray(radii))
    n = len(pos)
    with open(path, "w") as f:
        f.write("pykolm configuration (benchmarks/lammps_driver.py)\n\n")
        f.write(f"{n} atoms\n{len(rt)} atom types\n\n")
        f.write(f"0.0 {L!r} xlo xhi\n0.0 {L!r} ylo yhi\n-0.5 0.5 zlo zhi\n\n")
        f.write("Masses\n\n" + "".join(f"{t + 1} 1.0\n" for t in range(len(rt))) + "\n")
        f.write("Atoms # atomic\n\n")
        ids = np.arange(1, n + 1)
        lines = [f"{i} {t} {x!r} {y!r} 0.0\n" for i, t, x, y in
                 zip(ids.tolist(), types.tolist(), pos[:, 0].tolist(), pos[:, 1].tolist())]
        f.write("".join(lines))
    return rt


def input_script(data: str, rt: np.ndarray, L: float, *, amplitude: float, mode: int,
                 dt: float, steps: int, eta: float = 1.0, dump: str | None = None,
                 skin: float = 0.3, seed: int = 12345) -> str:
    """The LAMMPS input for ``steps`` Euler steps under Kolmogorov flow (amplitude, mode;
    eta the drag coefficient), with a neighbour skin of ``skin``."""
    q = 2.0 * np.pi * mode / L
    s = [
        "units lj", "dimension 2", "boundary p p p", "atom_style atomic",
        f"read_data {data}",
        "pair_style harmonic/cut",
    ]
    for a in range(len(rt)):
        for b in range(a, len(rt)):
            s.append(f"pair_coeff {a + 1} {b + 1} 0.5 {float(rt[a] + rt[b])!r}")
    s += [
        f"neighbor {skin!r} bin",
        "neigh_modify every 1 delay 0 check yes",
        f"fix move all brownian 1.0 {seed} gamma_t {eta!r} rng none",
    ]
    if amplitude != 0.0:
        s += [f"variable fx atom {eta * amplitude!r}*sin({q!r}*y)",
              "fix flow all addforce v_fx 0.0 0.0"]
    s += [f"timestep {dt!r}", "thermo 0", f"run {steps}"]
    if dump:
        s.append(f"write_dump all custom {dump} id x y modify sort id format float %.17g")
    return "\n".join(s) + "\n"


@dataclass
class LammpsRun:
    loop_time: float
    procs: int
    steps: int
    natoms: int
    positions: np.ndarray | None
    log: str

    @property
    def cpu_pct(self) -> float | None:
        """LAMMPS's own '% CPU use' line (per task and thread)."""
        m = re.search(r"([0-9.]+)% CPU use with", self.log)
        return float(m.group(1)) if m else None

    @property
    def neighbor_builds(self) -> int | None:
        m = re.search(r"Neighbor list builds = (\d+)", self.log)
        return int(m.group(1)) if m else None

    @property
    def particle_steps_per_s(self) -> float:
        return self.natoms * self.steps / self.loop_time


def read_dump(path: str | Path, n: int) -> np.ndarray:
    with open(path) as f:
        lines = f.readlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
    arr = np.loadtxt(lines[start:start + n])
    arr = arr[np.argsort(arr[:, 0])]
    return arr[:, 1:3].copy()


def run_lammps(inst: LammpsInstall, positions, radii, L, *, amplitude=1e-3, mode=2, dt=0.1,
               steps=1000, procs=1, omp_threads=1, dump=False, skin=0.3,
               workdir: str | Path | None = None, data_file: str | Path | None = None,
               timeout: float | None = None) -> LammpsRun:
    """Run LAMMPS on this configuration; return the loop time (setup excluded) and,
    with ``dump``, the final positions in the original particle order.

    ``procs`` > 1 uses the venv's MPICH mpirun; ``omp_threads`` > 1 uses the OPENMP
    package (``-sf omp -pk omp T``). ``data_file``: reuse an already written data file.
    """
    tmp = None
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="pykolm-lmp-")
        workdir = tmp.name
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    try:
        if data_file is None:
            data_file = workdir / "config.data"
            rt = write_data(data_file, positions, radii, L)
        else:
            rt = type_radii(np.asarray(radii))[1]
        dump_path = str(workdir / "final.dump") if dump else None
        inp = workdir / "in.kolm"
        inp.write_text(input_script(str(data_file), rt, L, amplitude=amplitude, mode=mode,
                                    dt=dt, steps=steps, dump=dump_path, skin=skin))
        cmd = [str(inst.lmp), "-in", str(inp), "-log", "none", "-nocite"]
        if omp_threads > 1:
            cmd += ["-sf", "omp", "-pk", "omp", str(omp_threads)]
        if procs > 1:
            cmd = [str(inst.mpirun), "-np", str(procs)] + cmd
        p = subprocess.run(cmd, env=inst.env(omp_threads), capture_output=True, text=True,
                           cwd=workdir, timeout=timeout)
        if p.returncode != 0:
            raise RuntimeError(f"LAMMPS failed ({p.returncode}):\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
        m = LOOP_RE.findall(p.stdout)
        if not m:
            raise RuntimeError("no 'Loop time' line in LAMMPS output:\n" + p.stdout[-3000:])
        lt, pr, st, na = m[-1]
        pos = read_dump(dump_path, len(positions)) if dump else None
        return LammpsRun(float(lt), int(pr), int(st), int(na), pos, p.stdout)
    finally:
        if tmp is not None:
            tmp.cleanup()
