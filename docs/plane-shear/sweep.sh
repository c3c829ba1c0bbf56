#!/usr/bin/env bash
# The plane-shear sweep of docs/plane-shear.md: one run per wall speed V under the fast numerics
# (k_n = 1e6, dt = t_c/10), P = 100 m g/d, the default 400 grains in a 20 d period; each run
# settles a strain of 3 and averages a strain of 8 (nominal gap 19 d), sampling every 0.005 of
# strain, 1 d coarse-graining bins in y, 10 time blocks. Then the bulk (4 d clear of each wall)
# of each run is averaged by analyse.py into plane-shear.csv.
#   usage: docs/plane-shear/sweep.sh BINARY OUTDIR
set -euo pipefail
bin=${1:?binary}; out=${2:?out dir}
gap=19
mkdir -p "$out"
for v in 0.168 0.5 1.68 5 16.8 50; do
  dir="$out/v$v"
  if [ -f "$dir/fields/fields.csv" ]; then continue; fi   # resumable: finished speeds are kept
  strain_time=$(python3 -c "print($gap/$v)")
  settle=$(python3 -c "print(3*$strain_time)")
  average=$(python3 -c "print(8*$strain_time)")
  every=$(python3 -c "print(0.005*$strain_time)")
  rm -rf "$dir"
  nice -n 10 "$bin" run --scene plane-shear --numerics fast --set shear_speed=$v \
    --settle "$settle" --average "$average" --sample-every "$every" --cg-width 1 \
    --time-blocks 10 --threads 1 --out "$dir" > "$dir.log" 2>&1
  "$bin" fields "$dir/cg.acc" --out "$dir/fields" > /dev/null
done
