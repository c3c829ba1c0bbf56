#!/usr/bin/env bash
# The Verlet skin's effect on speed, measured on flowing states: `grains bench --from STATE --set
# skin=S`, one core, every skin once per round in alternating rounds (so a drift of the machine's
# speed within the sitting reaches every skin alike). Prints per state and skin the median
# particle-steps/s per CPU second (user + system time of the whole command, start-up included:
# on a shared machine it leaves out the time the process waited for a core, which the wall-clock
# rate that `bench` prints does not), its ratio to the skin `BASE`, the median wall-clock rate,
# the neighbour phase's share and the rebuild interval (medians over the rounds).
#   [ROUNDS=3] [SKINS="0.2 0.3 0.4 0.6 0.8 1.0"] [BASE=0.4] bench/skin_scan.sh [STEPS] STATE.ckpt ...
set -euo pipefail
steps=${1:-20000}
shift || true
[ $# -gt 0 ] || { echo "usage: bench/skin_scan.sh [STEPS] STATE.ckpt ..." >&2; exit 2; }
root=$(cd "$(dirname "$0")/.." && pwd)
g=${GRAINS:-$root/target/release/grains}
rounds=${ROUNDS:-3}
skins=${SKINS:-"0.2 0.3 0.4 0.6 0.8 1.0"}
base=${BASE:-0.4}
out=$(mktemp -t grains-skin.XXXXXX)
trap 'rm -f "$out"' EXIT
for ((r = 1; r <= rounds; r++)); do
    for state in "$@"; do
        for s in $skins; do
            /usr/bin/time -f "cpu %U %S" "$g" bench --threads 1 --from "$state" --set "skin=$s" \
                --steps "$steps" 2>&1 |
                awk -v st="$(basename "$state" .ckpt)" -v s="$s" -v steps="$steps" '
                    /^mobile grains/ {n = $3} /^rebuild every/ {every = $3}
                    /^neighbour/ {nb = $2} /^particle-steps/ {wall = $2}
                    /^cpu / {print st, s, n * steps / ($2 + $3), wall, nb, every}' >>"$out"
        done
    done
done
python3 - "$base" "$out" <<'PY'
import statistics, sys
from collections import defaultdict
base, rows = sys.argv[1], defaultdict(list)
for line in open(sys.argv[2]):
    state, skin, cpu, wall, share, every = line.split()
    rows[(state, skin)].append((float(cpu), float(share), float(every), float(wall)))
print("state skin cpu_rate_median ratio_to_base wall_rate_median neighbour_% rebuild_every cpu_rates")
for state in dict.fromkeys(k[0] for k in rows):
    ref = statistics.median(r[0] for r in rows[(state, base)])
    for (st, skin), runs in rows.items():
        if st != state:
            continue
        med = statistics.median(r[0] for r in runs)
        wall = statistics.median(r[3] for r in runs)
        print(f"{state} {skin} {med:.3e} {med / ref:.3f} {wall:.3e} {statistics.median(r[1] for r in runs):.1f}"
              f" {statistics.median(r[2] for r in runs):.1f} " + ",".join(f"{r[0]:.2e}" for r in runs))
PY
