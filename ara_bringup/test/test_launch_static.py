"""Static check of launch/ara.launch.py (no ROS launch installed here): everything it names exists."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
import yaml

from ara_bringup.plan import NODES

REPO = Path(__file__).resolve().parents[2]  # the workspace (source tree) under test

LAUNCH = REPO / "ara_bringup" / "launch" / "ara.launch.py"


def launch_nodes() -> list[tuple]:
    tree = ast.parse(LAUNCH.read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "NODES" for t in node.targets):
            return [tuple(ast.literal_eval(e)) for e in node.value.elts]
    raise AssertionError("launch file has no NODES table")


def test_launch_file_parses_and_defines_the_entry_point():
    tree = ast.parse(LAUNCH.read_text())
    names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in names
    args = re.findall(r'DeclareLaunchArgument\(\s*"(\w+)"', LAUNCH.read_text())
    assert set(args) == {"namespace", "sim", "foxglove", "params_dir", "respawn"}


@pytest.mark.parametrize("entry", launch_nodes(), ids=lambda e: f"{e[0]}/{e[1]}")
def test_every_package_executable_and_param_file_exists(entry):
    package, executable, params, _only_with = entry
    pkg = REPO / package
    assert (pkg / "package.xml").is_file(), f"no package {package}"
    assert f"<name>{package}</name>" in (pkg / "package.xml").read_text()
    setup = (pkg / "setup.py").read_text()
    assert re.search(rf"""['"]{re.escape(executable)}\s*=\s*{package}\.\w+:main['"]""", setup), (
        f"{package}/setup.py declares no console script {executable}"
    )
    assert (pkg / "config" / params).is_file(), f"{package}/config/{params} missing"
    deps = (REPO / "ara_bringup" / "package.xml").read_text()
    assert f"<exec_depend>{package}</exec_depend>" in deps


def test_launch_file_and_ara_bringup_start_the_same_nodes():
    # in the same order, each under the same switch: sim:=true / --sim, foxglove:=true / --foxglove
    ros_nodes = [
        (s.package, s.executable, s.config, s.mode if s.mode in ("sim", "foxglove") else None) for s in NODES if s.ros
    ]
    assert launch_nodes() == ros_nodes


def test_sim_override_files_name_real_nodes():
    for f in (REPO / "ara_bringup" / "config" / "sim").glob("*.yaml"):
        assert any(s.config == f.name for s in NODES), f"{f.name} overrides no node"
        assert list(yaml.safe_load(f.read_text())) == [Path(f.name).stem]
