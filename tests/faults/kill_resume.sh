#!/bin/sh
# kill_resume.sh ICEDEM TRIALS DIR: a small calibration (lattice, with its sensitivity), a
# small sweep, an inversion of three pairs and a validation of an ensemble fit (both with
# --journal), each run once uninterrupted, then TRIALS times SIGKILLed at a random moment (0 to
# 0.3 s after a random number of rows is written) and run again with the same command until it
# ends. Each resumed journal / table is compared with the uninterrupted one
# (tests/faults/table_text.sh, cmp: every cell but the wall times) and so is the calibration's
# result (/result/result_toml); invert's and validate's printed JSON (wall times removed) and
# invert's CSV are compared likewise.
# One line per trial, then a summary; exit status 1 if any differs.
# Run it at low priority:  nice -n 19 tests/faults/kill_resume.sh build/icedem 10 /tmp/kr
set -u
icedem=$(realpath "$1")
trials=$2
dir=$3
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$dir"
cd "$dir" || exit 1
cp "$here/small_sweep.toml" s.toml
small="--set compression.diameter_mm=40 --set bending.diameter_mm=24 --set bending.length_mm=300
 --set bending.span_mm=240 --set bending.loading_speed_m_s=0.0125"
calibrate="calibrate --sigma-c 3.1 --sigma-f 1.25 --threads 1 --quiet $small --out"
sweep="sweep s.toml --jobs 1 --quiet --out"
printf 'id,sigma_c_MPa,sigma_f_MPa\na,3.1,1.25\nb,2.8,1.2\nc,3.4,1.3\n' > pairs.csv
invert="invert pairs.csv --table-points 4 --range 0,0.6 --threads 1 --json --quiet $small
 --out fitted.csv --journal"
"$icedem" calibrate --sigma-c 3.1 --sigma-f 1.25 --threads 1 --quiet $small \
  --set imperfections.position_jitter=0.0005 --realizations 2 --max-evaluations 2 \
  --no-sensitivity --out fit.h5 > /dev/null 2>&1
validate="validate fit.h5 --realizations 3 --seeds 2 --dt-fractions 0.7 --json --quiet --journal"
text() {  # the deterministic content of an output
  case $2 in
    runs)  # the printed JSON without wall times, and invert's CSV
      sed -E 's/"wall_s": [^,}]*//g' out.json
      if [ -f fitted.csv ]; then cat fitted.csv; fi ;;
    *)
      "$here/table_text.sh" "$1" "$2"
      if [ "$2" = journal ]; then h5dump -w 0 -d /result/result_toml "$1" | sed 1d; fi ;;
  esac
}
bad=0
for what in calibrate sweep invert validate; do
  case $what in
    calibrate) group=journal column=index ;;
    sweep) group=table column=index ;;
    *) group=runs column=wall_s ;;
  esac
  eval "args=\$$what"
  rm -f ref.h5 fitted.csv
  "$icedem" $args ref.h5 > out.json 2> /dev/null
  n=$(h5ls "ref.h5/$group/$column" | sed -n 's/.*{\([0-9]*\).*/\1/p')
  text ref.h5 $group > ref.txt
  for i in $(seq 1 "$trials"); do
    rm -f run.h5 fitted.csv
    # A random moment: once k of the uninterrupted run's n rows are written (k uniform in
    # [0, n - 1]), plus 0 to 0.3 s.
    k=$(od -An -N2 -tu2 /dev/urandom | awk -v n="$n" '{ printf "%d", n * $1 / 65536 }')
    extra=$(od -An -N2 -tu2 /dev/urandom | awk '{ printf "%.2f", 0.3 * $1 / 65536 }')
    "$icedem" $args run.h5 > /dev/null 2>&1 &
    pid=$!
    while kill -0 $pid 2> /dev/null; do
      have=$(h5ls "run.h5/$group/$column" 2> /dev/null | sed -n 's/.*{\([0-9]*\).*/\1/p')
      [ "${have:-0}" -ge "$k" ] && break
      sleep 0.02
    done
    sleep "$extra"
    killed=no
    kill -KILL $pid 2> /dev/null && killed=yes
    wait $pid 2> /dev/null
    kept=$(h5ls "run.h5/$group/$column" 2> /dev/null | sed -n 's/.*{\([0-9]*\).*/\1/p')
    "$icedem" $args run.h5 > out.json 2> /dev/null
    rc=$?
    same=no
    text run.h5 $group > run.txt 2> /dev/null && cmp -s ref.txt run.txt && same=yes
    [ $same = yes ] || bad=$((bad + 1))
    echo "$what trial $i: SIGKILL ${extra} s after row $k of $n: $killed, rows kept ${kept:-0}, resumed exit $rc, identical: $same"
  done
done
echo "summary: $bad of $((4 * trials)) resumed outputs differ from the uninterrupted ones"
[ "$bad" = 0 ]
