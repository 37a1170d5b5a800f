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
bad=0
for f in "${files[@]}"; do
  [ -f "$f" ] || continue # deleted in the work tree, not yet committed
  if ! "$format" --style=file --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "not formatted: $f (run: $format -i $f)" >&2
    bad=$((bad + 1))
  fi
done
echo "${#files[@]} files checked, $bad not formatted" >&2
[ "$bad" -eq 0 ]
