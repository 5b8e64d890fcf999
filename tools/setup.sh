# Shared by tools/quickstart.sh and tools/test.sh (sourced, not run): installs what bagnold needs from
# Debian's packages when it is missing, then configures and builds in $BAGNOLD_BUILD_DIR (default build/).
# A second call rebuilds incrementally.

BAGNOLD_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BAGNOLD_BUILD_DIR=${BAGNOLD_BUILD_DIR:-$BAGNOLD_ROOT/build}
BAGNOLD_PACKAGES=(g++ make cmake libeigen3-dev libboost-dev libboost-program-options-dev libfmt-dev catch2)
# Optional: studies over MPI ranks (BAGNOLD_WITH_MPI=ON; CI turns it on).
if [[ ${BAGNOLD_WITH_MPI:-OFF} == ON ]]; then BAGNOLD_PACKAGES+=(libopenmpi-dev openmpi-bin); fi
# Optional: the regime-map figures (Debian's /usr/bin/python3 with matplotlib).
if [[ ${BAGNOLD_WITH_FIGURES:-OFF} == ON ]]; then BAGNOLD_PACKAGES+=(python3-matplotlib); fi
# Optional: clang for the libFuzzer targets (tools/fuzz.sh).
if [[ ${BAGNOLD_WITH_CLANG:-OFF} == ON ]]; then BAGNOLD_PACKAGES+=(clang); fi

bagnold_missing_packages() {
  local p
  for p in "${BAGNOLD_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
  done
}

bagnold_install_packages() {
  local missing
  missing=$(bagnold_missing_packages)
  [[ -z $missing ]] && return 0
  echo "bagnold: installing Debian packages: $(echo $missing)" >&2
  local sudo=()
  if [[ $(id -u) -ne 0 ]]; then
    if command -v sudo >/dev/null; then sudo=(sudo); else
      echo "bagnold: these packages are missing and this user cannot install them: $(echo $missing)" >&2
      echo "bagnold: run as root, or install them, then call this script again" >&2
      return 1
    fi
  fi
  "${sudo[@]}" apt-get update -qq &&
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends $missing >&2
}

bagnold_build() {
  local generator=()
  # Keep the generator of an existing build folder; on a fresh one prefer Ninja when it is there.
  if [[ ! -f $BAGNOLD_BUILD_DIR/CMakeCache.txt ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
  cmake -S "$BAGNOLD_ROOT" -B "$BAGNOLD_BUILD_DIR" "${generator[@]}" \
    -DBAGNOLD_WARNINGS_AS_ERRORS="${BAGNOLD_WARNINGS_AS_ERRORS:-OFF}" -DBAGNOLD_WITH_MPI="${BAGNOLD_WITH_MPI:-OFF}" >/dev/null &&
    cmake --build "$BAGNOLD_BUILD_DIR" --parallel "$(nproc)"
}
