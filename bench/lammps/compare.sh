#!/usr/bin/env bash
# grains vs LAMMPS (gran/hooke) on the same flowing states, one core, measured back to back:
# by default the shipped quick steady states of the incline (17.5°), the intruder (19.5°) and
# the silo (D_o = 20 d), each exported as a LAMMPS data file with its input script from
# make_input.py (same grains, contact law and walls; what differs is said there).
#   [ROUNDS=3] [LAMMPS_SKINS="0.1 0.2 ..."] [GRAINS_SKINS="0.3 0.4 ..."] [SCAN_STEPS=N]
#       [GRAINS=BINARY] bench/lammps/compare.sh [STEPS] [STATE.ckpt ...]
# (GRAINS: a grains binary to measure instead of building this tree's release binary.)
# Each code runs at its own best Verlet skin, per state: first a scan (every skin of the list
# once per round, ROUNDS alternating rounds of SCAN_STEPS steps, default STEPS / 2), the skin of
# the highest median rate kept; a one-element list fixes the skin. Then ROUNDS alternating pairs
# (LAMMPS then grains) of STEPS steps at those skins. Rates are particle-steps per CPU second of
# the timed loop where the machine is shared: LAMMPS's loop rate times 100 / its "% CPU use",
# grains' particle count × steps over the user + system time of `grains bench` (start-up
# included, which counts against grains). Prints per round both rates and the wall-clock ones,
# and one line per scene `SCENE median ratio X (cpu) Y (wall) skins lammps S grains S`
# (grains/LAMMPS particle-steps per second).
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
if [ -n "${GRAINS:-}" ]; then
    g=$GRAINS
else
    cargo build --release -p grains-cli --manifest-path "$root/Cargo.toml" >/dev/null 2>&1
    g="$root/target/release/grains"
fi
work=$(mktemp -d -t grains-lammps.XXXXXX)
trap 'rm -rf "$work"' EXIT
rounds=${ROUNDS:-3}
lammps_skins=${LAMMPS_SKINS:-"0.2 0.3 0.4 0.6 0.8 1.0"}
grains_skins=${GRAINS_SKINS:-"0.4 0.5 0.6 0.8"}
scan_steps=${SCAN_STEPS:-$((steps / 2))}

# `lammps DIR SKIN STEPS`: "cpu_rate wall_rate" in particle-steps/s.
lammps() {
    OMP_NUM_THREADS=1 lmp -in "$1/in.lammps" -var DATA "$1/flow.data" -var DT "$dt" \
        -var STEPS "$3" -var SKIN "$2" -log "$1/lammps.log" -echo none >/dev/null
    python3 - "$1/lammps.log" "$n" <<'PY'
import re, sys
log, n = open(sys.argv[1]).read(), int(sys.argv[2])
wall = float(re.search(r"Performance: .* ([0-9.]+) timesteps/s", log).group(1)) * n
cpu = float(re.search(r"([0-9.]+)% CPU use", log).group(1))
print(wall * 100.0 / cpu, wall)
PY
}

# `grains_rate STATE SKIN STEPS`: "cpu_rate wall_rate" in particle-steps/s.
grains_rate() {
    /usr/bin/time -f "cpu %U %S" "$g" bench --threads 1 --from "$1" --set "skin=$2" --steps "$3" 2>&1 |
        awk -v steps="$3" '/^mobile grains/ {n = $3} /^particle-steps/ {wall = $2}
            /^cpu / {print n * steps / ($2 + $3), wall}'
}

# `best NAME LIST`: reads "skin cpu_rate" lines, prints the skin of the highest median rate.
best() {
    python3 -c '
import statistics, sys
from collections import defaultdict
rates = defaultdict(list)
for line in sys.stdin:
    skin, rate = line.split()[:2]
    rates[skin].append(float(rate))
for skin, r in rates.items():
    print(f"  {sys.argv[1]} skin {skin}: median {statistics.median(r):.3e} ({len(r)} runs)", file=sys.stderr)
print(max(rates, key=lambda s: statistics.median(rates[s])))' "$1"
}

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
    # The skin scans, alternating rounds over the skins of both codes.
    : >"$d/scan.lammps"
    : >"$d/scan.grains"
    set -- $lammps_skins
    ls_n=$#
    set -- $grains_skins
    gs_n=$#
    if [ "$ls_n" -gt 1 ] || [ "$gs_n" -gt 1 ]; then
        echo "$name: skin scan, $rounds rounds of $scan_steps steps" >&2
        for ((r = 1; r <= rounds; r++)); do
            if [ "$ls_n" -gt 1 ]; then
                for s in $lammps_skins; do echo "$s $(lammps "$d" "$s" "$scan_steps")" >>"$d/scan.lammps"; done
            fi
            if [ "$gs_n" -gt 1 ]; then
                for s in $grains_skins; do echo "$s $(grains_rate "$d/flow/state.ckpt" "$s" "$scan_steps")" >>"$d/scan.grains"; done
            fi
        done
    fi
    if [ "$ls_n" -gt 1 ]; then lskin=$(best lammps <"$d/scan.lammps"); else lskin=$lammps_skins; fi
    if [ "$gs_n" -gt 1 ]; then gskin=$(best grains <"$d/scan.grains"); else gskin=$grains_skins; fi
    # Alternating pairs (LAMMPS then grains), so that a drift of the machine's speed within the
    # sitting shows up in every pair instead of in one side; the ratio reported is the median.
    pairs=()
    for ((r = 1; r <= rounds; r++)); do
        pairs+=("$(lammps "$d" "$lskin" "$steps" | tr ' ' ':'):$(grains_rate "$d/flow/state.ckpt" "$gskin" "$steps" | tr ' ' ':')")
    done
    summary+=("$(python3 - "$name" "$lskin" "$gskin" "${pairs[@]}" <<'PY'
import statistics, sys
name, lskin, gskin, cpu, wall = sys.argv[1], sys.argv[2], sys.argv[3], [], []
for k, pair in enumerate(sys.argv[4:], 1):
    lc, lw, gc, gw = map(float, pair.split(":"))
    cpu.append(gc / lc)
    wall.append(gw / lw)
    print(f"{name} round {k}: lammps {lc:.4e} (wall {lw:.4e})  grains {gc:.4e} (wall {gw:.4e})"
          f"  particle-steps/s  ratio {gc / lc:.2f} (wall {gw / lw:.2f})", file=sys.stderr)
print(f"{name.split('-')[0]} median ratio {statistics.median(cpu):.2f} (cpu) "
      f"{statistics.median(wall):.2f} (wall) skins lammps {lskin} grains {gskin}")
PY
)")
done
printf '%s\n' "${summary[@]}"
