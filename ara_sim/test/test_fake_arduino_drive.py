"""The base driven through the real low level: sim_world serves ara_magnet's fake Arduino on a pty,
arduino_bridge (its own process) turns cmd_vel into wheel commands over that serial link."""

from pathlib import Path

import pytest
from ara_msgs.msg import MagnetState
from ara_msgs.srv import SetMagnetMode
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist
from std_srvs.srv import SetBool, Trigger

from ara_harness import wait_until

HERE = Path(__file__).resolve().parents[1]
CONFIG = HERE / "config" / "sim_world.yaml"
BRIDGE_CONFIG = HERE.parent / "ara_magnet" / "config" / "arduino_bridge.yaml"

pytest.importorskip("ara_magnet.fake_arduino", reason="ara_magnet is not installed")


def test_wheels_through_bridge_and_fake_arduino(ros, launch_node, tmp_path):
    link = tmp_path / "arduino"
    poses = ros.collector(PoseStamped, "ground_truth_pose")
    diags = ros.collector(DiagnosticArray, "diagnostics")
    mags = ros.collector(MagnetState, "magnet_state")
    launch_node("sim_world", params_file=CONFIG,
                params={"drive.source": "fake_arduino", "fake_arduino.link": str(link), "camera.rate_hz": 0.5})
    wait_until(link.exists, 10, message="the fake Arduino's link never appeared")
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

    # Both arrays start touched: the wheels turn in the plant but the base cannot move.
    x0 = poses.wait_for(1)[0].pose.position.x
    drive_for(lambda: any("touched" in s.message for d in diags.messages for s in d.status
                          if s.name == "sim_world: base"), 10)
    assert poses.messages[-1].pose.position.x == pytest.approx(x0, abs=1e-9)
    # Lift both arrays to 1 mm (mobile transformation): now cmd_vel drives the base.
    cli = ros.client(SetMagnetMode, "set_magnet_mode")
    for foot in (MagnetState.FRONT, MagnetState.REAR):
        res = ros.call(cli, SetMagnetMode.Request(foot=foot, mode=MagnetState.UNTOUCHED, setpoint_mm=-1.0), timeout=15)
        assert res.success, res.message
    drive_for(lambda: poses.messages[-1].pose.position.x > x0 + 0.05, 15)
    p = poses.messages[-1].pose.position
    assert abs(p.y) < 0.01 and p.z == pytest.approx(0.0)  # straight ahead on the floor

    # Fault injection into the fake Arduino that sim_world hosts (the mission's fault tests).
    def inject(name, on=True):
        res = ros.call(ros.client(SetBool, f"/sim_world/fake_arduino/{name}"), SetBool.Request(data=on))
        assert res.success, res.message

    def mode(foot, m):
        return ros.call(cli, SetMagnetMode.Request(foot=foot, mode=m, setpoint_mm=-1.0), timeout=15)

    inject("refuse_front")
    res = mode(MagnetState.FRONT, MagnetState.TOUCHED)
    assert not res.success and "fault" in res.message
    inject("refuse_front", False)
    # The front foot lifted (a jump): releasing the rear it would hang on is refused.
    assert mode(MagnetState.REAR, MagnetState.TOUCHED).success
    inject("lift_front")
    mags.wait_for(predicate=lambda m: m.foot == MagnetState.FRONT and not m.on_surface, timeout=5)
    res = mode(MagnetState.REAR, MagnetState.UNTOUCHED)
    assert not res.success and "interlock" in res.message
    inject("lift_front", False)
    mags.wait_for(predicate=lambda m: m.foot == MagnetState.FRONT and m.on_surface, timeout=5)
    # A dropped serial link: the bridge reports it (magnet FAULT "link lost") and recovers.
    mags.clear()
    res = ros.call(ros.client(Trigger, "/sim_world/fake_arduino/drop_link"), Trigger.Request())
    assert res.success
    mags.wait_for(predicate=lambda m: m.mode == MagnetState.FAULT and "link" in m.fault, timeout=5)
    mags.wait_for(predicate=lambda m: m.mode != MagnetState.FAULT, timeout=10)
