#!/usr/bin/env bash
# The main job: install what is missing (python3-matplotlib for the figures too), build, then run the
# quick regime map into regime-map-quick/ (about 20 s on 2 cores). Arguments go to
# `bagnold study regime-map` (e.g. `bash tools/quickstart.sh --out my-map`; the full default map is
# `build/tools/bagnold study regime-map`).
set -euo pipefail
export BAGNOLD_WITH_FIGURES=ON
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
bagnold_install_packages
bagnold_build >&2
"$BAGNOLD_BUILD_DIR/tools/bagnold" study regime-map --quick "$@"
