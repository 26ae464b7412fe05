"""The workspace itself: colcon builds it as a ROS robot would, nodes are console scripts, setup
fails with instructions, and each package follows the house layout."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p for p in ROOT.glob("ara_*") if (p / "setup.py").is_file())
# Libraries: packages with no node of their own (the shared core the nodes import).
LIBRARIES = {"ara_common"}


def _console_scripts(setup_py: Path) -> list[str]:
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        from check_install import console_scripts
    finally:
        sys.path.pop(0)
    return console_scripts(setup_py)


def test_colcon_builds_the_workspace(tmp_path):
    """colcon (from PyPI) builds every package; every executable lands in install/<pkg>/lib/<pkg>/."""
    out = tmp_path / "ws"
    proc = subprocess.run(
        [str(ROOT / "scripts" / "colcon_check.sh"), str(out)], capture_output=True, text=True, timeout=900
    )
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    assert "[colcon] OK" in proc.stdout
    # The interface package's Python is generated and importable from the install tree.
    site = list((out / "install" / "ara_msgs").glob("lib/python3*/site-packages/ara_msgs/msg/__init__.py"))
    assert site, "ara_msgs Python bindings missing from the colcon install"


@pytest.mark.parametrize("pkg", PACKAGES, ids=lambda p: p.name)
def test_every_node_is_a_console_script_in_the_venv(pkg):
    bindir = Path(sys.executable).parent
    scripts = _console_scripts(pkg / "setup.py")
    if pkg.name in LIBRARIES:
        assert not scripts, f"{pkg.name} is a library: its nodes belong in a node package"
        return
    assert scripts, f"{pkg.name} declares no console scripts"
    missing = [s for s in scripts if not (bindir / s).is_file()]
    assert not missing, f"{pkg.name}: {missing} not in {bindir} (re-run make setup)"


@pytest.mark.parametrize("pkg", PACKAGES, ids=lambda p: p.name)
def test_package_layout(pkg):
    name = pkg.name
    for rel in ("package.xml", "setup.py", "setup.cfg", f"resource/{name}", f"{name}/__init__.py"):
        assert (pkg / rel).exists(), f"{name}: {rel} missing"
    cfg = (pkg / "setup.cfg").read_text()
    assert f"script_dir=$base/lib/{name}" in cfg
    assert f"install_scripts=$base/lib/{name}" in cfg
    assert 'format="3"' in (pkg / "package.xml").read_text()
    assert (pkg / "test").is_dir(), f"{name}: no test/"


# Tools that are ROS clients by nature (they drive a running suite over DDS), not algorithm core.
# (ara_common's rclpy side is its ros_node.py, exempt as a *_node module.)
ROS_TOOLS = {
    "ara_bringup",  # bringup, record and replay: the robot's `ros2 launch` / `ros2 bag`
    "ara_sim/ara_sim/mission_demo.py",  # the mission demo: starts, watches and reports a mission
}


@pytest.mark.parametrize("pkg", PACKAGES, ids=lambda p: p.name)
def test_core_modules_do_not_import_rclpy(pkg):
    """The algorithm core is plain Python: only *_node.py modules and the ROS tools above may
    import rclpy."""
    offenders = []
    for path in (pkg / pkg.name).rglob("*.py"):
        rel = str(path.relative_to(ROOT))
        if path.stem.endswith("_node") or pkg.name in ROS_TOOLS or rel in ROS_TOOLS:
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            mods = []
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                mods = [node.module]
            if any(m == "rclpy" or m.startswith("rclpy.") for m in mods):
                offenders.append(rel)
    assert not offenders, f"core modules import rclpy: {sorted(set(offenders))}"


def _nobody_available() -> bool:
    return os.geteuid() == 0 and shutil.which("setpriv") is not None


@pytest.mark.skipif(not _nobody_available(), reason="needs root and setpriv to run setup as an unprivileged user")
def test_setup_as_non_root_with_a_missing_package_says_what_to_run(tmp_path):
    env = dict(os.environ, ARA_APT_PACKAGES="cmake ara-no-such-package")
    proc = subprocess.run(
        ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", "bash", str(ROOT / "scripts" / "setup.sh")],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
        cwd=tmp_path,
    )
    assert proc.returncode != 0
    assert "apt-get install -y ara-no-such-package" in proc.stderr
    assert "Run as root" in proc.stderr


def test_setup_rejects_an_unsupported_python(tmp_path):
    fake = tmp_path / "python9"
    fake.write_text("#!/bin/sh\necho 9.0\n")
    fake.chmod(0o755)
    env = dict(os.environ, PYTHON=str(fake), ARA_APT_PACKAGES="cmake")
    proc = subprocess.run(
        ["bash", str(ROOT / "scripts" / "setup.sh")], capture_output=True, text=True, env=env, timeout=60
    )
    assert proc.returncode != 0
    assert "not supported" in proc.stderr and "PYTHON=python3.11" in proc.stderr
