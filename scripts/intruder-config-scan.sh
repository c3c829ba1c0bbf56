#!/usr/bin/env bash
# The intruder configuration scan (docs/intruder-placement.md, "The intruder's configuration"):
# one run per line of QUEUE (scripts/intruder-run.sh: from its own preparation, settled by the
# shipped criterion, then 500 time units averaged), with the quick numerics (--numerics fast:
# k_n 1e6, t_c/10, the quick profile's). One thread.
#
# QUEUE: one run per line, "NAME SEED KEY=VALUE ..." (the --set settings besides theta, seed
# and the quick numerics; a line may set theta itself); '#' starts a comment. The queue file is
# read again before every run, so lines can be added while the scan runs. Resumable: a run
# whose DIR/NAME/sSEED/avg/cg.acc exists is skipped; analyse with
#   grains study intruder-config --scan DIR --plain 19.5=PLAIN.acc --out docs/intruder-placement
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
  echo "$(date -u +%H:%M:%S) $name seed $seed: settling and averaging ($rest)"
  "$(dirname "$0")/intruder-run.sh" "$bin" fast "$dir" "${sets[@]}"
done
