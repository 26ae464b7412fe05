#!/usr/bin/env bash
# The test command (make test): lint, then every test of the workspace in one pytest run.
# Extra arguments go to pytest (e.g. scripts/test.sh -k perception).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
VENV="$ROOT/.venv"
[ -x "$VENV/bin/python" ] || { echo "[test] no .venv: run 'make setup' first" >&2; exit 1; }
echo "[test] ruff check"
"$VENV/bin/ruff" check .
echo "[test] pytest"
# ROS variables are set per session by the harness (conftest.py); drop any from the caller's shell.
unset ROS_DOMAIN_ID ROS_LOCALHOST_ONLY
# A test that failed by *timing out* on DDS (a message, a node, a service not there in time: the
# harness raises TimeoutError / NodeStartError) is run once more: discovery and delivery timing on
# a loaded 2-core machine is not what the tests assert. A wrong value (AssertionError) is never
# retried, and pytest reports every rerun (the "R" in its progress line).
exec "$VENV/bin/python" -m pytest -q -ra --durations=15 --reruns 1 --reruns-delay 2 \
  --only-rerun TimeoutError --only-rerun NodeStartError "$@"
