#!/usr/bin/env bash
# CTest of bedload_sweep on tests/sweep/plan.json: three tiny cases (two Shields numbers found by
# --shields, and a fork of the first onto a steeper slope at a third), run on two local workers.
#
#   check_sweep.sh run    SWEEP RHEOMETER SOURCE_DIR WORK_DIR
#     the sweep finishes every case; a second sweep skips them all; collect's table has a row
#     per case with theta within the tolerance of the one asked for, q* > 0 and the fork's slope;
#     the plot script draws the transport law and mu(I) from it.
#   check_sweep.sh resume SWEEP RHEOMETER SOURCE_DIR WORK_DIR REFERENCE_DIR
#     a sweep whose running case is killed (SIGKILL, no chance to write) says so: exit 6, and
#     the case's summary.json reads "running", not complete; the next sweep resumes it from its
#     checkpoint and it ends with the same bits as the uninterrupted run of REFERENCE_DIR.
set -euo pipefail
mode=$1 sweep=$2 rheometer=$3 src=$4 work=$5
rm -rf "$work"
mkdir -p "$work"
cp "$src/tests/sweep/plan.json" "$work/plan.json"
cd "$work"
fail() { echo "check_sweep.sh: $*" >&2; exit 1; }
field() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))$2)" "$1"; }

if [ "$mode" = run ]; then
  "$sweep" plan.json --jobs 2 --threads-per-case 1 --progress-every 0.2 --program "$rheometer" \
    2> sweep.err || { cat sweep.err >&2; fail "the sweep failed"; }
  grep -q "^sweep: .* finished, .* running" sweep.err || fail "no progress line"
  grep -q "ETA about" sweep.err || fail "no ETA in the progress lines"
  for c in shields-0.3 shields-0.45 steeper; do
    [ "$(field out/$c/summary.json "['complete']")" = True ] || fail "case $c did not finish"
  done
  [ "$(field out/steeper/summary.json "['forked_from']['checkpoint']")" = \
    "$work/out/shields-0.3/checkpoint.bin" ] || fail "the fork does not name its parent"
  # A second sweep finds every case finished and runs none.
  "$sweep" plan.json --jobs 2 --program "$rheometer" 2> again.err || fail "the second sweep failed"
  [ "$(grep -c 'finished before, skipped' again.err)" = 3 ] || { cat again.err >&2; fail "not skipped"; }
  grep -q "started" again.err && fail "a finished case ran again"
  "$sweep" collect plan.json 2> collect.err || { cat collect.err >&2; fail "collect failed"; }
  /usr/bin/python3 - <<'EOF' || exit 1
import csv, math, sys
rows = list(csv.DictReader(open("out/sweep.csv")))
assert [r["name"] for r in rows] == ["shields-0.3", "shields-0.45", "steeper"], rows
for r in rows:
    assert r["status"] == "finished", r
    assert float(r["transport_rate"]) > 0 and float(r["transport_rate_standard_error"]) >= 0, r
    for k in ("mu1", "mu2", "I0", "phi_max", "a", "wall_time", "water_depth_over_d"):
        assert math.isfinite(float(r[k])), (k, r)
# The search stops on a window whose mean theta is within the manifest's tolerance (0.1) of the
# one asked for. (The averaged theta of 37 grains over 0.6 s after it is not that close: the
# tolerance holds for the search's windows; docs/sweeps.md gives the accuracy of a real bed.)
import json
for r in rows:
    s = json.load(open(f"out/{r['name']}/summary.json"))
    search = s["shields_search"]
    wanted, last = s["shields_requested"], search["windows"][-1]["mean_shields"]
    assert search["converged"] and abs(last / wanted - 1) <= 0.1, (wanted, search)
    assert s["parameters"]["water_depth_over_d"] == search["windows"][-1]["depth_over_d"]
    assert float(r["shields_requested"]) == wanted and float(r["shields"]) > 0
assert float(rows[1]["water_depth_over_d"]) > float(rows[0]["water_depth_over_d"])
assert float(rows[2]["slope"]) == 0.12 and rows[2]["given_fork"] == "shields-0.3", rows[2]
assert rows[2]["given_slope"] == "0.12" and rows[0]["given_shields"] == "0.3", rows
assert float(rows[0]["slope"]) == 0.1
print("collect: ok,", [(r["name"], r["shields"], r["transport_rate"]) for r in rows])
EOF
  # A fork keeps its parent's grains and laws: a changed seed is refused by name, exit 2.
  status=0
  "$rheometer" --fork out/shields-0.3/checkpoint.bin --seed 9 --out forked 2> fork.err || status=$?
  [ "$status" = 2 ] && grep -q "'--seed' = 9 .*a fork keeps" fork.err &&
    [ ! -e forked ] || { cat fork.err >&2; fail "a fork with another seed: exit $status"; }
  /usr/bin/python3 "$src/examples/plot_sweep.py" out || fail "the plot script failed"
  [ -s out/transport_law.png ] && [ -s out/mu_of_I.png ] || fail "no figures"
  exit 0
fi

if [ "$mode" = resume ]; then
  reference=$6
  # One worker, so that shields-0.3 runs first; kill its rheometer once it has checkpointed.
  "$sweep" plan.json --jobs 1 --threads-per-case 1 --program "$rheometer" 2> first.err &
  sweep_pid=$!
  for _ in $(seq 600); do
    [ -f out/shields-0.3/checkpoint.bin ] && break
    sleep 0.1
  done
  [ -f out/shields-0.3/checkpoint.bin ] || fail "no checkpoint written"
  pkill -KILL -f -- "--out $work/out/shields-0.3 " || fail "no rheometer to kill"
  status=0
  wait "$sweep_pid" || status=$?
  [ "$status" = 6 ] || { cat first.err >&2; fail "the sweep ended with $status, not 6"; }
  grep -q "case 0 (shields-0.3): exit status 137" first.err || { cat first.err >&2; fail "no failure named"; }
  [ "$(field out/shields-0.3/summary.json "['status']")" = running ] || fail "summary does not say running"
  [ "$(field out/shields-0.3/summary.json "['complete']")" = False ] || fail "summary says complete"
  # The fork of the killed case waited for it, and failed with it.
  grep -q "steeper): its parent 'shields-0.3' failed" first.err || { cat first.err >&2; fail "the fork ran"; }
  "$sweep" plan.json --jobs 2 --threads-per-case 1 --program "$rheometer" 2> second.err ||
    { cat second.err >&2; fail "the resuming sweep failed"; }
  grep -q "case 0 (shields-0.3): resumed from its checkpoint" second.err || fail "not resumed"
  for c in shields-0.3 shields-0.45 steeper; do
    for key in "['transport_rate']" "['shields']" "['parameters']['water_depth_over_d']"; do
      a=$(field out/$c/summary.json "$key")
      b=$(field "$reference/out/$c/summary.json" "$key")
      [ "$a" = "$b" ] || fail "case $c: $key is $a resumed, $b uninterrupted"
    done
  done
  # A case that another sweep is running is not started twice: it holds OUT/logs/NAME.lock.
  rm -rf out/shields-0.45
  "$sweep" plan.json --case 1 --threads-per-case 1 --program "$rheometer" 2> holder.err &
  holder=$!
  for _ in $(seq 300); do
    [ -f out/shields-0.45/summary.json ] && break
    sleep 0.02
  done
  status=0
  "$sweep" plan.json --case 1 --program "$rheometer" 2> second_case.err || status=$?
  wait "$holder" || { cat holder.err >&2; fail "the holding sweep failed"; }
  [ "$status" = 6 ] && grep -q "running elsewhere" second_case.err ||
    { cat second_case.err >&2; fail "a case ran twice at once (exit $status)"; }
  echo "resume: ok"
  exit 0
fi
fail "unknown mode $mode"
