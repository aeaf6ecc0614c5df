#!/usr/bin/env bash
# Regenerates the LAMMPS reference outputs of the SPH cases: installs LAMMPS
# (with its SPH package) and MPICH from PyPI into reference/lammps/.venv if
# missing, writes each case's particles and problem with `vv export`, and
# runs them with sph_lammps.py on 2 MPI ranks. Run from anywhere.
#
#   reference/lammps/regenerate.sh              # every SPH case
#   reference/lammps/regenerate.sh poiseuille
set -euo pipefail
cd "$(dirname "$0")/../.."

venv=reference/lammps/.venv
if [ ! -x "$venv/bin/lmp" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install "lammps[mpi]"
fi

declare -A case_file=(
    [poiseuille]=cases/sph/poiseuille.toml
    [dam-break]=cases/sph/dam-break.toml
)
# The dam break's case compares its own resolution; its other exported
# levels are `vv bench`'s, timed over a few hundred steps only.
declare -A levels=(
    [dam-break]="--level 20"
)
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=(poiseuille dam-break)
for case in "${cases[@]}"; do
    if [ -z "${case_file[$case]:-}" ]; then
        echo "unknown case '$case'; known: ${!case_file[*]}" >&2
        exit 1
    fi
done

cargo build --release -q -p tavi-vv
for case in "${cases[@]}"; do
    out="reference/lammps/$case"
    target/release/vv export "${case_file[$case]}" --out "$out"
    "$venv/bin/python" reference/lammps/sph_lammps.py "$out" ${levels[$case]:-}
done
