#!/bin/sh
# kill_resume.sh ICEDEM TRIALS DIR: a small calibration (lattice, with its sensitivity) and a
# small sweep, each run once uninterrupted, then TRIALS times SIGKILLed at a random moment
# (uniform over the uninterrupted run's wall time) and run again with the same command until it ends. Each resumed
# journal / table is compared with the uninterrupted one (tests/faults/table_text.sh, cmp: every
# cell but the wall times) and so is the calibration's result (/result/result_toml).
# One line per trial, then a summary; exit status 1 if any differs.
# Run it at low priority:  nice -n 19 tests/faults/kill_resume.sh build/icedem 10 /tmp/kr
set -u
icedem=$(realpath "$1")
trials=$2
dir=$3
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$dir"
cd "$dir" || exit 1
cat > s.toml <<'TOML'
[sweep]
name = "kill-resume"
scenes = ["compression", "bending"]
[base.compression]
compression = { diameter_mm = 40.0 }
[base.bending]
bending = { diameter_mm = 30.0, length_mm = 250.0, span_mm = 200.0 }
[axes]
"material.mu_b" = [0.0, 0.1, 0.2]
"material.sigma_n_MPa" = [0.5, 1.0]
TOML
small="--set compression.diameter_mm=40 --set bending.diameter_mm=24 --set bending.length_mm=300
 --set bending.span_mm=240 --set bending.loading_speed_m_s=0.0125"
calibrate="calibrate --sigma-c 3.1 --sigma-f 1.25 --threads 1 --quiet $small --out"
sweep="sweep s.toml --jobs 1 --quiet --out"
text() {  # the deterministic content of an output
  "$here/table_text.sh" "$1" "$2"
  if [ "$2" = journal ]; then h5dump -w 0 -d /result/result_toml "$1" | sed 1d; fi
}
bad=0
for what in calibrate sweep; do
  group=journal
  [ $what = sweep ] && group=table
  eval "args=\$$what"
  rm -f ref.h5
  t0=$(date +%s.%N)
  "$icedem" $args ref.h5 > /dev/null 2>&1
  wall=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
  text ref.h5 $group > ref.txt
  for i in $(seq 1 "$trials"); do
    rm -f run.h5
    delay=$(awk -v s="$i$$" -v w="$wall" 'BEGIN { srand(s); printf "%.2f", w * rand() }')
    "$icedem" $args run.h5 > /dev/null 2>&1 &
    pid=$!
    sleep "$delay"
    killed=no
    kill -KILL $pid 2> /dev/null && killed=yes
    wait $pid 2> /dev/null
    kept=$(h5ls "run.h5/$group/index" 2> /dev/null | sed -n 's/.*{\([0-9]*\).*/\1/p')
    "$icedem" $args run.h5 > /dev/null 2>&1
    rc=$?
    same=no
    text run.h5 $group > run.txt 2> /dev/null && cmp -s ref.txt run.txt && same=yes
    [ $same = yes ] || bad=$((bad + 1))
    echo "$what trial $i: SIGKILL at ${delay} s of ${wall} s: $killed, rows kept ${kept:-0}, resumed exit $rc, identical: $same"
  done
done
echo "summary: $bad of $((2 * trials)) resumed outputs differ from the uninterrupted ones"
[ "$bad" = 0 ]
