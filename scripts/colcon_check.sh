#!/usr/bin/env bash
# Build the whole workspace with colcon (from PyPI) into a temporary folder, as `colcon build`
# does on a robot with ROS 2 Jazzy, and check that every node executable of every ament_python
# package lands in install/<pkg>/lib/<pkg>/ (what `ros2 run <pkg> <exe>` runs).
#   scripts/colcon_check.sh [OUT_DIR]     (default: a fresh temp dir, removed afterwards)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV="$ROOT/.venv"
OUT=${1:-}
if [ -z "$OUT" ]; then
  OUT=$(mktemp -d -t ara_colcon_XXXX)
  trap 'rm -rf "$OUT"' EXIT
fi
mkdir -p "$OUT"
paths=()
for d in "$ROOT"/ara_*/; do
  [ -f "$d/package.xml" ] && paths+=("${d%/}")
done
export AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV" PATH="$VENV/bin:$PATH"
echo "[colcon] building ${#paths[@]} packages into $OUT"
( cd "$OUT" && "$VENV/bin/colcon" --log-base "$OUT/log" build --paths "${paths[@]}" \
    --build-base "$OUT/build" --install-base "$OUT/install" --event-handlers console_direct- \
    --cmake-args -DPython3_EXECUTABLE="$VENV/bin/python3" -DBUILD_TESTING=OFF ) >"$OUT/colcon.out" 2>&1 \
  || { tail -40 "$OUT/colcon.out"; echo "[colcon] FAILED (full output above)"; exit 1; }
"$VENV/bin/python" "$ROOT/scripts/check_install.py" "$OUT/install" "${paths[@]}"
