#!/usr/bin/env bash
# Submit a sharded grains ensemble to SLURM: one shard per array task, then a merge job that
# runs only if every shard succeeded (--dependency=afterok). Prints "ARRAY_JOB MERGE_JOB".
#
#   examples/slurm/submit-ensemble.sh GRAINS_BIN OUTDIR SHARDS ENSEMBLE_ARGS...
#   e.g. examples/slurm/submit-ensemble.sh target/release/grains runs/silo 8 \
#            --scene silo --replicas 200 --settle 100 --average 200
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
if [ $# -lt 4 ]; then
    echo "usage: $0 GRAINS_BIN OUTDIR SHARDS ENSEMBLE_ARGS..." >&2
    exit 2
fi
grains=$(realpath "$1"); out=$(realpath -m "$2"); shards=$3; shift 3
mkdir -p "$out"
args=$(printf ' %q' "$@")
array=$(sbatch --parsable --array="1-$shards" -o "$out/shard-%a.log" --signal=B:TERM@120 \
    --wrap "exec $grains --threads \${SLURM_CPUS_PER_TASK:-1} ensemble$args --shard \$SLURM_ARRAY_TASK_ID/$shards --out $out")
parts=""
for i in $(seq 1 "$shards"); do parts="$parts $out/part-$i-of-$shards.acc"; done
merge=$(sbatch --parsable --dependency="afterok:$array" -o "$out/merge.log" \
    --wrap "$grains merge$parts --out $out/merged.acc")
echo "$array $merge"
