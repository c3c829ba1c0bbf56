#!/usr/bin/env bash
# The flowing-start speeds of the paper's layer cases (docs/history.md, "Flowing starts"): for every incline and intruder case, the surface speed fitted to the case's
# shipped quick steady state, a run of the case under the fast numerics started flowing at 1.1
# times that speed for 600 time units (series every time unit in OUT/CASE/series.csv), and the
# speed fitted to its end state. Prints `CASE start_speed U steady_at T ...` per case (T: when the
# paper profile's steady criterion, minimum settle 300, would have let it average: steady-at.py
# on its series). Resumable: a case whose end state is there is not run again.
# Usage: scripts/start-speeds.sh GRAINS_BINARY OUT_DIR [CASE ...]
set -euo pipefail
bin=$1
out=$2
shift 2
here=$(cd "$(dirname "$0")/.." && pwd)
cases=("$@")
if [ ${#cases[@]} -eq 0 ]; then
  cases=(incline-13.5 incline-14.5 incline-15.5 incline-16.5 incline-17.5 incline-18.5
    incline-19.5 intruder-18 intruder-19 intruder-19.5)
fi
mkdir -p "$out"
for case in "${cases[@]}"; do
  kind=${case%-*}
  theta=${case##*-}
  fitted() { "$bin" study start-speed "$1" | awk '{print $NF}'; }
  if [ ! -f "$out/$case/done" ]; then
    shipped=$(fitted "$here/golden/steady/quick/$case.ckpt")
    start=$(awk -v u="$shipped" 'BEGIN { printf "%.2f", 1.1 * u }')
    rm -rf "${out:?}/$case"
    "$bin" run --numerics fast --scene "$kind" --set "theta=$theta" --set "start_speed=$start" \
      --time 600 --series-every 1 --threads 1 --out "$out/$case" >"$out/$case.log" 2>&1
    touch "$out/$case/done"
  fi
  echo "$case start_speed $(fitted "$out/$case/state.ckpt") \
    $(python3 "$here/scripts/steady-at.py" "$out/$case/series.csv" 300)"
done
