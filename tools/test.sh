#!/usr/bin/env bash
# The whole test suite: install what is missing, build, run every test under ctest.
# Extra arguments go to ctest (e.g. -L unit, -R collide).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
bagnold_install_packages
bagnold_build
ctest --test-dir "$BAGNOLD_BUILD_DIR" --output-on-failure --parallel "$(nproc)" "$@"
