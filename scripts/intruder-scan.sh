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
  echo "h = $h: settling and averaging"
  "$(dirname "$0")/intruder-run.sh" "$bin" soft "$dir" --set theta=19.5 --set "intruder_height=$h"
done
