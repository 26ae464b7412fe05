"""The bringup plan: executables found or skipped, namespaces, parameter files in order."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ara_bringup.plan import NODES, PlanError, build_plan, normalize_namespace

REPO = Path(__file__).resolve().parents[2]  # the workspace (source tree) under test


def fake_bin(tmp_path: Path, names) -> Path:
    d = tmp_path / "bin"
    d.mkdir()
    for n in names:
        p = d / n
        p.write_text("#!/bin/sh\n")
        p.chmod(0o755)
    return d


def test_only_installed_executables_are_planned(tmp_path, monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    d = fake_bin(tmp_path, ["surface_assessor", "switching_controller"])
    plan = build_plan(search=[d], run_dir=tmp_path)
    assert [launch.spec.name for launch in plan.launches] == ["surface_assessor", "switching_controller"]
    skipped = {s.name: why for s, why in plan.skipped}
    assert "arduino_bridge" in skipped and "not installed" in skipped["arduino_bridge"]
    assert "sim_world" not in skipped  # sim-only nodes are not even considered without --sim


def test_namespace_and_param_files(tmp_path, monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    d = fake_bin(tmp_path, ["switching_controller", "surface_assessor"])
    own = tmp_path / "robot"
    own.mkdir()
    (own / "switching_controller.yaml").write_text("switching_controller:\n  ros__parameters: {debounce: 5}\n")
    plan = build_plan(search=[d], namespace="ara1", params_dir=own, run_dir=tmp_path)
    sc = next(launch for launch in plan.launches if launch.spec.name == "switching_controller")
    assert sc.namespace == "/ara1" and sc.full_name == "/ara1/switching_controller"
    cmd = sc.command
    assert cmd[0] == str(d / "switching_controller") and cmd[1] == "--ros-args"
    assert ["-r", "__ns:=/ara1"] == cmd[cmd.index("__ns:=/ara1") - 1 : cmd.index("__ns:=/ara1") + 1]
    files = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--params-file"]
    # the package's own file first, the robot's folder last (it wins)
    assert files == [
        str(REPO / "ara_switching" / "config" / "switching_controller.yaml"),
        str(own / "switching_controller.yaml"),
    ]


def test_sim_adds_the_world_and_the_fake_arduino_and_points_the_bridge_at_it(tmp_path, monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    d = fake_bin(tmp_path, ["sim_world", "ara-fake-arduino", "arduino_bridge", "surface_assessor"])
    plan = build_plan(search=[d], sim=True, namespace="/ara2", run_dir=tmp_path)
    names = [launch.spec.name for launch in plan.launches]
    assert names == ["sim_world", "fake_arduino", "arduino_bridge", "surface_assessor"]
    fake = plan.launches[1]
    assert not fake.spec.ros and fake.ready_file is not None
    assert fake.command[1:] == ["--link", str(fake.ready_file)]
    bridge = plan.launches[2].command
    assert f"port:={fake.ready_file}" in bridge
    sa = plan.launches[3].command
    files = [sa[i + 1] for i, a in enumerate(sa) if a == "--params-file"]
    assert files[-1].endswith(os.path.join("config", "sim", "surface_assessor.yaml"))


def test_only_and_skip(tmp_path, monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    d = fake_bin(tmp_path, [s.executable for s in NODES])
    plan = build_plan(search=[d], only=["switching_controller", "odometry"], run_dir=tmp_path)
    assert [launch.spec.name for launch in plan.launches] == ["odometry", "switching_controller"]
    plan = build_plan(search=[d], skip=["inspector"], run_dir=tmp_path)
    assert "inspector" not in [launch.spec.name for launch in plan.launches]
    assert ("inspector", "skipped (--skip)") in [(s.name, w) for s, w in plan.skipped]


@pytest.mark.parametrize("bad", ["1robot", "/ara-1", "a//b", "ara 1"])
def test_bad_namespaces_are_refused(bad):
    with pytest.raises(PlanError):
        normalize_namespace(bad)


def test_namespace_forms():
    assert normalize_namespace(None) == "/" and normalize_namespace("/") == "/"
    assert normalize_namespace("ara1") == "/ara1" and normalize_namespace("/fleet/ara2/") == "/fleet/ara2"


def test_unknown_node_and_missing_params_dir(tmp_path):
    with pytest.raises(PlanError, match="unknown node"):
        build_plan(only=["nope"], run_dir=tmp_path)
    with pytest.raises(PlanError, match="no such folder"):
        build_plan(params_dir=tmp_path / "missing", run_dir=tmp_path)


def test_fake_dynamixel_runs_the_arm_on_the_fake_servo_bus(tmp_path, monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    d = fake_bin(tmp_path, ["ara-fake-dynamixel", "arm_driver"])
    assert [x.spec.name for x in build_plan(search=[d], run_dir=tmp_path).launches] == ["arm_driver"]
    plan = build_plan(search=[d], fake_dynamixel=True, namespace="/ara3", run_dir=tmp_path)
    fake, arm = plan.launches
    assert fake.spec.name == "fake_dynamixel" and not fake.spec.ros
    link = fake.command[fake.command.index("--link") + 1]
    assert fake.ready_file == Path(link) and "--control" in fake.command
    i = arm.command.index("backend:=dynamixel")
    assert arm.command[i - 1] == "-p" and f"port:={link}" in arm.command


def test_foxglove_adds_the_live_view_last(tmp_path, monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    d = fake_bin(tmp_path, [s.executable for s in NODES])
    plain = build_plan(search=[d], run_dir=tmp_path)
    assert "live_view" not in [launch.spec.name for launch in plain.launches]
    fox = build_plan(search=[d], run_dir=tmp_path, foxglove=True, sim=True)
    assert fox.launches[-1].spec.name == "live_view"
    files = [a for a in fox.launches[-1].command if a.endswith(".yaml")]
    assert files[-1].endswith(os.path.join("config", "sim", "live_view.yaml"))
