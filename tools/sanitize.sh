#!/usr/bin/env bash
# The unit tests again in a checking build: AddressSanitizer, UndefinedBehaviorSanitizer (every report
# fatal) and -D_GLIBCXX_ASSERTIONS (CMake option BAGNOLD_SANITIZE). Build folder: build-sanitize
# (BAGNOLD_SANITIZE_DIR). Extra arguments go to ctest. Exits non-zero on any report or failure.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
bagnold_install_packages
dir=${BAGNOLD_SANITIZE_DIR:-$BAGNOLD_ROOT/build-sanitize}
generator=()
if [[ ! -f $dir/CMakeCache.txt ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
# -O1 -g1 (line tables): the reports keep their file:line stacks, and the build takes about half the
# time of -O2 -g (87 -> 44 s for the hard engine's largest file), which is most of this stage. Without
# NDEBUG: the debug builds' assert()s (no overlap at a collision, every particle in one cell, symmetric
# neighbour lists, ...) are checked here too, in every test.
cmake -S "$BAGNOLD_ROOT" -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DBAGNOLD_SANITIZE=ON \
  -DBAGNOLD_WARNINGS_AS_ERRORS="${BAGNOLD_WARNINGS_AS_ERRORS:-OFF}" >/dev/null
cmake --build "$dir" --parallel "$(nproc)"
# halt_on_error: the first report fails the test that caused it; leaks are reports too.
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
ctest --test-dir "$dir" -L unit --output-on-failure --parallel "$(nproc)" "$@"
