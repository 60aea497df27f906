#!/bin/sh
# killed_worker_jobs.sh ICEDEM JOBS DIR [work|startup]: JOBS MPI sweeps (3 ranks, 12 runs of tiny
# scenes) under `mpirun --enable-recovery --mca orte_abort_on_non_zero_status 0`, each with rank 2
# SIGKILLed from outside at a random moment: "work", 0 to SPAN s (environment, default 3) after
# the first row is in the table; "startup", 0 to 0.3 s after mpirun started it (in MPI_Init or the ranks' agreement).
# "killed: no" when it had already left. Every job's exit status, wall
# time and table compared (tests/faults/table_text.sh, cmp) with the threaded sweep's. A job
# still running after 120 s counts as a hang (timeout, status 124). One line per job, then a
# summary; exit status 1 if any job did not exit 0 with the threaded table.
# Run it at low priority:  nice -n 19 tests/faults/killed_worker_jobs.sh build/icedem 20 /tmp/kw
set -u
icedem=$(realpath "$1")
jobs=$2
dir=$3
mode=${4:-work}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$dir"
cp "$here/small_sweep.toml" "$dir/s.toml"
"$icedem" sweep "$dir/s.toml" --out "$dir/threads.h5" --jobs 2 --restart --quiet > /dev/null ||
  exit 1
"$here/table_text.sh" "$dir/threads.h5" > "$dir/threads.txt"
root=""
[ "$(id -u)" = 0 ] && root=--allow-run-as-root
export OMPI_MCA_btl_vader_single_copy_mechanism=none
ok=0 bad=0 hung=0
for i in $(seq 1 "$jobs"); do
  out="$dir/job$i.h5"
  rm -f "$out"
  start=$(date +%s.%N)
  timeout 120 mpirun -np 3 --oversubscribe $root --enable-recovery \
    --mca orte_abort_on_non_zero_status 0 "$icedem" sweep "$dir/s.toml" --out "$out" \
    --mpi-heartbeat 0.2 --mpi-timeout 3 > "$dir/job$i.out" 2> "$dir/job$i.err" &
  job=$!
  # Rank 2's process, once mpirun has started it (up to 30 s).
  victim=""
  for t in $(seq 1 600); do
    for p in $(pgrep -f "$icedem sweep $dir/s.toml --out $out"); do
      if tr '\0' '\n' < "/proc/$p/environ" 2>/dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=2'; then
        victim=$p
      fi
    done
    [ -n "$victim" ] && break
    sleep 0.05
  done
  span=0.3
  if [ "$mode" = work ]; then
    span=${SPAN:-3.0}
    for t in $(seq 1 600); do
      h5ls "$out/table/index" 2> /dev/null | grep -q "{[1-9]" && break
      sleep 0.05
    done
  fi
  delay=$(od -An -N2 -tu2 /dev/urandom | awk -v span="$span" '{ printf "%.2f", span * $1 / 65536 }')
  sleep "$delay"
  killed=no
  [ -n "$victim" ] && kill -KILL "$victim" 2> /dev/null && killed=yes
  wait "$job"
  rc=$?
  wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  same=no
  "$here/table_text.sh" "$out" > "$dir/job$i.txt" 2> /dev/null &&
    cmp -s "$dir/threads.txt" "$dir/job$i.txt" && same=yes
  lost=$(sed -n 's/.*ranks lost: \([0-9]*\).*/\1/p' "$dir/job$i.err" | tail -1)
  echo "job $i: rank 2 killed ${delay} s after $([ "$mode" = work ] && echo "the first row" || echo "it started"): $killed, exit $rc, wall ${wall} s, table identical: $same, ranks lost reported: ${lost:-?}"
  if [ "$rc" = 124 ]; then hung=$((hung + 1)); fi
  if [ "$rc" = 0 ] && [ "$same" = yes ]; then ok=$((ok + 1)); else bad=$((bad + 1)); fi
done
echo "summary ($mode): $jobs jobs, $ok exit 0 with the threaded table, $bad not, $hung hung"
[ "$bad" = 0 ]
