"""ara-replay and ara-record as their own processes, over DDS."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import PointCloud2

from ara_bringup.bag import bag_info, read_messages, typestore
from ara_bringup.sample_bag import FRAME, TOPIC, make_sample_bag
from ara_harness import wait_until
from ara_msgs.msg import RobotMode

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "sample_bag"


def _stamp(m) -> float:
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def test_replay_waits_for_a_subscriber_and_keeps_timing(ros, launch_node):
    # The player starts first; the subscriber only later: no frame may be lost.
    proc = launch_node(
        "ara-replay", args=[str(SAMPLE), "--remap", f"{TOPIC}:=/rp1/points", "--rate", "2", "--wait", "30"], wait=False
    )
    wait_until(lambda: "-> /rp1/points" in proc.output(), 20, message=proc.output())
    time.sleep(0.5)  # the player is already waiting here: the collector arrives late on purpose
    col = ros.collector(PointCloud2, "/rp1/points", 10)
    msgs = col.wait_for(35, timeout=30)
    wait_until(lambda: not proc.alive(), 10)
    assert proc.proc.returncode == 0 and "done: 35 messages" in proc.output()
    assert all(m.header.frame_id == FRAME for m in msgs)
    stamps = np.array([_stamp(m) for m in msgs])
    assert abs(stamps[-1] - time.time()) < 10  # re-stamped to the publish time, not 2023
    gaps = np.diff(stamps)
    assert np.all(gaps > 0)
    assert 0.05 < np.median(gaps) < 0.15  # recorded every 0.2 s, played at rate 2
    assert "/ 6.80 s" in proc.output()  # progress lines


def test_replay_topics_offset_keep_stamps(ros, launch_node):
    col = ros.collector(PointCloud2, "/rp2/points", 10)
    proc = launch_node(
        "ara-replay",
        args=[
            str(SAMPLE),
            "--topics",
            TOPIC,
            "--remap",
            f"{TOPIC}:=/rp2/points",
            "--start-offset",
            "3.0",
            "--rate",
            "5",
            "--keep-stamps",
        ],
        wait=False,
    )
    msgs = col.wait_for(20, timeout=30)
    wait_until(lambda: not proc.alive(), 10)
    assert len(col.messages) == 20  # frames at 3.0 .. 6.8 s
    assert _stamp(msgs[0]) == 1_700_000_003.0  # the recorded stamps, kept


def test_lab_bag_organized_xyzrgb_replays_into_a_namespace_with_one_remap(ros, launch_node, tmp_path):
    bag = make_sample_bag(tmp_path / "lab", mobile_s=0.4, step_s=0.4, organized=True, rgb=True)
    col = ros.collector(PointCloud2, "/ara1/points", 10)
    launch_node("ara-replay", args=[str(bag), "--namespace", "/ara1", "--remap", f"{TOPIC}:=points"], wait=False)
    msgs = col.wait_for(4, timeout=30)
    m = msgs[0]
    assert (m.height, m.width) == (165, 220) and [f.name for f in m.fields] == ["x", "y", "z", "rgb"]


def test_replay_refuses_bad_options(launch_node, tmp_path):
    for args in (
        [str(tmp_path)],
        [str(SAMPLE), "--topics", "/nope"],
        [str(SAMPLE), "--remap", "/nope:=x"],
        [str(SAMPLE), "--start-offset", "99"],
    ):
        p = launch_node("ara-replay", args=args, wait=False)
        wait_until(lambda p=p: not p.alive(), 20)
        assert p.proc.returncode == 2 and "ara-replay:" in p.output(), p.output()


def test_record_writes_a_readable_mcap_bag_including_latched_topics(ros, launch_node, tmp_path):
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    mode_pub = ros.publisher(RobotMode, "/rec/robot_mode", latched)
    mode = RobotMode(state=RobotMode.HOLD, state_name="HOLD", event="stale_input", reason="test")
    mode_pub.publish(mode)  # published once, before the recorder exists
    odom_pub = ros.publisher(Odometry, "/rec/odom", 10)
    out = tmp_path / "rec_bag"
    proc = launch_node(
        "ara-record",
        args=[str(out), "--namespace", "/rec", "--topics", "odom", "robot_mode", "--duration", "4"],
        wait=False,
    )
    wait_until(lambda: "recording /rec/odom" in proc.output(), 20, message=proc.output())
    odom = Odometry()
    odom.header.frame_id = "odom"
    for i in range(20):
        odom.pose.pose.position.x = float(i)
        odom_pub.publish(odom)
        time.sleep(0.05)
    wait_until(lambda: not proc.alive(), 20, message=proc.output())
    assert proc.proc.returncode == 0, proc.output()
    info = bag_info(out)
    assert info.storage == "mcap" or list(out.glob("*.mcap"))
    assert info.topics["/rec/odom"] == ("nav_msgs/msg/Odometry", 20)
    assert info.topics["/rec/robot_mode"] == ("ara_msgs/msg/RobotMode", 1)
    ts = typestore()
    xs = [ts.deserialize_cdr(m.data, m.msgtype).pose.pose.position.x for m in read_messages(out, ["/rec/odom"])]
    assert xs == [float(i) for i in range(20)]
    rm = next(read_messages(out, ["/rec/robot_mode"]))
    assert ts.deserialize_cdr(rm.data, rm.msgtype).state_name == "HOLD"
