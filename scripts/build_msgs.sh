#!/usr/bin/env bash
# Build and install ara_msgs (rosidl: C, C++, Python, Fast DDS type support) into a venv.
#   scripts/build_msgs.sh VENV BUILD_DIR
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV=$1
BUILD=$2
mkdir -p "$(dirname "$BUILD")"
export AMENT_PREFIX_PATH="$VENV"
export CMAKE_PREFIX_PATH="$VENV"
# The venv's python (re-executed by the wheels' .pth with the right LD_LIBRARY_PATH) must come
# first on PATH: rosidl's generators are Python scripts run through 'python3'.
export PATH="$VENV/bin:$PATH"
cmake -S "$ROOT/ara_msgs" -B "$BUILD" -DCMAKE_INSTALL_PREFIX="$VENV" \
  -DPython3_EXECUTABLE="$VENV/bin/python3" -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release >"$BUILD.log" 2>&1 \
  || { tail -40 "$BUILD.log"; echo "[setup] ERROR: cmake configure of ara_msgs failed (log: $BUILD.log)" >&2; exit 1; }
cmake --build "$BUILD" -j "$(nproc)" >>"$BUILD.log" 2>&1 \
  || { tail -40 "$BUILD.log"; echo "[setup] ERROR: building ara_msgs failed (log: $BUILD.log)" >&2; exit 1; }
cmake --install "$BUILD" >>"$BUILD.log" 2>&1 \
  || { tail -20 "$BUILD.log"; echo "[setup] ERROR: installing ara_msgs failed (log: $BUILD.log)" >&2; exit 1; }
