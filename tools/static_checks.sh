#!/usr/bin/env bash
# Static checks: clang-format (the checked-in .clang-format) on every tracked C++ file, then
# clang-tidy (the checked-in .clang-tidy, every finding an error) on every translation unit of the
# project, the MPI transport and the fuzz targets included. Installs clang, clang-tidy and clang-format when missing.
# The compile database comes from a configure-only folder, build-tidy (BAGNOLD_TIDY_DIR), made with
# clang so that the flags are clang's own. Exits non-zero on any finding.
# Extra arguments: files to check instead of the whole tree (e.g. the ones a change touched).
set -euo pipefail
BAGNOLD_WITH_CLANG=ON
BAGNOLD_WITH_MPI=ON
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
BAGNOLD_PACKAGES+=(clang-tidy clang-format)
bagnold_install_packages
cd "$BAGNOLD_ROOT"

if (($# > 0)); then files=("$@"); else mapfile -t files < <(git ls-files '*.cpp' '*.hpp'); fi

echo "bagnold: clang-format --dry-run on ${#files[@]} files" >&2
clang-format --dry-run --Werror "${files[@]}"

dir=${BAGNOLD_TIDY_DIR:-$BAGNOLD_ROOT/build-tidy}
generator=()
if [[ ! -f $dir/CMakeCache.txt ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
CC=clang CXX=clang++ cmake -S "$BAGNOLD_ROOT" -B "$dir" "${generator[@]}" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON \
  -DBAGNOLD_WITH_MPI=ON -DBAGNOLD_FUZZ=ON -DBAGNOLD_WARNINGS_AS_ERRORS=ON >/dev/null

# Translation units only (headers are checked through them, see HeaderFilterRegex in .clang-tidy).
units=()
for f in "${files[@]}"; do [[ $f == *.cpp ]] && grep -q "\"file\": \"$BAGNOLD_ROOT/$f\"" "$dir/compile_commands.json" && units+=("$BAGNOLD_ROOT/$f"); done
echo "bagnold: clang-tidy on ${#units[@]} translation units" >&2
((${#units[@]} == 0)) && exit 0
log=$(mktemp)
trap 'rm -f "$log"' EXIT
# run-clang-tidy returns non-zero when any unit has a finding (WarningsAsErrors: '*').
if ! run-clang-tidy -p "$dir" -quiet -j "$(nproc)" "${units[@]}" >"$log" 2>&1; then
  sed "s/\x1b\[[0-9;]*m//g" "$log" | grep -E "(warning|error):" | sort -u >&2 || cat "$log" >&2
  echo "bagnold: clang-tidy found the problems above" >&2
  exit 1
fi
echo "bagnold: static checks passed" >&2
