#!/usr/bin/env bash
# long_functions.sh [MIN_LINES] [PATH...]: every function (not lambdas) of at least MIN_LINES lines
# (default 100) in the C++ sources under PATH (default src apps bindings benchmarks), longest
# first: "lines file:first-last name". Needs Universal Ctags (Debian: universal-ctags), which gives
# each function's end line.
set -euo pipefail
cd "$(dirname "$0")/.."
MIN=${1:-100}
shift || true
[ $# -gt 0 ] || set -- src apps bindings benchmarks
find "$@" -name '*.cpp' -o -name '*.hpp' | sort |
  xargs ctags --c++-kinds=f --fields=+ne --extras=-F -o - 2>/dev/null |
  awk -F'\t' -v min="$MIN" '
    $1 !~ /^__anon/ {
      line = ""; end = "";
      for (i = 4; i <= NF; ++i) {
        if ($i ~ /^line:/) line = substr($i, 6);
        if ($i ~ /^end:/) end = substr($i, 5);
      }
      if (line != "" && end != "" && end - line + 1 >= min)
        printf "%5d %s:%d-%d %s\n", end - line + 1, $2, line, end, $1;
    }' | sort -rn
