#!/usr/bin/env bash
# One run of the intruder scans (scripts/intruder-scan.sh, scripts/intruder-config-scan.sh):
# the intruder scene from its own preparation, settled until steady by the criterion that made
# the shipped quick states (3 windows of 50, 3 %, at most 2500 time units; DIR/settle/steady
# says yes or no), then averaged 500 time units in 10 time blocks with w = 1 d (DIR/avg), as
# the quick reproduction averages. One thread. A settled run is not settled again.
# Usage: scripts/intruder-run.sh GRAINS_BINARY NUMERICS DIR [--set KEY=VALUE ...]
set -euo pipefail
bin=$1
numerics=$2
dir=$3
shift 3
if [ ! -f "$dir/settle/steady" ]; then
  status=0
  "$bin" run --threads 1 --numerics "$numerics" --scene intruder "$@" --until-steady \
    --steady-window 50 --steady-windows 3 --steady-tolerance 0.03 --time 2500 \
    --series-every 1 --out "$dir/settle" || status=$?
  # exit 1 without a fault: not steady by t = 2500 (averaged anyway, marked so); a fault stops.
  if [ $status -eq 0 ]; then echo yes > "$dir/settle/steady"
  elif [ $status -eq 1 ] && ! grep -q '"status": "fault"' "$dir/settle/manifest.json"; then echo no > "$dir/settle/steady"
  else exit $status; fi
fi
"$bin" resume --threads 1 "$dir/settle/state.ckpt" --average 500 --time-blocks 10 \
  --cg-width 1 --out "$dir/avg"
