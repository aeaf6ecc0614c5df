#!/usr/bin/env bash
# Regenerates the FEniCSx reference outputs of every case that names one:
# installs dolfinx from Debian's packages if missing, writes each case's
# meshes and problem with `vv export`, and solves them with the case's
# script. Run from anywhere; takes about five minutes on 2 cores (the
# Hertz contact's finest level alone two).
#
#   reference/fenicsx/regenerate.sh            # every shared case
#   reference/fenicsx/regenerate.sh lame-cylinder
set -euo pipefail
cd "$(dirname "$0")/../.."

# dolfinx 0.5.2 for Debian 12's /usr/bin/python3. OpenBLAS replaces the
# reference BLAS that Debian selects otherwise: MUMPS's dense kernels run
# ten times faster with it, and a fair comparison gives FEniCSx the BLAS a
# user would install.
if ! /usr/bin/python3 -c "import dolfinx" 2>/dev/null \
    || ! ls /usr/lib/x86_64-linux-gnu/openblas-*/libblas.so.3 >/dev/null 2>&1; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q python3-dolfinx libopenblas0-openmp
fi

cargo build --release -q -p tavi-vv
declare -A script=(
    [mms-linear-elastic]=linear_elastic_mms.py
    [mms-linear-elastic-tube]=linear_elastic_mms.py
    [lame-cylinder]=lame_cylinder.py
    [hertz-contact]=hertz_contact.py
)
declare -A case_file=(
    [mms-linear-elastic]=cases/verification/mms-linear-elastic.toml
    [mms-linear-elastic-tube]=cases/verification/mms-linear-elastic-tube.toml
    [lame-cylinder]=cases/verification/lame-cylinder.toml
    [hertz-contact]=cases/contact/hertz-paraboloid-on-flat.toml
)
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=(mms-linear-elastic mms-linear-elastic-tube lame-cylinder hertz-contact)
for case in "${cases[@]}"; do
    out="reference/fenicsx/$case"
    target/release/vv export "${case_file[$case]}" --out "$out"
    /usr/bin/python3 "reference/fenicsx/${script[$case]}" "$out"
done
