"""The base driven through the real low level, each part its own process: ``ara-fake-arduino``
serves the firmware model on a pty, arduino_bridge turns cmd_vel into wheel commands over that
serial link, and sim_world follows the wheel speeds the bridge measures (``drive.source:
wheel_joint_states``), locked while magnet_state reports an array touched."""

import signal
import subprocess
import sys
from pathlib import Path

import pytest
from ara_msgs.msg import MagnetState
from ara_msgs.srv import SetMagnetMode
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist

from ara_harness import stop_process, wait_until

HERE = Path(__file__).resolve().parents[1]
CONFIG = HERE / "config" / "sim_world.yaml"
BRIDGE_CONFIG = HERE.parent / "ara_magnet" / "config" / "arduino_bridge.yaml"
FAKE = Path(sys.executable).parent / "ara-fake-arduino"

pytestmark = pytest.mark.skipif(not FAKE.exists(), reason="ara_magnet (ara-fake-arduino) is not installed")


@pytest.fixture
def fake_arduino(tmp_path):
    link = tmp_path / "arduino"
    with open(tmp_path / "fake_arduino.log", "wb") as log:  # the child keeps its own descriptor
        proc = subprocess.Popen(
            [str(FAKE), "--link", str(link), "--drop-duration", "1.0"],
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
    try:
        wait_until(lambda: link.exists() or proc.poll() is not None, 15, message="the fake Arduino never served")
        assert proc.poll() is None, (tmp_path / "fake_arduino.log").read_text(errors="replace")[-2000:]
        yield proc, link
    finally:
        stop_process(proc)


def test_wheels_through_bridge_and_fake_arduino(ros, launch_node, fake_arduino):
    proc, link = fake_arduino
    poses = ros.collector(PoseStamped, "ground_truth_pose")
    diags = ros.collector(DiagnosticArray, "diagnostics")
    mags = ros.collector(MagnetState, "magnet_state")
    launch_node("sim_world", params_file=CONFIG, params={"drive.source": "wheel_joint_states", "camera.rate_hz": 0.5})
    launch_node("arduino_bridge", params_file=str(BRIDGE_CONFIG), params={"port": str(link)})
    mags.wait_for(4, timeout=15)
    cmd = ros.publisher(Twist, "cmd_vel")
    ros.wait_for_subscribers(cmd, count=2)  # the bridge and sim_world (which ignores it in this mode)
    twist = Twist()
    twist.linear.x = 0.1

    def drive_for(pred, timeout):
        def step():
            cmd.publish(twist)
            return pred()

        wait_until(step, timeout, interval=0.05)

    # Both arrays start touched: the base cannot move.
    x0 = poses.wait_for(1)[0].pose.position.x
    drive_for(
        lambda: any("touched" in s.message for d in diags.messages for s in d.status if s.name == "sim_world: base"), 10
    )
    assert poses.messages[-1].pose.position.x == pytest.approx(x0, abs=1e-9)
    # Lift both arrays to 1 mm (mobile transformation): now cmd_vel drives the base.
    cli = ros.client(SetMagnetMode, "set_magnet_mode")
    for foot in (MagnetState.FRONT, MagnetState.REAR):
        res = ros.call(cli, SetMagnetMode.Request(foot=foot, mode=MagnetState.UNTOUCHED, setpoint_mm=-1.0), timeout=15)
        assert res.success, res.message
    drive_for(lambda: poses.messages[-1].pose.position.x > x0 + 0.05, 15)
    p = poses.messages[-1].pose.position
    assert abs(p.y) < 0.01 and p.z == pytest.approx(0.0)  # straight ahead on the floor

    # A dropped serial link (SIGUSR1): the bridge reports it (magnet FAULT "link") and recovers.
    mags.clear()
    proc.send_signal(signal.SIGUSR1)
    mags.wait_for(predicate=lambda m: m.mode == MagnetState.FAULT and "link" in m.fault, timeout=5)
    mags.wait_for(predicate=lambda m: m.mode != MagnetState.FAULT, timeout=10)
