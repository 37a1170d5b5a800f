#!/usr/bin/env bash
# Fails when a C++ file of the repository differs from what clang-format makes of it under the
# repository's .clang-format. Pinned to clang-format 14 (Debian 12's): another major version lays
# out the same code differently, so the check would flap between machines. Tables that must keep
# their columns are fenced with `// clang-format off` / `// clang-format on`.
set -euo pipefail
root="$1"
format="$2"
cd "$root"
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.cpp' '*.h')
else
  mapfile -t files < <(find core oracles reports tests -name '*.cpp' -o -name '*.h')
fi
# One clang-format process for every file (a process per file cost minutes on a loaded machine).
existing=()
for f in "${files[@]}"; do [ -f "$f" ] && existing+=("$f"); done # deleted, not yet committed
if out="$("$format" --style=file --dry-run --Werror "${existing[@]}" 2>&1)"; then
  echo "${#existing[@]} files checked, all formatted" >&2
  exit 0
fi
# clang-format names each finding "FILE:LINE:COL: error: code should be clang-formatted".
bad="$(printf '%s\n' "$out" | sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error: .*/\1/p' | sort -u)"
[ -n "$bad" ] || { printf '%s\n' "$out" >&2; exit 1; } # clang-format itself failed
for f in $bad; do echo "not formatted: $f (run: $format -i $f)" >&2; done
echo "${#existing[@]} files checked, $(printf '%s\n' "$bad" | wc -l) not formatted" >&2
exit 1
