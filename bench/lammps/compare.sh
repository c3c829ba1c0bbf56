#!/usr/bin/env bash
# grains vs LAMMPS (Debian's `lammps`, gran/hooke) on the same flowing incline state, one core,
# measured back to back. Prints both rates and their ratio.
#   [ROUNDS=3] bench/lammps/compare.sh [STEPS] [TIME_TO_FLOW | FLOWING_STATE.ckpt]
# A flowing state made here in TIME_TO_FLOW (default 20) time units is still collapsing; a
# steady 19-degree state needs ~700 (grains run --scene incline --time 700 --out DIR).
set -euo pipefail
steps=${1:-100000}
flow=${2:-20}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
command -v lmp >/dev/null || { echo "skipped: lmp not found (apt-get install lammps)"; exit 0; }
cargo build --release -p grains-cli --manifest-path "$root/Cargo.toml" >/dev/null 2>&1
g="$root/target/release/grains"
work=$(mktemp -d -t grains-lammps.XXXXXX)
trap 'rm -rf "$work"' EXIT
if [ -f "$flow" ]; then
    mkdir -p "$work/flow"
    "$g" resume --threads 1 "$flow" --steps 0 --out "$work/flow" >/dev/null
else
    "$g" run --threads 1 --scene incline --time "$flow" --out "$work/flow" >/dev/null
fi
"$g" export "$work/flow/state.ckpt" --out "$work/flow.csv"
python3 "$here/csv2data.py" "$work/flow.csv" 25 "$work/flow.data"
dt=$(python3 -c "import json;print(json.load(open('$work/flow/manifest.json'))['dt'])")
n=$(python3 -c "import json;print(json.load(open('$work/flow/manifest.json'))['n_mobile'])")
# gamma_n of the LAMMPS form (m_eff gamma_n v_n) for equal unit disks: 2 zeta omega0 (e = 0.9)
gn=94.80
gt=$(python3 -c "print($gn * 20.0)")
# ROUNDS alternating pairs (LAMMPS then grains), so that a drift of the machine's speed within
# the sitting shows up in every pair instead of in one side; the ratio reported is the median.
rounds=${ROUNDS:-3}
pairs=()
for ((r = 1; r <= rounds; r++)); do
    lmp -in "$here/in.incline" -var DATA "$work/flow.data" -var DT "$dt" -var STEPS "$steps" \
        -var THETA 19 -var GN "$gn" -var GT "$gt" -log "$work/lammps.log" -echo none >/dev/null
    lammps_steps=$(grep -o 'Performance: .*' "$work/lammps.log" | sed -E 's/.* ([0-9.]+) timesteps\/s.*/\1/')
    lammps=$(python3 -c "print($lammps_steps * $n)")
    ours=$("$g" bench --threads 1 --from "$work/flow/state.ckpt" --steps "$steps" | tail -1 | awk '{print $2}')
    pairs+=("$lammps:$ours")
done
python3 - "${pairs[@]}" <<'PY'
import statistics, sys
ratios = []
for k, pair in enumerate(sys.argv[1:], 1):
    l, g = map(float, pair.split(":"))
    ratios.append(g / l)
    print(f"round {k}: lammps {l:.4e}  grains {g:.4e}  particle-steps/s  ratio {g / l:.2f}")
print(f"median ratio grains/lammps {statistics.median(ratios):.2f}")
PY
