#!/usr/bin/env bash
# One-command set-up of mesogran on Debian bookworm: installs what is missing, builds, and
#   ./setup.sh run    runs the default scene (outputs and plots in out/)
#   ./setup.sh test   runs the whole test suite through ctest (incl. ASan+UBSan engine tests)
set -euo pipefail
cd "$(dirname "$0")"
mode=${1:-run}
shift || true

packages=(cmake make g++ libdeal.ii-dev petsc-dev libeigen3-dev libcli11-dev libhdf5-openmpi-dev libopenmpi-dev openmpi-bin
          libgtest-dev nlohmann-json3-dev gnuplot-nox coreutils)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y --no-install-recommends "${missing[@]}"
fi

jobs=$(nproc)
build() { # dir, extra cmake args...
  local dir=$1
  shift
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$dir" -j "$jobs"
}

case "$mode" in
  run)
    build build
    # A run folder belongs to one run: an earlier out/ is kept and the next free name is used.
    out=out
    n=2
    while [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; do out="out.$n"; n=$((n + 1)); done
    ./build/apps/mesogran run --out "$out" "$@"
    echo "outputs: $out/ (timeseries.csv, snapshots.xdmf, plots/*.png)"
    ;;
  test)
    # The pure-C++ engine is also built and tested under AddressSanitizer + UBSan; its tests
    # run inside the main ctest run so that one summary counts everything.
    build build-sanitize -DMESOGRAN_SANITIZE=ON
    build build -DMESOGRAN_SANITIZED_TESTS_DIR="$PWD/build-sanitize"
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    ctest --test-dir build --output-on-failure -j "$jobs" "$@"
    ;;
  *)
    echo "usage: $0 run|test [extra arguments]" >&2
    exit 2
    ;;
esac
