#!/usr/bin/env bash
# The same sharded ensemble on one machine with GNU parallel (one shard per job slot), then the
# merge. Falls back to xargs -P when GNU parallel is not installed.
#
#   examples/parallel/run-ensemble.sh GRAINS_BIN OUTDIR SHARDS JOBS ENSEMBLE_ARGS...
set -euo pipefail
if [ $# -lt 5 ]; then
    echo "usage: $0 GRAINS_BIN OUTDIR SHARDS JOBS ENSEMBLE_ARGS..." >&2
    exit 2
fi
grains=$(realpath "$1"); out=$(realpath -m "$2"); shards=$3; jobs=$4; shift 4
mkdir -p "$out"
if command -v parallel >/dev/null 2>&1; then
    seq 1 "$shards" | parallel -j "$jobs" --halt now,fail=1 \
        "$grains" ensemble --threads 1 "$@" --shard {}/"$shards" --out "$out" ">" "$out/shard-{}.log" "2>&1"
else
    seq 1 "$shards" | xargs -P "$jobs" -I{} sh -c '"$0" ensemble --threads 1 "$@" --shard {}/'"$shards"' --out '"$out"' > '"$out"'/shard-{}.log 2>&1' "$grains" "$@"
fi
parts=()
for i in $(seq 1 "$shards"); do parts+=("$out/part-$i-of-$shards.acc"); done
"$grains" merge "${parts[@]}" --out "$out/merged.acc"
