"""Point the ros-jazzy wheels' CMake exports at this venv's Python and numpy headers.

The wheels are built under manylinux images, so their ``share/**/*.cmake`` files name
``/opt/python/cp3XX-cp3XX/include/python3.X`` and that image's numpy include directory. Building
an interface package (ara_msgs) against them then fails to find ``Python.h``. Idempotent.

Usage: python fix_cmake_paths.py VENV
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

_PY_INCLUDE = re.compile(r"/opt/python/cp\d+-cp\d+t?/include/python3\.\d+t?")
_NP_INCLUDE = re.compile(r"/opt/python/cp\d+-cp\d+t?/lib/python3\.\d+t?/site-packages/numpy/(?:_core|core)/include")


def main(venv: str) -> int:
    import numpy

    py_include = sysconfig.get_paths()["include"]
    np_include = numpy.get_include()
    changed = 0
    for root in (Path(venv) / "share", Path(venv) / "lib"):
        if not root.is_dir():
            continue
        for path in root.rglob("*.cmake"):
            text = path.read_text(errors="surrogateescape")
            if "/opt/python/" not in text:
                continue
            new = _NP_INCLUDE.sub(np_include, text)
            new = _PY_INCLUDE.sub(py_include, new)
            if new != text:
                path.write_text(new, errors="surrogateescape")
                changed += 1
    if changed:
        print(f"[setup] repaired include paths in {changed} CMake files -> {py_include}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
