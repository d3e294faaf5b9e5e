#!/bin/bash
# A decomposed run stopped by SIGINT on 2 ranks and restarted on 3 from its checkpoint writes the
# same profiles.csv, timeseries.csv and fit.csv as the same run uninterrupted on 1 rank; the
# stopped run exits 5, says where its checkpoint is, and marks its outputs incomplete.
# Usage: check_rheometer_restart.sh WORK PROGRAM MPIEXEC [MPIEXEC FLAGS...]
set -u
work=$1
program=$2
shift 2
mpiexec=("$@")
args=(--preset quick --spinup 0.1 --duration 0.2 --max-steady-wait 0)
fail() {
  echo "FAILED: $*" >&2
  exit 1
}
rm -rf "$work"
mkdir -p "$work"
"${mpiexec[@]}" -n 1 "$program" "${args[@]}" --out "$work/reference" >"$work/reference.log" 2>&1 ||
  fail "the reference run exited $?: $(cat "$work/reference.log")"

cut=$work/cut
"${mpiexec[@]}" -n 2 "$program" "${args[@]}" --checkpoint-every 0.02 --out "$cut" \
  >"$work/cut.log" 2>&1 &
launcher=$!
# The first checkpoint on disk, then SIGINT to the ranks themselves (not to mpiexec, which would
# end the job): they agree to stop at the end of the period, checkpoint and exit 5.
for _ in $(seq 600); do
  [ -f "$cut/checkpoint.bin" ] && break
  sleep 0.1
done
[ -f "$cut/checkpoint.bin" ] || fail "no checkpoint after 60 s: $(cat "$work/cut.log")"
name=$(basename "$program" | cut -c1-15)
signalled=0
for pid in $(pgrep -f -- "--out $cut"); do
  if [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ]; then
    kill -INT "$pid" && signalled=$((signalled + 1))
  fi
done
wait "$launcher"
status=$?
[ "$signalled" -ge 1 ] || fail "no rank to signal"
[ "$status" -eq 5 ] || fail "the interrupted run exited $status, not 5: $(cat "$work/cut.log")"
grep -q "holds the run: --restart it to continue" "$work/cut.log" ||
  fail "the interrupted run did not name its checkpoint: $(cat "$work/cut.log")"
grep -q '"complete": false' "$cut/summary.json" || fail "the interrupted outputs are not marked incomplete"
stopped_at=$(grep -o 'at t = [0-9.e-]* s' "$work/cut.log")

"${mpiexec[@]}" -n 3 "$program" --restart "$cut/checkpoint.bin" --out "$cut" >"$work/restart.log" 2>&1 ||
  fail "the restart on 3 ranks exited $?: $(cat "$work/restart.log")"
grep -q "restart: mpirun -np 3" "$cut/command.txt" || fail "command.txt: $(cat "$cut/command.txt")"
for file in profiles.csv timeseries.csv fit.csv; do
  cmp -s "$work/reference/$file" "$cut/$file" ||
    fail "$file differs between the uninterrupted run and the one stopped $stopped_at and restarted"
done
echo "stopped on 2 ranks $stopped_at, restarted on 3: the same profiles.csv, timeseries.csv, fit.csv"
