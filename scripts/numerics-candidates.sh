#!/usr/bin/env bash
# Candidate numerics for the quick profile against the paper's (docs/numerics-comparison.md):
# each candidate restarts from the quick steady state of CASE (exported by
# scripts/paper-numerics.sh as OUT/CASE/start.csv), relaxes until steady (3 windows of 50, 3 %,
# at most 1500), averages as the quick run does, and is compared with the shipped
# paper-numerics accumulator.
# Usage: scripts/numerics-candidates.sh GRAINS_BINARY PAPER_OUT CASE KN DT_OVER_TC [GAMMA_T]
#   e.g. scripts/numerics-candidates.sh target/release/grains runs/paper incline-17.5 1e6 0.1
set -euo pipefail
bin=$1; paper=$2; case=$3; kn=$4; dtc=$5; gamma=${6:-100}
kind=${case%-*}; value=${case##*-}
case $kind in
  incline|intruder) set=(--set "theta=$value"); average=500; width=1 ;;
  silo) set=(--set "orifice=$value"); average=250; width=2 ;;
  *) echo "unknown case $case" >&2; exit 2 ;;
esac
if [ "$case" = incline-14.5 ]; then average=2000; fi
here=$(cd "$(dirname "$0")/.." && pwd)
dir="$paper/candidates/$case-kn$kn-dt$dtc-g$gamma"
"$bin" run --threads 1 --numerics paper --scene "$kind" "${set[@]}" --set "kn=$kn" \
  --set "dt_over_tc=$dtc" --set "gamma_t=$gamma" --init "$paper/$case/start.csv" --until-steady \
  --steady-window 50 --steady-windows 3 --steady-tolerance 0.03 --time 1500 --out "$dir/settle"
"$bin" resume --threads 1 "$dir/settle/state.ckpt" --average "$average" --time-blocks 10 \
  --cg-width "$width" --out "$dir/avg"
"$bin" study numerics-compare --case "$case" --quick "$dir/avg/cg.acc" \
  --paper "$here/golden/paper-numerics/$case.acc"
