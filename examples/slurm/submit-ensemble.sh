#!/usr/bin/env bash
# Submit a sharded grains ensemble to SLURM: one shard per array task, then a merge job that
# runs only if every shard succeeded (--dependency=afterok). Prints "ARRAY_JOB MERGE_JOB".
#
#   examples/slurm/submit-ensemble.sh [--cpus N] [--time T] [--mem M] [--partition P] \
#       GRAINS_BIN OUTDIR SHARDS ENSEMBLE_ARGS...
#   e.g. examples/slurm/submit-ensemble.sh --cpus 4 --time 12:00:00 --mem 4G \
#            target/release/grains runs/silo 8 --scene silo --replicas 200 --settle 100 --average 200
#
# Each shard task asks for --cpus cores (default 1; grains runs that many threads, which never
# changes a bit), --time (default 24:00:00) and --mem (default 2G; a shard holds one replica
# per thread, each a few MB); the merge job asks for one core and 1G.
#
# Every shard writes OUTDIR/part-I-of-N.acc; the merge writes OUTDIR/merged.acc, byte-identical
# to a one-machine `grains ensemble ... --out DIR` (DIR/part-1-of-1.acc). A shard task that is
# killed or preempted can simply be resubmitted: finished replicas are kept, running ones resume
# from their checkpoints. Two minutes before a task's time limit SLURM sends it SIGTERM
# (--signal=B:TERM@120; `exec` makes grains the batch shell that receives it): grains writes every
# running replica's checkpoint and exits 143, so the resubmitted task loses nothing.
# Shards share OUTDIR safely: each writes only its own replicas, temporaries and
# manifest-I-of-N.json.
set -euo pipefail
cpus=1; time_limit=24:00:00; mem=2G; partition=()
while [ $# -gt 0 ]; do
    case $1 in
        --cpus) cpus=$2; shift 2 ;;
        --time) time_limit=$2; shift 2 ;;
        --mem) mem=$2; shift 2 ;;
        --partition) partition=(--partition "$2"); shift 2 ;;
        *) break ;;
    esac
done
if [ $# -lt 4 ]; then
    echo "usage: $0 [--cpus N] [--time T] [--mem M] [--partition P] GRAINS_BIN OUTDIR SHARDS ENSEMBLE_ARGS..." >&2
    exit 2
fi
grains=$(realpath "$1"); out=$(realpath -m "$2"); shards=$3; shift 3
mkdir -p "$out"
args=$(printf ' %q' "$@")
array=$(sbatch --parsable "${partition[@]}" --array="1-$shards" -c "$cpus" --time "$time_limit" \
    --mem "$mem" -o "$out/shard-%a.log" --signal=B:TERM@120 \
    --wrap "exec $grains ensemble --threads $cpus$args --shard \$SLURM_ARRAY_TASK_ID/$shards --out $out")
parts=""
for i in $(seq 1 "$shards"); do parts="$parts $out/part-$i-of-$shards.acc"; done
merge=$(sbatch --parsable "${partition[@]}" --dependency="afterok:$array" -c 1 --mem 1G \
    --time 01:00:00 -o "$out/merge.log" \
    --wrap "$grains merge$parts --out $out/merged.acc")
echo "$array $merge"
