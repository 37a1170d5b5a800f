#!/usr/bin/env bash
# run_browser_test.sh CROSSLIGHT WIDE_REPORT SOURCE_DIR BUILD_DIR: the ctest entry
# cl_browser_report (tests/browser/CMakeLists.txt). Renders the small report into
# BUILD_DIR/report, the wide calibration page into BUILD_DIR/wide.html, then runs
# report_test.mjs with playwright-core from BUILD_DIR/node_modules; screenshots go to
# BUILD_DIR/artifacts. Exit 77 (ctest: skipped) when node, chromium or playwright-core is missing.
set -euo pipefail
crosslight="$1" wide="$2" src="$3" out="$4"
chromium="${CL_CHROMIUM:-/usr/bin/chromium}"
if ! command -v node >/dev/null || [ ! -x "$chromium" ] || [ ! -d "$out/node_modules/playwright-core" ]; then
  echo "cl_browser_report: needs node, $chromium and playwright-core in $out/node_modules;" >&2
  echo "  ./crosslight.sh deps installs them (npm ci from tests/browser/package-lock.json)" >&2
  exit 77
fi
# Only ever below the build tree's folder for this test, which CMake passes: never an empty or
# root path, which would turn the clean-up below on the user's files.
case "$out" in
  "" | / | "$HOME" | "$src" | "$src"/*) echo "cl_browser_report: refusing output folder '$out'" >&2; exit 2 ;;
esac
[ -d "$out" ] || { echo "cl_browser_report: no folder $out" >&2; exit 2; }
work="$out/run"
rm -rf "$work" "$out/artifacts"
mkdir -p "$work"
cp -r "$src/scenes" "$work/scenes"
# Exit 1 is expected: lambert-tiny's raster bound is wrong on purpose. Anything else is not.
rc=0
(cd "$work" && "$crosslight" --no-cache validate scenes --out report --history history.sqlite \
  --no-progress) || rc=$?
if [ "$rc" -ne 1 ]; then
  echo "cl_browser_report: validate exited $rc, expected 1 (one deliberate failure)" >&2
  exit 1
fi
"$wide" "$work/wide.html"
# An ES module resolves its imports from its own folder: run a copy beside node_modules.
cp "$src/report_test.mjs" "$out/report_test.mjs"
node "$out/report_test.mjs" "$work/report" "$work/wide.html" "$out/artifacts"
