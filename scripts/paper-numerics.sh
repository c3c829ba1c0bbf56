#!/usr/bin/env bash
# Quick against paper numerics (docs/numerics-comparison.md): each case restarts from the
# quick profile's shipped steady state (golden/steady/quick/CASE.ckpt, exported to CSV: the
# positions and velocities of every grain and base disk) under the paper's numerics
# (--numerics paper: k_n = 1e6 mg/d, dt = t_c/50), relaxes until steady by the criterion that made
# the quick states (kinetic energy and mean speed over 3 windows of 50 time units within 3 % and
# without drift, at most 1500; the quick profile's short re-check windows, 3 of 20 at 5 %, passed
# a layer still accelerating by 1 % per 10 time units after the change of numerics), then
# averages exactly as the quick reproduction does (same time, w, time blocks). Resumable: a case whose avg/cg.acc exists is
# skipped. The shipped results are golden/paper-numerics/CASE.acc (copied from OUT/CASE/avg) with
# an entry in golden/paper-numerics/manifest.toml (case, file, blake3 of the file, relaxation
# time, steady, wall seconds, command): the CLI checks each file against it.
# Usage: scripts/paper-numerics.sh GRAINS_BINARY OUT_DIR [CASE ...]
#   CASE: incline-14.5 incline-17.5 intruder-19.5 silo-20 (the default: all four)
set -euo pipefail
bin=$1
out=$2
shift 2
cases=("$@")
if [ ${#cases[@]} -eq 0 ]; then cases=(incline-17.5 silo-20 intruder-19.5 incline-14.5); fi
here=$(cd "$(dirname "$0")/.." && pwd)
for case in "${cases[@]}"; do
  kind=${case%-*}
  value=${case##*-}
  case $kind in
    incline) set=(--set "theta=$value"); average=500; width=1 ;;
    intruder) set=(--set "theta=$value"); average=500; width=1 ;;
    silo) set=(--set "orifice=$value"); average=250; width=2 ;;
    *) echo "unknown case $case" >&2; exit 2 ;;
  esac
  # The quick profile averages its slow incline layers (below 15 deg) 2000 time units.
  if [ "$case" = incline-14.5 ]; then average=2000; fi
  dir="$out/$case"
  if [ -f "$dir/avg/cg.acc" ]; then echo "$case: finished before"; continue; fi
  mkdir -p "$dir"
  if [ ! -f "$dir/settle/steady" ]; then
    "$bin" export "$here/golden/steady/quick/$case.ckpt" --out "$dir/start.csv"
    echo "$case: relaxing under the paper numerics"
    status=0
    "$bin" run --threads 1 --numerics paper --scene "$kind" "${set[@]}" --init "$dir/start.csv" \
      --until-steady --steady-window 50 --steady-windows 3 --steady-tolerance 0.03 \
      --time 1500 --series-every 1 --out "$dir/settle" || status=$?
    # exit 1 without a fault: not steady by t = 1500 (averaged anyway, marked so); a fault stops.
    if [ $status -eq 0 ]; then echo yes > "$dir/settle/steady"
    elif [ $status -eq 1 ] && ! grep -q '"status": "fault"' "$dir/settle/manifest.json"; then echo no > "$dir/settle/steady"
    else exit $status; fi
  fi
  echo "$case: averaging $average time units, w = $width d"
  "$bin" resume --threads 1 "$dir/settle/state.ckpt" --average "$average" --time-blocks 10 \
    --cg-width "$width" --out "$dir/avg"
done
