#!/usr/bin/env bash
# The intruder placement scan (docs/intruder-placement.md): intruder scene at 19.5 deg, quick
# numerics (--numerics soft: k_n 1e5, t_c/20, the quick profile's when the scan was made), one run per height from its own preparation, settled until steady
# (the criterion that made golden/steady/quick: 3 windows of 50, 3 %, at most 2500) and then
# averaged 500 time units in 10 time blocks with w = 1 d, as the quick reproduction averages.
# Resumable: a height whose avg/cg.acc exists is skipped; analyse with
#   grains study intruder-placement --scan DIR --out docs/intruder-placement
# Usage: scripts/intruder-scan.sh GRAINS_BINARY OUT_DIR [HEIGHT ...]
set -euo pipefail
bin=$1
out=$2
shift 2
heights=("$@")
if [ ${#heights[@]} -eq 0 ]; then heights=(5.8 6.5 7 8 10 12 15); fi
mkdir -p "$out"
for h in "${heights[@]}"; do
  dir="$out/h$h"
  if [ -f "$dir/avg/cg.acc" ]; then echo "h = $h: finished before"; continue; fi
  if [ ! -f "$dir/settle/steady" ]; then
    echo "h = $h: settling"
    status=0
    "$bin" run --threads 1 --numerics soft --scene intruder --set theta=19.5 \
      --set "intruder_height=$h" --until-steady --steady-window 50 --steady-windows 3 \
      --steady-tolerance 0.03 --time 2500 --series-every 1 --out "$dir/settle" || status=$?
    # exit 1 without a fault: not steady by t = 2500 (averaged anyway, marked so); a fault stops.
    if [ $status -eq 0 ]; then echo yes > "$dir/settle/steady"
    elif [ $status -eq 1 ] && ! grep -q '"status": "fault"' "$dir/settle/manifest.json"; then echo no > "$dir/settle/steady"
    else exit $status; fi
  fi
  echo "h = $h: averaging"
  "$bin" resume --threads 1 "$dir/settle/state.ckpt" --average 500 --time-blocks 10 \
    --cg-width 1 --out "$dir/avg"
done
