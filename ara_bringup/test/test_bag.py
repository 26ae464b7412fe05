"""rosbag2 mcap writing / reading through rosbags, the shipped sample bag, re-stamping."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ara_bringup.bag import (
    BagError,
    BagWriter,
    bag_info,
    has_header,
    header_stamp_ns,
    read_messages,
    restamp,
    typestore,
)
from ara_bringup.sample_bag import FRAME, TOPIC, make_sample_bag

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "sample_bag"


def _odom(ts, t_ns, x):
    Odometry = ts.types["nav_msgs/msg/Odometry"]
    H = ts.types["std_msgs/msg/Header"]
    T = ts.types["builtin_interfaces/msg/Time"]
    P = ts.types["geometry_msgs/msg/Point"]
    Q = ts.types["geometry_msgs/msg/Quaternion"]
    Pose = ts.types["geometry_msgs/msg/Pose"]
    PwC = ts.types["geometry_msgs/msg/PoseWithCovariance"]
    V = ts.types["geometry_msgs/msg/Vector3"]
    Tw = ts.types["geometry_msgs/msg/Twist"]
    TwC = ts.types["geometry_msgs/msg/TwistWithCovariance"]
    return Odometry(
        header=H(stamp=T(sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id="odom"),
        child_frame_id="base_link",
        pose=PwC(
            pose=Pose(position=P(x=x, y=0.0, z=0.0), orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0)), covariance=np.zeros(36)
        ),
        twist=TwC(twist=Tw(linear=V(x=0.0, y=0.0, z=0.0), angular=V(x=0.0, y=0.0, z=0.0)), covariance=np.zeros(36)),
    )


def test_roundtrip_keeps_order_types_and_bytes(tmp_path):
    ts = typestore()
    out = tmp_path / "bag"
    sent = []
    with BagWriter(out) as w:
        for i in range(5):
            t = 10**18 + i * 10**8
            msg = _odom(ts, t, float(i))
            w.write_message("/odom", "nav_msgs/msg/Odometry", t, msg)
            sent.append(bytes(ts.serialize_cdr(msg, "nav_msgs/msg/Odometry")))
    info = bag_info(out)
    assert info.topics == {"/odom": ("nav_msgs/msg/Odometry", 5)}
    assert info.duration_s == pytest.approx(0.4)
    assert (out / "metadata.yaml").is_file() and list(out.glob("*.mcap"))
    got = list(read_messages(out))
    assert [m.data for m in got] == sent
    assert [ts.deserialize_cdr(m.data, m.msgtype).pose.pose.position.x for m in got] == [0.0, 1.0, 2.0, 3.0, 4.0]
    # start offset skips the first messages
    assert len(list(read_messages(out, start_offset_s=0.25))) == 2


def test_ara_msgs_types_are_known_and_recordable(tmp_path):
    ts = typestore()
    for t in ("ara_msgs/msg/RobotMode", "ara_msgs/msg/SurfaceAssessment", "ara_msgs/msg/MagnetState"):
        assert t in ts.types and has_header(t)
    with BagWriter(tmp_path / "b") as w:
        w.add_topic("/robot_mode", "ara_msgs/msg/RobotMode")
    assert bag_info(tmp_path / "b").topics["/robot_mode"][0] == "ara_msgs/msg/RobotMode"


def test_restamp_patches_only_the_header_stamp():
    ts = typestore()
    data = bytes(ts.serialize_cdr(_odom(ts, 5 * 10**9 + 7, 1.5), "nav_msgs/msg/Odometry"))
    assert header_stamp_ns(data) == 5 * 10**9 + 7
    new = restamp(data, 1_800_000_000_123_456_789)
    assert header_stamp_ns(new) == 1_800_000_000_123_456_789 and len(new) == len(data)
    msg = ts.deserialize_cdr(new, "nav_msgs/msg/Odometry")
    assert msg.header.frame_id == "odom" and msg.pose.pose.position.x == 1.5
    assert not has_header("geometry_msgs/msg/Twist") and has_header("sensor_msgs/msg/PointCloud2")
    with pytest.raises(BagError):
        restamp(b"\x00\x01\x00\x00", 0)


def test_shipped_sample_bag_looks_like_the_lab_robot():
    assert SAMPLE.is_dir(), "the sample bag must ship in ara_bringup/data/sample_bag"
    size = sum(f.stat().st_size for f in SAMPLE.iterdir())
    assert size < 20 * 2**20
    info = bag_info(SAMPLE)
    assert info.topics == {TOPIC: ("sensor_msgs/msg/PointCloud2", 35)}
    ts = typestore()
    first = next(read_messages(SAMPLE))
    cloud = ts.deserialize_cdr(first.data, first.msgtype)
    assert cloud.header.frame_id == FRAME
    assert [f.name for f in cloud.fields] == ["x", "y", "z"] and all(f.datatype == 7 for f in cloud.fields)
    pts = np.frombuffer(cloud.data.tobytes(), dtype=np.float32).reshape(-1, 3)
    assert len(pts) == cloud.width * cloud.height > 5000 and np.isfinite(pts).all()
    assert 0.45 < pts[:, 2].min() and pts[:, 2].max() < 0.8  # depths of a camera ~0.6 m off the steel


def test_organized_xyzrgb_variant(tmp_path):
    out = make_sample_bag(tmp_path / "org", mobile_s=0.4, step_s=0.2, organized=True, rgb=True)
    ts = typestore()
    cloud = ts.deserialize_cdr(next(read_messages(out)).data, "sensor_msgs/msg/PointCloud2")
    assert (cloud.height, cloud.width) == (165, 220) and not cloud.is_dense
    assert [f.name for f in cloud.fields] == ["x", "y", "z", "rgb"] and cloud.point_step == 16


def test_bad_bags_raise_bag_error(tmp_path):
    with pytest.raises(BagError, match="not a rosbag2"):
        bag_info(tmp_path)
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "metadata.yaml").write_text("rosbag2_bagfile_information: {version: 8}\n")
    with pytest.raises(BagError, match="cannot open"):
        bag_info(broken)
    with pytest.raises(BagError, match="already exists"):
        BagWriter(broken)
    with pytest.raises(BagError, match="not in"):
        list(read_messages(SAMPLE, topics=["/nope"]))
    with BagWriter(tmp_path / "x") as w:
        with pytest.raises(BagError, match="unknown message type"):
            w.add_topic("/a", "nope_msgs/msg/Nope")
        with pytest.raises(BagError, match="not added"):
            w.write("/b", 0, b"")
