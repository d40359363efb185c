#!/usr/bin/env bash
# Create benchmarks/_work/lammps-venv with the PyPI LAMMPS wheel (with MPI support).
# Idempotent: does nothing if the venv already imports lammps.
# Usage: bash benchmarks/setup_lammps.sh [python]   (default: python3)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/_work/lammps-venv"
py="${1:-python3}"
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import lammps" 2>/dev/null; then
    echo "lammps venv ready: $venv"
    exit 0
fi
mkdir -p "$here/_work"
"$py" -m venv "$venv"
"$venv/bin/python" -m pip install --upgrade pip
"$venv/bin/python" -m pip install "lammps[mpi]==2025.7.22.4.0" || "$venv/bin/python" -m pip install "lammps[mpi]"
"$venv/bin/python" -c "import lammps; l = lammps.lammps(cmdargs=['-nocite','-log','none','-screen','none']); print('LAMMPS', l.version()); l.close()"
echo "lammps venv ready: $venv"
