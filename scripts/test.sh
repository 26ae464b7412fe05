#!/usr/bin/env bash
# The test command (make test): lint, then every test of the workspace in one pytest run.
# Extra arguments go to pytest (e.g. scripts/test.sh -k perception).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
VENV="$ROOT/.venv"
[ -x "$VENV/bin/python" ] || { echo "[test] no .venv: run 'make setup' first" >&2; exit 1; }
echo "[test] ruff check, ruff format --check"
"$VENV/bin/ruff" check .
"$VENV/bin/ruff" format --check .
echo "[test] pytest"
# ROS variables are set per session by the harness (conftest.py); drop any from the caller's shell.
unset ROS_DOMAIN_ID ROS_LOCALHOST_ONLY
# A failing test is run up to twice more before it counts as failed. Many tests here are real
# processes talking DDS on a 2-core machine, and their discovery and delivery timing is not what
# they assert. A test that is really broken fails all three times. pytest shows every rerun (the
# "R" in its progress line, a RERUN line per try in its summary): read them, and fix the waits
# they point at.
exec "$VENV/bin/python" -m pytest -q -raR --durations=15 --reruns 2 --reruns-delay 2 "$@"
