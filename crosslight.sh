#!/usr/bin/env bash
# crosslight set-up and entry point. The README's two commands:
#   ./crosslight.sh suite   install missing Debian packages, build, run the canonical suite
#   ./crosslight.sh test    install missing Debian packages, build, run every test (ctest), then
#                           the bounded fuzz run and the unit tests under ASan + UBSan
#                           (CI's command; with ctest arguments only ctest runs, and
#                           CROSSLIGHT_SANITIZE=0 skips the two extra steps)
# Also: ./crosslight.sh build | deps, ./crosslight.sh run ARGS... (the built CLI),
#       ./crosslight.sh fuzz [SECONDS] (default 60 per target, or CROSSLIGHT_FUZZ_SECONDS) and
#       ./crosslight.sh asan [all] (all: every unit test, not only the CI set).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
preset="${CROSSLIGHT_PRESET:-release}"
build="$here/build/$preset"

# Debian 12 packages the build and the tests need (README: dependency table).
packages=(
  cmake ninja-build g++ pkg-config
  libembree-dev libopenimageio-dev openimageio-tools libtbb-dev libhwy-dev
  libtomlplusplus-dev libtinyobjloader-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libeigen3-dev libsqlite3-dev libgtest-dev libbenchmark-dev
  povray blender bubblewrap
  libosmesa6-dev
  # The fuzz preset: clang 14, and libclang-rt-14-dev for libFuzzer and clang's ASan/UBSan
  # runtimes (dpkg -S libclang_rt.fuzzer-x86_64.a); the asan preset uses g++'s libasan8/libubsan1.
  clang libclang-rt-14-dev
  # The formatting check (tests/docs/check_format.sh) is pinned to clang-format 14.
  clang-format-14
  # The browser test of the report (tests/browser): Debian's chromium, driven by playwright-core
  # (npm, below). Node 20 or later comes with the machine (Debian 12's nodejs is 18, too old).
  chromium
  # The Slurm test (tests/slurm): a one-node cluster of its own runs tools/slurm/submit.sh.
  slurm-wlm munge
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

# playwright-core for the browser test, at the version pinned in tests/browser/package-lock.json,
# into the build tree (build/PRESET/tests/browser/node_modules), never into the source tree.
# npm ci installs exactly the lock file; it is skipped when that lock is already installed.
browser_deps() {
  local dir="$build/tests/browser"
  mkdir -p "$dir"
  if cmp -s "$here/tests/browser/package-lock.json" "$dir/node_modules/.package-lock.json.installed"; then
    return 0
  fi
  if ! command -v npm >/dev/null; then
    echo "crosslight: npm not found: the browser test (ctest -L browser) will be skipped" >&2
    return 0
  fi
  cp "$here/tests/browser/package.json" "$here/tests/browser/package-lock.json" "$dir/"
  (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error >&2)
  cp "$here/tests/browser/package-lock.json" "$dir/node_modules/.package-lock.json.installed"
}

build() {
  deps
  cmake --preset "$preset" -S "$here" >/dev/null
  browser_deps
  cmake --build --preset "$preset" -j "$(nproc)"
}

# timed LABEL COMMAND...: runs COMMAND and prints how long it took (CI's budget is watched).
timed() {
  local label="$1" start rc=0
  shift
  start=$SECONDS
  "$@" || rc=$?
  echo "crosslight: $label took $((SECONDS - start)) s" >&2
  return $rc
}

# Builds the libFuzzer targets (fuzz preset: clang, only the libraries they link) and runs
# each for a fixed time; fails on any crash, leak, timeout or out-of-memory input.
# (Each step returns on failure itself: `set -e` is off inside a function called with ||.)
fuzz() {
  cmake --preset fuzz -S "$here" >/dev/null || return
  cmake --build --preset fuzz -j "$(nproc)" || return
  # 60 s per target, two at a time: ~2 minutes of CI's 2 cores for the four targets.
  "$here/tests/fuzz/run_fuzzers.sh" "$here/build/fuzz" "${1:-${CROSSLIGHT_FUZZ_SECONDS:-60}}"
}

# The unit tests of the asan step: the readers of untrusted files and what they feed (base,
# math, image, scene, the fuzz findings), metrics and shading, and the two libraries with the
# most pixel and texel index arithmetic (raster, shadows). Left out to stay within CI's budget
# (building the whole unit set under ASan takes ~2x the CPU of this set): raytrace and
# radiosity (slowest to build and run; their inner loops are in Embree and Eigen, which are
# not instrumented), reports and analytic (they link every oracle). `asan all` runs them too.
asan_tests='^cl_(base|math|image|scene|metrics|shading|raster|shadows|fuzz_findings)_tests$'

# Builds those executables with ASan + UBSan (asan preset, -O1) and runs them. Any sanitizer
# report fails its test: UBSan halts, LeakSanitizer runs at exit with the suppressions of
# Debian's libraries in tests/fuzz/lsan.supp (each entry says why).
asan() {
  local select=(-L '^unit$')
  [ "${1:-}" = all ] || select+=(-R "$asan_tests")
  cmake --preset asan -S "$here" >/dev/null || return
  local targets
  # ctest test name = executable target name for every cl_test() (tests/CMakeLists.txt).
  targets="$(ctest --preset asan -N "${select[@]}" | sed -n 's/^ *Test *#[0-9]*: *//p' | tr '\n' ' ')"
  [ -n "$targets" ] || { echo "crosslight: no unit tests found for the asan run" >&2; return 1; }
  # shellcheck disable=SC2086
  cmake --build --preset asan -j "$(nproc)" --target $targets || return
  ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:strict_string_checks=1" \
    UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
    LSAN_OPTIONS="suppressions=$here/tests/fuzz/lsan.supp:print_suppressions=0" \
    ctest --preset asan "${select[@]}" -j "$(nproc)"
}

cmd="${1:-}"
[ $# -gt 0 ] && shift
case "$cmd" in
  deps) deps && browser_deps ;;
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
    cd "$here"
    rc=0
    timed ctest ctest --preset "$preset" -j "$(nproc)" "$@" || rc=1
    if [ $# -eq 0 ] && [ "${CROSSLIGHT_SANITIZE:-1}" != 0 ]; then
      timed "fuzz step (build + runs)" fuzz || rc=1
      timed "asan step (build + unit tests)" asan || rc=1
    fi
    exit $rc
    ;;
  fuzz)
    deps
    timed "fuzz step (build + runs)" fuzz "$@"
    ;;
  asan)
    deps
    timed "asan step (build + unit tests)" asan "$@"
    ;;
  run)
    exec "$build/reports/crosslight" "$@"
    ;;
  *)
    echo "usage: ./crosslight.sh suite | test | build | deps | fuzz [SECONDS] | asan [all] | run ARGS..." >&2
    exit 2
    ;;
esac
