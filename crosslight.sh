#!/usr/bin/env bash
# crosslight set-up and entry point. The README's two commands:
#   ./crosslight.sh suite   install missing Debian packages, build, run the canonical suite
#   ./crosslight.sh test    install missing Debian packages, build, run every test (ctest)
# Also: ./crosslight.sh build | deps, and ./crosslight.sh run ARGS... (the built CLI).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
preset="${CROSSLIGHT_PRESET:-release}"
build="$here/build/$preset"

# Debian 12 packages the build and the tests need (README: dependency table).
packages=(
  cmake ninja-build g++ pkg-config
  libembree-dev libopenimageio-dev openimageio-tools libtbb-dev
  libtomlplusplus-dev libtinyobjloader-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libeigen3-dev libsqlite3-dev libgtest-dev libbenchmark-dev
  povray blender bubblewrap
  libosmesa6-dev
)

missing_packages() {
  local p
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
  done
}

deps() {
  local missing
  missing="$(missing_packages | tr '\n' ' ')"
  missing="${missing% }"
  [ -z "$missing" ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "crosslight: missing Debian packages. Install them with:" >&2
    echo "  sudo apt-get update && sudo apt-get install -y --no-install-recommends $missing" >&2
    exit 2
  fi
  echo "crosslight: installing $missing" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q >&2
  # shellcheck disable=SC2086
  apt-get install -y -q --no-install-recommends $missing >&2
}

build() {
  deps
  cmake --preset "$preset" -S "$here" >/dev/null
  cmake --build --preset "$preset" -j "$(nproc)"
}

cmd="${1:-}"
[ $# -gt 0 ] && shift
case "$cmd" in
  deps) deps ;;
  build) build ;;
  suite)
    build
    cd "$here"
    set +e
    "$build/reports/crosslight" validate scenes --out report --history history.sqlite "$@"
    rc=$?
    set -e
    echo "crosslight: report at $here/report/index.html (history: $here/history.sqlite)" >&2
    exit $rc
    ;;
  test)
    build
    ctest --preset "$preset" -j "$(nproc)" "$@"
    ;;
  run)
    exec "$build/reports/crosslight" "$@"
    ;;
  *)
    echo "usage: ./crosslight.sh suite | test | build | deps | run ARGS..." >&2
    exit 2
    ;;
esac
