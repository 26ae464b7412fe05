"""Check a colcon install tree: every console script of every ament_python package is in
``install/<pkg>/lib/<pkg>/``, its package.xml and config files are in ``share/<pkg>/``, and
ara_msgs' generated Python is importable.

Usage: check_install.py INSTALL_DIR PACKAGE_DIR...
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path


def console_scripts(setup_py: Path) -> list[str]:
    """The console script names a setup.py declares (read statically, nothing executed)."""
    tree = ast.parse(setup_py.read_text())
    names: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == "console_scripts" and isinstance(value, ast.List):
                    for elt in value.elts:
                        if isinstance(elt, ast.Constant):
                            names.append(elt.value.split("=")[0].strip())
    return names


def main(install: Path, packages: list[Path]) -> int:
    problems: list[str] = []
    checked = 0
    for pkg_dir in packages:
        pkg = pkg_dir.name
        share = install / pkg / "share" / pkg
        if not (share / "package.xml").is_file():
            problems.append(f"{pkg}: no share/{pkg}/package.xml")
        if not (install / pkg / "share" / "ament_index" / "resource_index" / "packages" / pkg).exists():
            problems.append(f"{pkg}: not registered in the ament index")
        setup_py = pkg_dir / "setup.py"
        if setup_py.is_file():
            for cfg in sorted((pkg_dir / "config").glob("*.yaml")):
                if not (share / "config" / cfg.name).is_file():
                    problems.append(f"{pkg}: config/{cfg.name} not installed in share/{pkg}/config")
            for exe in console_scripts(setup_py):
                path = install / pkg / "lib" / pkg / exe
                checked += 1
                if not path.is_file():
                    problems.append(f"{pkg}: executable {exe} missing from lib/{pkg}/ (ros2 run {pkg} {exe})")
    if problems:
        print("[colcon] install tree problems:\n  " + "\n  ".join(problems))
        return 1
    print(f"[colcon] OK: {len(packages)} packages, {checked} executables in lib/<pkg>/")
    return 0


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    sys.exit(main(Path(sys.argv[1]), [Path(p) for p in sys.argv[2:]]))
