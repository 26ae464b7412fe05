#!/usr/bin/env bash
# make bench: run every benchmark script (<pkg>/bench/bench_*.py), or only those of one package.
# Benchmarks print their figures and ratios against a baseline measured in the same run.
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
PY="$ROOT/.venv/bin/python"
filter=${1:-}
export ARA_BENCH=1
shopt -s nullglob
status=0
ran=0
for script in ara_*/bench/bench_*.py firmware/bench/bench_*.py; do
  pkg=${script%%/*}
  if [ -n "$filter" ] && [ "$pkg" != "$filter" ]; then continue; fi
  echo "=== $script"
  if ! "$PY" "$script"; then
    echo "!!! $script failed" >&2
    status=1
  fi
  ran=$((ran + 1))
done
[ "$ran" -gt 0 ] || { echo "no benchmark matched '${filter}'" >&2; exit 1; }
exit $status
