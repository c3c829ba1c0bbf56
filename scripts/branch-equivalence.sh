#!/usr/bin/env bash
# Branched against prepared replicas (docs/history.md, "Branched replicas"): for a case, two
# ensembles under the quick profile's numerics (--numerics fast), the same averaging, 8 replicas
# each (REPLICAS to change it):
#   prepared: each replica from its own loose preparation, settling as the paper profile's
#             replicas do (silo: a fixed 300; incline: at least 300, then until steady by 3
#             windows of 50 within 3 %, at most 2500);
#   branched: every replica from the case's shipped quick steady state (its mother,
#             golden/steady/quick/CASE.ckpt) with kicked velocities, run BRANCH before averaging;
# then `grains study equivalence` on the two. With START=flowing (incline or intruder, SPEED=U
# required: the case's speed from docs/history.md, "Flowing starts") the first ensemble is instead
#   flowing: every replica from its own preparation given the Bagnold profile of surface speed
#            U (--set start_speed=U), settling at least 300 and then until steady, at most 1000
#            (the paper profile's flowing starts);
# and the comparison is flowing against prepared. With REFERENCE=V (and REFERENCE_ERROR=E;
# incline and intruder only) the prepared replicas are steady only once their mean speed also
# agrees with V (--steady-reference; e.g. the quick manifest's bracket speed and error, one
# seed's run from above), into OUT/CASE-prepared-ref: the test that showed one reference per
# case selects replicas instead of certifying them (docs/history.md, "One reference per case is not enough"). The comparison goes to
# OUT/CASE-FIRST-vs-PREPARED (FIRST: branched or flowing; PREPARED: prepared or prepared-ref).
# With BASE_SEED=S (incline and intruder) every prepared replica stands on seed S's bumpy base
# (--set base_seed=S; the shipped quick states are seed 1's, so S=1 puts them on the branched
# replicas' base), into OUT/CASE-prepared-baseS: the test that made the paper profile's layers
# branch (docs/history.md, "One base per case").
# Resumable (rerun the same command); each ensemble
# runs its replicas on THREADS threads (default 1: the two ensembles run one after the other).
# Usage: scripts/branch-equivalence.sh GRAINS_BINARY OUT_DIR CASE
#   CASE: silo-10 (branch 50, average 100, w = 2 d) | incline-13.5 | incline-14.5 (branch 120,
#   average 200, w = 1 d) | intruder-18 (branch 120, average 200)
set -euo pipefail
bin=$1
out=$2
case=$3
replicas=${REPLICAS:-8}
threads=${THREADS:-1}
here=$(cd "$(dirname "$0")/.." && pwd)
kind=${case%-*}
value=${case##*-}
case $kind in
  silo)
    set=(--set "orifice=$value"); branch=50; average=100; width=2
    settle=(--settle 300) ;;
  incline|intruder)
    set=(--set "theta=$value"); branch=120; average=200; width=1
    settle=(--settle 300 --until-steady 2500 --steady-window 50 --steady-windows 3 --steady-tolerance 0.03) ;;
  *) echo "unknown case $case" >&2; exit 2 ;;
esac
common=(--numerics fast --scene "$kind" "${set[@]}" --replicas "$replicas" --average "$average"
  --cg-width "$width" --threads "$threads")
prepared=prepared
if [ -n "${BASE_SEED:-}" ]; then
  settle+=(--set "base_seed=$BASE_SEED")
  prepared=prepared-base$BASE_SEED
fi
if [ -n "${REFERENCE:-}" ]; then
  settle+=(--steady-reference "$REFERENCE" --steady-reference-error "${REFERENCE_ERROR:-0}")
  prepared=$prepared-ref
fi
if [ "${START:-branched}" = flowing ]; then
  first=flowing
  "$bin" ensemble "${common[@]}" --set "start_speed=${SPEED:?SPEED=U is needed with START=flowing}" \
    --settle 300 --until-steady 1000 --steady-window 50 --steady-windows 3 --steady-tolerance 0.03 \
    --out "$out/$case-flowing"
else
  first=branched
  "$bin" ensemble "${common[@]}" --start-from "$here/golden/steady/quick/$case.ckpt" \
    --branch-time "$branch" --out "$out/$case-branched"
fi
"$bin" ensemble "${common[@]}" "${settle[@]}" --out "$out/$case-$prepared"
"$bin" study equivalence --a "$out/$case-$first/part-1-of-1.acc" \
  --b "$out/$case-$prepared/part-1-of-1.acc" --out "$out/$case-$first-vs-$prepared"
