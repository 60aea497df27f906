#!/bin/sh
# Runs every built libFuzzer target for a fixed time:  fuzz/run_fuzzers.sh BUILD_DIR SECONDS
# Corpora grow in BUILD_DIR/corpus/<target>, seeded from examples/, datasets/ and fuzz/seeds/
# (the calibration HDF5 readers from fuzz/seeds/h5/: small calibration files written by icedem
# calibrate; the run journal's from fuzz/seeds/run_journal_h5/: journals of invert and validate);
# inputs that crash land in BUILD_DIR/artifacts/<target>/. Inputs kept in fuzz/regressions/
# <target>/ (past findings) are replayed first. Exit status 1 if any target found something.
set -u
build=${1:?usage: run_fuzzers.sh BUILD_DIR SECONDS}
seconds=${2:-60}
src=$(cd "$(dirname "$0")/.." && pwd)
fuzz="$src/fuzz"
status=0
summary=""

seed() {  # seed TARGET FILE...: copies existing files into the target's corpus
  target=$1; shift
  for f in "$@"; do [ -f "$f" ] && cp "$f" "$build/corpus/$target/"; done
  [ -d "$fuzz/seeds/$target" ] && cp "$fuzz/seeds/$target"/* "$build/corpus/$target/" 2>/dev/null
  return 0
}

for exe in "$build"/fuzz_*; do
  [ -x "$exe" ] || continue
  name=$(basename "$exe")
  target=${name#fuzz_}
  mkdir -p "$build/corpus/$target" "$build/artifacts/$target"
  case $target in
    scene_toml) seed "$target" "$src"/examples/compression.toml "$src"/examples/bending.toml ;;
    set_override) seed "$target" ;;
    sweep_toml) seed "$target" $(grep -l '^\[sweep\]' "$src"/examples/*.toml 2>/dev/null) ;;
    calibration_toml) seed "$target" $(grep -l '^\[targets\]' "$src"/examples/*.toml 2>/dev/null) ;;
    pairs_csv) seed "$target" "$src"/examples/*.csv "$src"/datasets/*/*.csv ;;
    datasets_toml) seed "$target" "$src"/datasets/*/*.toml ;;
    result_h5 | journal_h5) seed "$target" "$fuzz"/seeds/h5/*.h5 ;;
    run_journal_h5) seed "$target" ;;
  esac
  # A journal or result file is tens of kB: room for the seeds and for growth.
  case $target in *_h5) max_len=131072 ;; *) max_len=16384 ;; esac
  if [ -d "$fuzz/regressions/$target" ] && [ -n "$(ls "$fuzz/regressions/$target")" ]; then
    echo "== $name: replaying fuzz/regressions/$target"
    if ! "$exe" "$fuzz/regressions/$target"/* > "$build/artifacts/$target/regressions.log" 2>&1; then
      echo "   a kept regression input fails again: $build/artifacts/$target/regressions.log"
      status=1
      summary="$summary
$name: a kept input of fuzz/regressions/$target fails again, see $build/artifacts/$target/regressions.log"
    fi
  fi
  echo "== $name: ${seconds} s"
  nice "$exe" "$build/corpus/$target" -max_total_time="$seconds" -timeout=25 -rss_limit_mb=2048 \
    -max_len="$max_len" -dict="$fuzz/icedem.dict" -print_final_stats=1 \
    -artifact_prefix="$build/artifacts/$target/" > "$build/artifacts/$target/fuzz.log" 2>&1
  rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$build/artifacts/$target/fuzz.log")
  cov=$(grep -o 'cov: [0-9]*' "$build/artifacts/$target/fuzz.log" | tail -1)
  if [ $rc -ne 0 ]; then
    status=1
    summary="$summary
$name: FOUND SOMETHING (exit $rc), see $build/artifacts/$target/fuzz.log and the crash-*/timeout-*/oom-* files there"
  else
    summary="$summary
$name: ${seconds} s, ${runs:-?} executions, ${cov:-cov: ?}, no finding"
  fi
done
echo "== summary$summary"
exit $status
