#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang (ASan + UBSan) and runs each for
# BAGNOLD_FUZZ_SECONDS (default 30) from its seed corpus in tests/fuzz/corpus/<target>. A crash, a
# sanitizer report, a leak or an input slower than 10 s fails. Longer runs: BAGNOLD_FUZZ_SECONDS=3600
# bash tools/fuzz.sh, or run build-fuzz/tests/fuzz/fuzz_<target> yourself with libFuzzer's options
# (new inputs worth keeping go to a scratch corpus folder, not into the tree).
set -euo pipefail
export BAGNOLD_WITH_CLANG=ON
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
bagnold_install_packages
dir=${BAGNOLD_FUZZ_DIR:-$BAGNOLD_ROOT/build-fuzz}
seconds=${BAGNOLD_FUZZ_SECONDS:-30}
generator=()
if [[ ! -f $dir/CMakeCache.txt ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
CXX=clang++ cmake -S "$BAGNOLD_ROOT" -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DBAGNOLD_FUZZ=ON -DBAGNOLD_BUILD_TESTS=OFF >/dev/null
cmake --build "$dir" --parallel "$(nproc)" --target fuzz_case_file fuzz_checkpoint
for target in case_file checkpoint; do
  work=$(mktemp -d)
  mkdir "$work/corpus"
  cp "$BAGNOLD_ROOT/tests/fuzz/corpus/$target/"* "$work/corpus/"
  echo "fuzz_$target: $seconds s" >&2
  status=0
  (cd "$work" && "$dir/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
     -print_final_stats=1 "$work/corpus" > "$work/log" 2>&1) || status=$?
  grep -E "^(stat::number_of_executed_units|stat::average_exec_per_sec|==[0-9]+==ERROR|SUMMARY)" "$work/log" >&2 || true
  # A finding makes libFuzzer exit non-zero and leave crash-*, leak-*, timeout-* or oom-* files.
  if [[ $status -ne 0 ]]; then
    echo "fuzz_$target failed (status $status); the log and the failing input are in $work" >&2
    tail -40 "$work/log" >&2
    exit 1
  fi
  rm -rf "$work"
done
