"""arduino_bridge as a separate process over DDS, against the fake Arduino on a pty."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest
from ara_harness import wait_until
from ara_msgs.msg import MagnetState
from ara_msgs.srv import SetMagnetMode
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import Imu, JointState

from ara_magnet.fake_arduino import FakeArduino

CONFIG = Path(__file__).resolve().parents[1] / "config" / "arduino_bridge.yaml"


@pytest.fixture(scope="module")
def fake(tmp_path_factory):
    link = tmp_path_factory.mktemp("bridge") / "arduino"
    dev = FakeArduino(link, seed=5).start()
    yield dev
    dev.stop()


@pytest.fixture
def bridge(fake, launch_node):
    return launch_node(
        "arduino_bridge", params_file=str(CONFIG), params={"port": fake.link_path, "reconnect_backoff_max": 0.4}
    )


def call_mode(ros, foot, mode, setpoint=-1.0, timeout_s=20.0):
    # Generous device timeouts: on this shared machine the fake or simavr can run slow; the
    # behaviour is judged by the answer, not by its speed (bench_link.py measures that).
    cli = ros.client(SetMagnetMode, "set_magnet_mode")
    req = SetMagnetMode.Request(foot=foot, mode=mode, setpoint_mm=setpoint, timeout_s=timeout_s)
    return ros.call(cli, req, timeout=timeout_s + 10.0)


def link_status(diag: DiagnosticArray):
    return next(s for s in diag.status if s.name == "arduino_bridge: link")


def test_topics_services_and_interlock(ros, fake, bridge):
    mags = ros.collector(MagnetState, "magnet_state")
    imu = ros.collector(Imu, "imu")
    js = ros.collector(JointState, "wheel_joint_states")
    mags.wait_for(count=4, timeout=10)
    assert {m.foot for m in mags.messages} == {0, 1}
    first = mags.messages[-1]
    assert first.mode == MagnetState.TOUCHED and first.on_surface and first.fault == ""
    imu.wait_for(count=1, timeout=5)
    assert imu.messages[-1].linear_acceleration.z == pytest.approx(9.81, abs=0.05)
    assert imu.messages[-1].orientation_covariance[0] == -1.0

    # Untouched: answered only once reached, with the state reached.
    res = call_mode(ros, MagnetState.FRONT, MagnetState.UNTOUCHED)
    assert res.success, res.message
    assert res.state.mode == MagnetState.UNTOUCHED and res.state.foot == MagnetState.FRONT
    assert abs(sum(res.state.distance_mm) / 2 - 1.0) <= 0.05
    assert abs(fake.gap_mm(0) - 1.0) <= 0.06

    # Interlock: the rear foot leaves the steel -> releasing the front (custom setpoint) refused.
    res = call_mode(ros, MagnetState.FRONT, MagnetState.TOUCHED)
    assert res.success and res.state.mode == MagnetState.TOUCHED
    fake.set_surface(1, False)
    mags.wait_for(predicate=lambda m: m.foot == 1 and not m.on_surface, timeout=5)
    res = call_mode(ros, MagnetState.FRONT, MagnetState.UNTOUCHED, setpoint=1.5)
    assert not res.success and "interlock" in res.message
    assert fake.gap_mm(0) < 0.05
    fake.set_surface(1, True)
    mags.wait_for(predicate=lambda m: m.foot == 1 and m.on_surface, timeout=5)

    # Firmware refusal and a timeout are reported with their reason.
    fake.set_refuse(1, True)
    res = call_mode(ros, MagnetState.REAR, MagnetState.UNTOUCHED)
    assert not res.success and "fault" in res.message
    fake.set_refuse(1, False)
    fake.set_stall(1, True)
    res = call_mode(ros, MagnetState.REAR, MagnetState.UNTOUCHED, timeout_s=15.0)
    assert not res.success and "stall" in res.message
    fake.set_stall(1, False)
    res = call_mode(ros, MagnetState.REAR, MagnetState.UNTOUCHED, timeout_s=0.2)
    assert not res.success and "timeout" in res.message
    res = call_mode(ros, MagnetState.REAR, MagnetState.TOUCHED)
    assert res.success
    res = call_mode(ros, 7, MagnetState.TOUCHED)
    assert not res.success and "foot" in res.message

    # cmd_vel -> wheel speeds: forward drive turns all four wheels forward.
    pub = ros.publisher(Twist, "cmd_vel")
    ros.wait_for_subscribers(pub)
    tw = Twist()
    tw.linear.x = 0.1  # 2 rad/s at r = 0.05 m
    js.clear()

    def moving():
        pub.publish(tw)
        return js.messages and all(v > 1.5 for v in js.messages[-1].velocity)

    wait_until(moving, 5.0, interval=0.05, message="wheels never reached speed")
    assert js.messages[-1].name == ["front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel"]
    # stale cmd_vel -> the bridge stops the wheels
    wait_until(
        lambda: js.messages and all(abs(v) < 0.3 for v in js.messages[-1].velocity),
        5.0,
        message="wheels did not stop after cmd_vel went stale",
    )


def test_reconnect_and_parameter_refusal(ros, fake, bridge):
    diag = ros.collector(DiagnosticArray, "diagnostics")
    diag.wait_for(predicate=lambda d: link_status(d).message == "connected", timeout=10)
    opened = fake.links_opened
    fake.drop_link(1.0)
    d = diag.wait_for(predicate=lambda d: link_status(d).level == DiagnosticStatus.ERROR, timeout=10)[-1]
    assert "disconnected" in link_status(d).message
    mags = ros.collector(MagnetState, "magnet_state")
    diag.clear()
    d = diag.wait_for(predicate=lambda d: link_status(d).message == "connected", timeout=10)[-1]
    assert fake.links_opened == opened + 1
    vals = {kv.key: kv.value for kv in link_status(d).values}
    assert int(vals["disconnects"]) >= 1
    mags.wait_for(predicate=lambda m: m.fault == "", timeout=5)

    cli = ros.client(SetParameters, "arduino_bridge/set_parameters")

    def set_param(name, value: float):
        prm = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
        return ros.call(cli, SetParameters.Request(parameters=[prm])).results[0]

    r = set_param("wheel_radius", -1.0)
    assert not r.successful
    r = set_param("wheel_refresh_period", 0.5)  # would starve the firmware watchdog
    assert not r.successful and r.reason
    r = set_param("track_width", 0.35)
    assert r.successful
    # magnet gains reach the firmware (PARAM_SET) on change; an out-of-range one is refused
    assert not set_param("magnet_kp", -5.0).successful
    assert set_param("magnet_kp", 55.0).successful
    wait_until(lambda: fake.fw.gains.kp == 55.0, 5.0, message="gain never reached the firmware")
    assert fake.fw.gains.ki == 10.0
    # a faster diagnostics period takes effect at once
    r = set_param("diagnostics_period", 0.2)
    assert r.successful
    diag.clear()
    t0 = time.monotonic()
    diag.wait_for(count=5, timeout=5)
    assert time.monotonic() - t0 < 3.0
    assert bridge.alive()


def test_bridge_drives_the_real_firmware_in_simavr(ros, launch_node, tmp_path):
    """The same node against the firmware ELF in simavr, served by the CLI as a user would."""
    import signal
    import subprocess
    import sys

    from ara_magnet.simavr_arduino import default_elf

    link = tmp_path / "sim_arduino"
    cli = subprocess.Popen(
        [str(Path(sys.executable).parent / "ara-fake-arduino"), "--link", str(link), "--simavr", str(default_elf())],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        wait_until(lambda: link.exists(), 10.0, message="simavr link never appeared")
        node = launch_node("arduino_bridge", params_file=str(CONFIG), params={"port": str(link)})
        mags = ros.collector(MagnetState, "magnet_state")
        mags.wait_for(count=2, timeout=10)
        res = call_mode(ros, MagnetState.REAR, MagnetState.UNTOUCHED)
        assert res.success, f"{res.message}\n{node.output()}"
        assert abs(sum(res.state.distance_mm) / 2 - 1.0) <= 0.05
        res = call_mode(ros, MagnetState.REAR, MagnetState.TOUCHED)
        assert res.success and res.state.mode == MagnetState.TOUCHED
    finally:
        cli.send_signal(signal.SIGTERM)
        cli.wait(timeout=10)


# ---- the bridge outlives its fake Arduino (issue 4 follow-up) --------------------------------------
def start_fake_cli(link: Path, *extra: str):
    import subprocess
    import sys

    proc = subprocess.Popen(
        [str(Path(sys.executable).parent / "ara-fake-arduino"), "--link", str(link), *extra],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
    )
    return proc


def diag_values(d: DiagnosticArray) -> dict:
    return {kv.key: kv.value for kv in link_status(d).values}


def test_bridge_follows_the_fake_across_kill_term_and_a_fast_restart(ros, launch_node, tmp_path):
    """One bridge, four fakes on one link: kill -9, SIGTERM, and a replacement that takes over the
    link while the old fake is frozen (its pty open: no hang-up to notice). Each time telemetry
    comes back from the *new* fake (told apart by which foot is off the steel) and diagnostics
    report the loss and the recovery; while down, set_magnet_mode fails with the reason."""
    import signal

    link = tmp_path / "arduino"
    procs = [start_fake_cli(link)]
    try:
        wait_until(link.exists, 15.0, message="fake never served")
        mags = ros.collector(MagnetState, "magnet_state", 50)
        diag = ros.collector(DiagnosticArray, "diagnostics", 50)
        launch_node(
            "arduino_bridge",
            params_file=str(CONFIG),
            params={"port": str(link), "reconnect_backoff_max": 0.4, "link_liveness_periods": 90.0},
        )  # 1.44 s

        def streaming(front_on: bool, rear_on: bool, timeout=15.0):
            mags.clear()
            for foot, on in ((0, front_on), (1, rear_on)):
                mags.wait_for(
                    predicate=lambda m, f=foot, o=on: m.foot == f and m.on_surface == o and m.fault == "",
                    timeout=timeout,
                )

        def lost(*reasons: str):
            d = diag.wait_for(predicate=lambda d: link_status(d).level == DiagnosticStatus.ERROR, timeout=10)[-1]
            assert any(r in link_status(d).message for r in reasons), link_status(d).message
            mags.wait_for(predicate=lambda m: m.fault.endswith("link lost") and m.mode == MagnetState.FAULT, timeout=5)

        def recovered(reasons: tuple[str, ...], disconnects: int):
            d = diag.wait_for(
                predicate=lambda d: (
                    link_status(d).message == "connected" and int(diag_values(d)["disconnects"]) == disconnects
                ),
                timeout=15,
            )[-1]
            vals = diag_values(d)
            assert any(r in vals["last_loss"] for r in reasons) and float(vals["last_outage_s"]) > 0, vals
            assert vals["device"].startswith("/dev/pts/")
            return vals["device"]

        streaming(True, True)

        # 1. kill -9: the pty closes, the link is left behind (stale).
        procs[0].kill()
        procs[0].wait(5)
        diag.clear()
        lost("hung up")
        res = call_mode(ros, MagnetState.FRONT, MagnetState.UNTOUCHED, timeout_s=2.0)
        assert not res.success and res.message.startswith("link down"), res.message
        res = call_mode(ros, MagnetState.FRONT, MagnetState.TOUCHED, timeout_s=2.0)
        assert not res.success and res.message.startswith("link down"), res.message
        procs.append(start_fake_cli(link, "--off-surface", "1"))
        streaming(True, False)
        recovered(("hung up",), 1)
        # the host interlock judges the new fake: its rear foot hangs over nothing
        res = call_mode(ros, MagnetState.FRONT, MagnetState.UNTOUCHED)
        assert not res.success and "interlock (host)" in res.message, res.message

        # 2. SIGTERM: the fake removes the link and closes its pty (whichever the bridge sees first).
        diag.clear()
        procs[1].send_signal(signal.SIGTERM)
        procs[1].wait(10)
        lost("hung up", "vanished")
        procs.append(start_fake_cli(link, "--off-surface", "0"))
        streaming(False, True)
        recovered(("hung up", "vanished"), 2)

        # 3. A new fake takes the link over before the old one is gone (a fast restart, an
        # orphaned simulator): the old pty stays open and keeps streaming, there is no hang-up to
        # notice. The bridge used to stay on the old fake for good; it must follow the link.
        diag.clear()
        procs.append(start_fake_cli(link))
        streaming(True, True)
        new_dev = recovered(("now names another device",), 3)
        assert new_dev == os.readlink(link)
        assert procs[2].poll() is None  # the old fake still serves its own pty
        # 4. The new fake freezes (SIGSTOP: its pty open, nothing sent): the liveness rule drops
        # the link after link_liveness_periods telemetry periods and it comes back with the fake.
        diag.clear()
        os.kill(procs[3].pid, signal.SIGSTOP)
        lost("no valid frame")
        res = call_mode(ros, MagnetState.REAR, MagnetState.UNTOUCHED, timeout_s=2.0)
        assert not res.success and res.message.startswith("link down"), res.message
        os.kill(procs[3].pid, signal.SIGCONT)
        streaming(True, True)
        assert recovered(("no valid frame",), 4) == new_dev
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(5)
