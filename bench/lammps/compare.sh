#!/usr/bin/env bash
# grains vs LAMMPS (gran/hooke) on the same flowing states, one core, measured back to back:
# the shipped quick steady states of the incline (17.5°), the intruder (19.5°) and the silo
# (D_o = 20 d), each exported as a LAMMPS data file with its input script from make_input.py (same grains,
# contact law and walls; what differs is said there). Prints per round both rates, and one
# line per scene `SCENE median ratio X` (grains/LAMMPS particle-steps per second).
#   [ROUNDS=3] bench/lammps/compare.sh [STEPS] [STATE.ckpt ...]
# LAMMPS: Debian's `lammps` package, or `pip install lammps mpich` (the wheel's `lmp`).
set -euo pipefail
steps=${1:-20000}
shift || true
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
command -v lmp >/dev/null || { echo "skipped: lmp not found (apt-get install lammps, or pip install lammps mpich)"; exit 0; }
states=("$@")
if [ ${#states[@]} -eq 0 ]; then
    states=("$root/golden/steady/quick/incline-17.5.ckpt" "$root/golden/steady/quick/intruder-19.5.ckpt" "$root/golden/steady/quick/silo-20.ckpt")
fi
cargo build --release -p grains-cli --manifest-path "$root/Cargo.toml" >/dev/null 2>&1
g="$root/target/release/grains"
work=$(mktemp -d -t grains-lammps.XXXXXX)
trap 'rm -rf "$work"' EXIT
rounds=${ROUNDS:-3}
summary=()
for state in "${states[@]}"; do
    name=$(basename "$state" .ckpt)
    d="$work/$name"
    mkdir -p "$d"
    "$g" resume --threads 1 "$state" --steps 0 --out "$d/flow" >/dev/null
    "$g" export "$d/flow/state.ckpt" --format lammps-data --out "$d/flow.data"
    python3 "$here/make_input.py" "$d/flow/manifest.json" "$d/flow.data" "$d/in.lammps"
    dt=$(python3 -c "import json;print(json.load(open('$d/flow/manifest.json'))['dt'])")
    n=$(python3 -c "import json;print(json.load(open('$d/flow/manifest.json'))['n_mobile'])")
    # Alternating pairs (LAMMPS then grains), so that a drift of the machine's speed within the
    # sitting shows up in every pair instead of in one side; the ratio reported is the median.
    pairs=()
    for ((r = 1; r <= rounds; r++)); do
        OMP_NUM_THREADS=1 lmp -in "$d/in.lammps" -var DATA "$d/flow.data" -var DT "$dt" \
            -var STEPS "$steps" -log "$d/lammps.log" -echo none >/dev/null
        lammps_steps=$(grep -o 'Performance: .*' "$d/lammps.log" | sed -E 's/.* ([0-9.]+) timesteps\/s.*/\1/')
        lammps=$(python3 -c "print($lammps_steps * $n)")
        ours=$("$g" bench --threads 1 --from "$d/flow/state.ckpt" --steps "$steps" | tail -1 | awk '{print $2}')
        pairs+=("$lammps:$ours")
    done
    summary+=("$(python3 - "$name" "${pairs[@]}" <<'PY'
import statistics, sys
name, ratios = sys.argv[1], []
for k, pair in enumerate(sys.argv[2:], 1):
    l, g = map(float, pair.split(":"))
    ratios.append(g / l)
    print(f"{name} round {k}: lammps {l:.4e}  grains {g:.4e}  particle-steps/s  ratio {g / l:.2f}", file=sys.stderr)
print(f"{name.split('-')[0]} median ratio {statistics.median(ratios):.2f}")
PY
)")
done
printf '%s\n' "${summary[@]}"
