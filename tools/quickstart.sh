#!/usr/bin/env bash
# The main job: install what is missing, build, then run bagnold's default case.
# (Until the study runner lands, the default case is the head-on collision table of `bagnold collide`.)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
bagnold_install_packages
bagnold_build >&2
"$BAGNOLD_BUILD_DIR/tools/bagnold" collide "$@"
