#!/usr/bin/env bash
# One-command set-up on a fresh Debian 12 machine.
#   tools/setup.sh render   install deps, build, render the default scene to out/default.png
#   tools/setup.sh test     install deps, build, run every test (this is what .ci/run calls)
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-render}
bash tools/install-deps.sh
cmake --preset release
cmake --build --preset release
case "$mode" in
  render)
    mkdir -p out
    ./build/release/bin/lmm render scenes/default.json -o out/default.png
    echo "wrote out/default.png"
    ;;
  test)
    ctest --preset release
    ;;
  *) echo "usage: tools/setup.sh [render|test]" >&2; exit 2 ;;
esac
