#!/usr/bin/env bash
# The intruder configuration scan (docs/intruder-placement.md, "The intruder's configuration"):
# one run per line of QUEUE, each from its own preparation with the quick numerics (--numerics
# fast: k_n 1e6, t_c/10, the quick profile's), settled until steady by the criterion that made
# the shipped quick states (3 windows of 50, 3 %, at most 2500 time units), then averaged 500
# time units in 10 time blocks with w = 1 d, as the quick reproduction averages. One thread.
#
# QUEUE: one run per line, "NAME SEED KEY=VALUE ..." (the --set settings besides theta, seed
# and the quick numerics; a line may set theta itself); '#' starts a comment. The queue file is
# read again before every run, so lines can be added while the scan runs. Resumable: a run
# whose DIR/NAME/sSEED/avg/cg.acc exists is skipped; analyse with
#   grains study intruder-config --scan DIR --plain PLAIN.acc --out docs/intruder-placement
# Usage: scripts/intruder-config-scan.sh GRAINS_BINARY OUT_DIR QUEUE
set -euo pipefail
bin=$1
out=$2
queue=$3
mkdir -p "$out"
next_run() {
  # The first queued run not finished yet: "NAME SEED SETTINGS...".
  grep -v '^\s*#' "$queue" | grep -v '^\s*$' | while read -r name seed rest; do
    if [ ! -f "$out/$name/s$seed/avg/cg.acc" ]; then echo "$name $seed $rest"; break; fi
  done
}
while true; do
  line=$(next_run)
  if [ -z "$line" ]; then echo "queue done"; break; fi
  read -r name seed rest <<<"$line"
  dir="$out/$name/s$seed"
  sets=(--set theta=19.5 --set "seed=$seed")
  for kv in $rest; do sets+=(--set "$kv"); done
  mkdir -p "$dir"
  echo "$rest" > "$dir/settings"
  if [ ! -f "$dir/settle/steady" ]; then
    echo "$(date -u +%H:%M:%S) $name seed $seed: settling ($rest)"
    status=0
    "$bin" run --threads 1 --numerics fast --scene intruder "${sets[@]}" --until-steady \
      --steady-window 50 --steady-windows 3 --steady-tolerance 0.03 --time 2500 \
      --series-every 1 --out "$dir/settle" || status=$?
    # exit 1 without a fault: not steady by t = 2500 (averaged anyway, marked so); a fault stops.
    if [ $status -eq 0 ]; then echo yes > "$dir/settle/steady"
    elif [ $status -eq 1 ] && ! grep -q '"status": "fault"' "$dir/settle/manifest.json"; then echo no > "$dir/settle/steady"
    else exit $status; fi
  fi
  echo "$(date -u +%H:%M:%S) $name seed $seed: averaging"
  "$bin" resume --threads 1 "$dir/settle/state.ckpt" --average 500 --time-blocks 10 \
    --cg-width 1 --out "$dir/avg"
done
