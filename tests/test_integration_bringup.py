"""ara-bringup as a user runs it: nodes up one by one, a killed node respawned, a death stops all,
and two robots side by side under /ara1 and /ara2 with no message crossing between them.

(Two nodes per robot, surface_assessor and switching_controller, not the whole suite: the test
machine has 2 cores shared by several sessions. The namespacing under test is the same for every
node: bringup remaps ``__ns`` and every topic in the suite is relative.)
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from ara_msgs.msg import RobotMode, SurfaceAssessment
from rclpy.qos import DurabilityPolicy, QoSProfile
from std_srvs.srv import Trigger

from ara_harness import repo_root, wait_until

ROOT = repo_root()
sys.path.insert(0, str(ROOT / "ara_switching" / "test"))
from fake_robot import FakeRobot  # noqa: E402

SAMPLE = ROOT / "ara_bringup" / "data" / "sample_bag"
LATCHED = QoSProfile(depth=20, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Bringup:
    """``ara-bringup`` in its own process group; its stdout collected line by line."""

    def __init__(self, tmp_path: Path, *args: str) -> None:
        exe = Path(sys.executable).parent / "ara-bringup"
        self.proc = subprocess.Popen(
            [str(exe), "--log-dir", str(tmp_path / f"logs{id(self)}"), *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            text=True,
            start_new_session=True,
        )
        self.lines: list[str] = []
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    @property
    def text(self) -> str:
        return "\n".join(self.lines)

    def wait_line(self, pattern: str, timeout: float = 60.0) -> re.Match:
        rx = re.compile(pattern)

        def found():
            for line in self.lines:
                m = rx.search(line)
                if m:
                    return m
            if self.proc.poll() is not None:
                raise AssertionError(f"ara-bringup exited ({self.proc.returncode}) before /{pattern}/:\n{self.text}")
            return None

        return wait_until(found, timeout, interval=0.05, message=f"no /{pattern}/ in:\n{self.text}")

    def pid_of(self, key: str) -> int:
        return int(self.wait_line(rf"\] up\s+{re.escape(key)}\s.*pid (\d+)").group(1))

    def stop(self) -> int:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)
        self._t.join(2)
        return self.proc.returncode


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is dead too
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


@pytest.fixture
def bringups(tmp_path):
    started: list[Bringup] = []

    def start(*args):
        b = Bringup(tmp_path, *args)
        started.append(b)
        return b

    yield start
    for b in started:
        b.stop()


NODES = ("--only", "surface_assessor", "switching_controller")


def test_respawn_restarts_a_killed_node_and_ctrl_c_stops_all(ros, bringups):
    modes = ros.collector(RobotMode, "/robot_mode", LATCHED)
    b = bringups("--respawn", "--only", "odometry", "switching_controller")
    b.wait_line(r"all 2 up", 90)
    assert re.search(r"up\s+ara_mobile/odometry\s+/odometry", b.text)
    first = b.pid_of("ara_switching/switching_controller")
    other = b.pid_of("ara_mobile/odometry")
    modes.wait_for(1, lambda m: m.event == "startup", timeout=20)
    modes.clear()
    os.kill(first, signal.SIGKILL)  # a crash
    m = b.wait_line(r"respawned ara_switching/switching_controller\s+\S+\s+pid (\d+)", 60)
    second = int(m.group(1))
    assert second != first and alive(second) and not alive(first)
    assert "died     ara_switching/switching_controller (exit -9): respawning" in b.text
    # the new one is a working node: its latched startup mode arrives
    modes.wait_for(1, lambda msg: msg.event == "startup", timeout=20)
    ros.wait_for_node("switching_controller", "/", timeout=20)
    assert alive(other)  # the others were left alone
    assert b.stop() == 0
    assert "stopped" in b.text and not alive(second) and not alive(other)


def test_a_dead_node_stops_everything_and_shows_its_last_log_lines(ros, bringups):
    b = bringups(*NODES)
    b.wait_line(r"all 2 up", 90)
    victim = b.pid_of("ara_perception/surface_assessor")
    other = b.pid_of("ara_switching/switching_controller")
    os.kill(victim, signal.SIGKILL)
    wait_until(lambda: b.proc.poll() is not None, 30, message=b.text)
    assert b.proc.returncode == 1
    b.stop()
    text = b.text
    assert "died     ara_perception/surface_assessor (exit -9): stopping everything" in text
    assert "--- last lines of" in text and "surface_assessor ready" in text  # the node's own log
    assert not alive(other)


def test_two_robots_side_by_side_no_cross_talk(ros, bringups, launch_node):
    a1 = ros.collector(SurfaceAssessment, "/ara1/surface_assessment", 50)
    a2 = ros.collector(SurfaceAssessment, "/ara2/surface_assessment", 50)
    m1 = ros.collector(RobotMode, "/ara1/robot_mode", LATCHED)
    m2 = ros.collector(RobotMode, "/ara2/robot_mode", LATCHED)
    fake1 = FakeRobot(ros, "/ara1", perception=False)  # ara1's wheels, arm and magnets
    try:
        r1 = bringups("--namespace", "/ara1", *NODES)
        r2 = bringups("--namespace", "ara2", *NODES)
        r1.wait_line(r"all 2 up", 90)
        r2.wait_line(r"all 2 up", 90)
        for ns in ("/ara1", "/ara2"):
            for n in ("surface_assessor", "switching_controller"):
                ros.wait_for_node(n, ns)
        m1.wait_for(1, timeout=20)
        m2.wait_for(1, timeout=20)
        a1.wait_for_publishers(1)
        # only ara1's camera: the lab's topic name into ara1's namespace with one remap
        launch_node(
            "ara-replay",
            args=[
                str(SAMPLE),
                "--namespace",
                "/ara1",
                "--loop",
                "--quiet",
                "--remap",
                "/camera/depth_registered/points:=points",
            ],
            wait=False,
        )
        a1.wait_for(5, timeout=30)
        assert all(a.header.frame_id == "base_link" for a in a1.messages)
        res = wait_until(
            lambda: (r := ros.call(ros.client(Trigger, "/ara1/start_mission"), Trigger.Request())).success and r,
            10,
            interval=0.2,
        )
        assert res.success
        m1.wait_for(1, lambda m: m.state_name == "MOBILE", timeout=10)
        wait_until(lambda: fake1.path_goals, 10)
        # ara2 saw none of it: no assessment, still IDLE, and its own start is refused (no servers)
        assert not a2.messages
        assert [m.state_name for m in m2.messages] == ["IDLE"]
        res2 = ros.call(ros.client(Trigger, "/ara2/start_mission"), Trigger.Request())
        assert not res2.success
        # each robot's topics have exactly its own node on them
        node = ros.node
        assert node.count_publishers("/ara2/surface_assessment") == 1
        assert [
            i.node_namespace
            for i in node.get_subscriptions_info_by_topic("/ara1/surface_assessment")
            if i.node_name == "switching_controller"
        ] == ["/ara1"]
        assert node.count_subscribers("/ara2/points") == 1  # ara2's assessor only, no replay there
    finally:
        fake1.close()
