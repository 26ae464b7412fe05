"""The live view over a real WebSocket: a Foxglove client connects to the live_view node, subscribes
to every channel it advertises and receives each one while the suite's topics are published."""

import json
import re
import struct
import threading

import numpy as np
import pytest
from ara_harness import wait_until
from geometry_msgs.msg import Point
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, PointCloud2, PointField
from visualization_msgs.msg import Marker, MarkerArray
from websockets.sync.client import connect

from ara_inspection import live_view as lv

CHANNELS = {
    "/camera/image": "foxglove.RawImage",
    "/inspection/overlay": "foxglove.RawImage",
    "/points": "foxglove.PointCloud",
    "/assessment": "foxglove.SceneUpdate",
    "/planned_path": "foxglove.SceneUpdate",
    "/defect_map": "foxglove.SceneUpdate",
    "/robot": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransforms",
}
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _image(t):
    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[10:20, 10:30] = (200, 60, 20)
    m = Image(height=48, width=64, encoding="rgb8", step=192, data=rgb.tobytes())
    m.header.frame_id = "camera_depth_optical_frame"
    m.header.stamp.sec = t
    return m


def _cloud(t):
    h, w = 24, 32
    xyz = np.zeros((h, w, 4), np.float32)
    xyz[..., 2] = 0.7
    xyz[:4] = np.nan  # no return
    m = PointCloud2(height=h, width=w, point_step=16, row_step=16 * w, is_dense=False, data=xyz.tobytes())
    m.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, n in enumerate("xyz")]
    m.header.frame_id = "camera_depth_optical_frame"
    m.header.stamp.sec = t
    return m


def _markers(frame, ns, kind):
    m = Marker(ns=ns, id=1, type=kind, action=Marker.ADD)
    m.header.frame_id = frame
    m.points = [Point(x=0.0, y=0.0, z=0.0), Point(x=0.1, y=0.0, z=0.0), Point(x=0.1, y=0.1, z=0.0)]
    m.scale.x = m.scale.y = m.scale.z = 0.01
    m.color.r = m.color.a = 1.0
    m.pose.orientation.w = 1.0
    m.text = "#1 12 cm2"
    return MarkerArray(markers=[Marker(action=Marker.DELETEALL), m])


def test_converters_build_foxglove_messages():
    # foxglove messages expose only encode(): check through the encoded (protobuf) sizes and text
    pc = lv.point_cloud(np.array([[0, 0, 1], [np.nan, 0, 0], [1, 2, 3]], np.float32), 1.5, "cam")
    one = lv.point_cloud(np.array([[0, 0, 1]], np.float32), 1.5, "cam")
    assert len(pc.encode()) - len(one.encode()) == 12  # the NaN point is dropped, 12 bytes a point
    big = lv.point_cloud(np.random.default_rng(0).random((1000, 3)), 0.0, "cam", max_points=100)
    assert len(big.encode()) < len(one.encode()) + 100 * 12 + 8
    scene = lv.markers_scene(_markers("odom", "defect_outlines", Marker.LINE_STRIP), 2.0).encode()
    assert b"defect_outlines/1" in scene
    text = lv.markers_scene(_markers("odom", "labels", Marker.TEXT_VIEW_FACING), 2.0).encode()
    assert b"#1 12 cm2" in text
    assert b"robot" in lv.robot_scene(0.0).encode()
    for kind in (
        Marker.CUBE_LIST,
        Marker.SPHERE_LIST,
        Marker.POINTS,
        Marker.ARROW,
        Marker.SPHERE,
        Marker.CUBE,
        Marker.LINE_LIST,
    ):
        assert b"k/1" in lv.markers_scene(_markers("base_link", "k", kind), 1.0).encode()
    empty = lv.markers_scene(MarkerArray(markers=[Marker(action=Marker.DELETEALL)]), 0.0)
    assert b"defect" not in empty.encode()


@pytest.fixture
def viewer_port(launch_node):
    proc = launch_node("live_view", params={"port": 0}, timeout=60)
    text = wait_until(lambda: re.search(r"ws://127\.0\.0\.1:(\d+)", proc.output()), 30, message=proc.output())
    return proc, int(text.group(1))


def test_a_websocket_client_receives_every_channel(ros, viewer_port):
    proc, port = viewer_port
    pubs = {
        "image": ros.publisher(Image, "image"),
        "overlay": ros.publisher(Image, "defect_overlay"),
        "points": ros.publisher(PointCloud2, "points"),
        "odom": ros.publisher(Odometry, "odom"),
        "assess": ros.publisher(MarkerArray, "surface_markers"),
        "path": ros.publisher(MarkerArray, "planned_path_markers"),
        "defects": ros.publisher(MarkerArray, "defect_markers", qos=LATCHED),
    }
    for p in pubs.values():
        ros.wait_for_subscribers(p)
    pubs["defects"].publish(_markers("odom", "defect_outlines", Marker.LINE_STRIP))

    received: dict[int, int] = {}
    channels: dict[str, dict] = {}
    stop = threading.Event()
    with connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], open_timeout=30) as ws:
        info = json.loads(ws.recv(timeout=30))
        assert info["op"] == "serverInfo"

        def read_adverts():
            while set(channels) < set(CHANNELS):
                msg = ws.recv(timeout=30)
                if isinstance(msg, str):
                    doc = json.loads(msg)
                    if doc["op"] == "advertise":
                        for c in doc["channels"]:
                            channels[c["topic"]] = c

        read_adverts()
        for topic, schema in CHANNELS.items():
            assert channels[topic]["schemaName"] == schema
        subs = [{"id": i, "channelId": channels[t]["id"]} for i, t in enumerate(CHANNELS)]
        ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

        def publish_loop():  # the suite keeps publishing, as it does on the robot
            k = 0
            while not stop.is_set():
                k += 1
                pubs["image"].publish(_image(k))
                pubs["overlay"].publish(_image(k))
                pubs["points"].publish(_cloud(k))
                o = Odometry()
                o.header.frame_id, o.child_frame_id = "odom", "base_link"
                o.pose.pose.orientation.w = 1.0
                pubs["odom"].publish(o)
                pubs["assess"].publish(_markers("base_link", "plane", Marker.CUBE_LIST))
                pubs["path"].publish(_markers("base_link", "path", Marker.LINE_STRIP))
                stop.wait(0.3)

        th = threading.Thread(target=publish_loop, daemon=True)
        th.start()
        try:

            def all_received():
                msg = ws.recv(timeout=30)
                if isinstance(msg, bytes) and msg[0] == 0x01:  # message data: op, subscription id, time, payload
                    sub_id, _t = struct.unpack_from("<IQ", msg, 1)
                    received[sub_id] = received.get(sub_id, 0) + 1
                return len(received) == len(CHANNELS)

            wait_until(
                all_received,
                60,
                interval=0.0,
                message=f"received {sorted(received)} of {len(CHANNELS)}: {proc.output()[-2000:]}",
            )
        finally:
            stop.set()
            th.join(5)
    assert proc.alive()


def test_a_bad_port_stops_the_node_with_a_clear_error(launch_node):
    proc = launch_node("live_view", params={"port": 70000}, wait=False)
    wait_until(lambda: not proc.alive(), 60, message="live_view kept running with port 70000")
    assert proc.proc.returncode != 0
    assert "port" in proc.output()
