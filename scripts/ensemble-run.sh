#!/usr/bin/env bash
# Runs `grains reproduce --profile ensemble` in OUT in the background over as many sessions as it
# takes: kill it at any moment (SIGTERM, SIGINT, SIGKILL, a reboot) and run the same command
# again; finished replicas are kept and running ones resume from their last checkpoint
# (docs/reproduce.md, "The ensemble profile"). The bits do not depend on where it was cut.
#
#   scripts/ensemble-run.sh OUT [reproduce options...]
#   nohup scripts/ensemble-run.sh runs/ensemble --replicas incline=20,intruder=8,silo=16 &
#
# - It runs a COPY of the binary (OUT/grains, made on the first call from $GRAINS, default
#   target/release/grains), so rebuilding the checkout never changes a run under way; a later
#   call with a different $GRAINS binary is refused (delete OUT/grains to change it on
#   purpose: parts made by another build may be refused as made with other settings).
# - THREADS (default 1) worker threads, so a core stays free; NICE (default 10).
# - Progress: OUT/ensemble-run.log (every replica finished, every mother, resumptions, the
#   plan and its cost first), with a line per start and end; `tail -f` it.
# - PROFILE (default ensemble): another profile (the resumption check uses tiny).
set -euo pipefail
[ $# -ge 1 ] || { sed -n '2,19p' "$0" >&2; exit 2; }
out=$1
shift
grains=${GRAINS:-target/release/grains}
threads=${THREADS:-1}
profile=${PROFILE:-ensemble}
mkdir -p "$out"
bin="$out/grains"
log="$out/ensemble-run.log"
if [ ! -e "$bin" ]; then
    [ -x "$grains" ] || { echo "ensemble-run: no binary at $grains (cargo build --release -p grains-cli, or set GRAINS)" >&2; exit 2; }
    cp "$grains" "$bin.tmp.$$"
    mv "$bin.tmp.$$" "$bin"
elif [ -n "${GRAINS:-}" ] && ! cmp -s "$GRAINS" "$bin"; then
    echo "ensemble-run: $bin is not $GRAINS: this run was started with another build (delete $bin to switch on purpose)" >&2
    exit 2
fi
stamp() { date -u +%Y-%m-%dT%H:%M:%SZ; }
echo "$(stamp) start: $bin reproduce --profile $profile --out $out --threads $threads $* (pid $$, binary sha256 $(sha256sum "$bin" | cut -c1-16))" >>"$log"
# In the background and waited for, so that a SIGTERM/SIGINT/SIGHUP to this script reaches the
# run (it checkpoints every running replica and exits 128 + the signal); SIGKILL of the script
# leaves the run going: kill its process group (kill -KILL -- -PGID) to stop both at once.
set +e
nice -n "${NICE:-10}" "$bin" reproduce --profile "$profile" --out "$out" --threads "$threads" "$@" >>"$log" 2>&1 &
child=$!
trap 'kill -s TERM "$child" 2>/dev/null' TERM INT HUP
while :; do
    wait "$child"
    rc=$?
    kill -0 "$child" 2>/dev/null || break
done
set -e
case $rc in
    0) echo "$(stamp) end: done (exit 0)" >>"$log" ;;
    130 | 143) echo "$(stamp) end: interrupted (exit $rc): run the same command to resume" >>"$log" ;;
    *) echo "$(stamp) end: FAILED (exit $rc): see above" >>"$log" ;;
esac
exit $rc
