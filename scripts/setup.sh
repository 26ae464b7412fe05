#!/usr/bin/env bash
# One-command setup of the ARA workspace: Debian packages, .venv, ara_msgs, editable packages,
# firmware. Idempotent: every step keeps a stamp (a hash of its inputs) and is skipped when its
# inputs have not changed, so a re-run with nothing changed takes seconds.
#
#   scripts/setup.sh            everything
#   PYTHON=python3.11 scripts/setup.sh
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
VENV="$ROOT/.venv"
PYTHON=${PYTHON:-python3}
STAMPS="$VENV/.ara_stamps"

say() { printf '[setup] %s\n' "$*"; }
die() { printf '[setup] ERROR: %s\n' "$*" >&2; exit 1; }

# A step's stamp is the hash of the files (or strings) it depends on.
hash_of() { cat "$@" 2>/dev/null | sha256sum | cut -c1-16; }
stamp_ok() { [ -f "$STAMPS/$1" ] && [ "$(cat "$STAMPS/$1")" = "$2" ]; }
stamp_set() { mkdir -p "$STAMPS"; echo "$2" >"$STAMPS/$1"; }
# pip, without the machine's notes about find-links folders that do not exist; keeps pip's status.
pip_quiet() {
  set +e
  "$@" 2>&1 | grep -v "^WARNING: Location 'file:"
  local rc=${PIPESTATUS[0]}
  set -e
  return "$rc"
}

# ---------------------------------------------------------------------------------------------
# 1. Debian packages
#    cmake: ara_msgs; libusb-1.0-0: open3d; gcc-avr avr-libc arduino-core-avr: the firmware;
#    libsimavr-dev libelf-dev: the firmware-in-the-loop harness; pkg-config, make, gcc: builds.
APT_PACKAGES=(cmake make gcc g++ pkg-config libusb-1.0-0 gcc-avr avr-libc arduino-core-avr
              libsimavr-dev libelf-dev)
# ARA_APT_PACKAGES replaces the list (the setup tests use it to provoke a missing package).
if [ -n "${ARA_APT_PACKAGES:-}" ]; then read -r -a APT_PACKAGES <<<"$ARA_APT_PACKAGES"; fi
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  line="apt-get update && apt-get install -y ${missing[*]}"
  if [ "$(id -u)" != 0 ]; then
    die "missing Debian packages: ${missing[*]}. Run as root (or with sudo): $line"
  fi
  say "installing Debian packages: ${missing[*]}"
  say "+ $line"
  if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"; }; then
    die "apt-get failed (no network to the Debian mirror, or a package name unknown to this release). Fix that and re-run 'make setup'; the line was: $line"
  fi
else
  say "Debian packages present"
fi

# ---------------------------------------------------------------------------------------------
# 2. The virtual environment, from the one pinned requirements file
command -v "$PYTHON" >/dev/null || die "no '$PYTHON' on PATH: install Python 3.11 (python3.11 python3.11-venv) or set PYTHON=..."
pyver=$("$PYTHON" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
case "$pyver" in
  3.11) ;;
  3.10|3.12|3.13) say "WARNING: Python $pyver: the ROS wheels work, but torch==2.13.0 is only on local disk for 3.11 and may download ~5 GB of CUDA" ;;
  *) die "Python $pyver is not supported: ros-jazzy wheels exist for 3.10-3.13 (3.11 recommended). Set PYTHON=python3.11" ;;
esac
if [ ! -x "$VENV/bin/python" ]; then
  say "creating $VENV with $PYTHON ($pyver)"
  "$PYTHON" -m venv "$VENV" || die "'$PYTHON -m venv' failed: install the venv module (apt-get install python3-venv)"
fi
req_hash=$(hash_of requirements.txt)
if ! stamp_ok requirements "$req_hash"; then
  say "installing Python dependencies (requirements.txt, exact pins)"
  pip_quiet "$VENV/bin/python" -m pip install -q --upgrade pip==26.3 \
    || die "pip could not reach the package index: check the network or a proxy (PIP_INDEX_URL)"
  pip_quiet "$VENV/bin/python" -m pip install -q --no-deps -r requirements.txt \
    || die "pip install -r requirements.txt failed (see above): no network to PyPI, or a pin not available for Python $pyver"
  "$VENV/bin/python" -m pip check >/dev/null || say "WARNING: pip check reports inconsistencies (see 'pip check')"
  stamp_set requirements "$req_hash"
else
  say "Python dependencies up to date"
fi
PY="$VENV/bin/python"

# ---------------------------------------------------------------------------------------------
# 3. The wheels' CMake exports name the wheel builder's Python and numpy include dirs; point
#    them at this venv's, or ara_msgs' generated Python extension cannot find Python.h.
"$PY" "$ROOT/scripts/fix_cmake_paths.py" "$VENV"

# ---------------------------------------------------------------------------------------------
# 4. ara_msgs (rosidl) into the venv
msgs_hash=$(hash_of ara_msgs/CMakeLists.txt ara_msgs/package.xml ara_msgs/msg/* ara_msgs/srv/* ara_msgs/action/* requirements.txt)
if ! stamp_ok ara_msgs "$msgs_hash" || ! "$PY" -c "import ara_msgs.msg, ara_msgs.srv, ara_msgs.action" 2>/dev/null; then
  say "building ara_msgs"
  "$ROOT/scripts/build_msgs.sh" "$VENV" "$ROOT/build/ara_msgs"
  "$PY" -c "import ara_msgs.msg, ara_msgs.srv, ara_msgs.action" || die "ara_msgs built but does not import"
  stamp_set ara_msgs "$msgs_hash"
else
  say "ara_msgs up to date"
fi

# ---------------------------------------------------------------------------------------------
# 5. Every ament_python package, editable, so its nodes are console scripts in .venv/bin
pkgs=()
for d in "$ROOT"/ara_*/; do
  d=${d%/}
  [ -f "$d/setup.py" ] && pkgs+=("$d")
done
if [ ${#pkgs[@]} -gt 0 ]; then
  pk_hash=$(for d in "${pkgs[@]}"; do echo "$d"; cat "$d/setup.py" "$d/setup.cfg" "$d/package.xml"; done | sha256sum | cut -c1-16)
  if ! stamp_ok packages "$pk_hash"; then
    say "installing packages (editable): $(for d in "${pkgs[@]}"; do basename "$d"; done | tr '\n' ' ')"
    args=()
    for d in "${pkgs[@]}"; do args+=(-e "$d"); done
    # setuptools talks a lot about editable installs: keep it in a log, show it on failure.
    if ! "$PY" -m pip install -q --no-deps --no-build-isolation "${args[@]}" >"$VENV/.ara_editable.log" 2>&1; then
      grep -v "^WARNING: Location 'file:" "$VENV/.ara_editable.log" | tail -40
      die "editable install failed (log: $VENV/.ara_editable.log)"
    fi
    stamp_set packages "$pk_hash"
  else
    say "packages up to date"
  fi
fi

# ---------------------------------------------------------------------------------------------
# 6. Firmware (when present): the ELF for simavr and the firmware-in-the-loop harness
if [ -f "$ROOT/firmware/Makefile" ]; then
  make -s -C "$ROOT/firmware" all || die "firmware build failed (see above)"
fi

say "done. Python: $PY"
