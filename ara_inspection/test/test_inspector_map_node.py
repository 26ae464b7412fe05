"""The inspector node on registered (image, organized cloud) pairs over DDS: steel-only inspection,
the latched defect map and its markers, refused frames counted, GeoJSON/CSV written on request."""

import json

import numpy as np
import pytest
from ara_harness import wait_until
from ara_msgs.msg import DefectMap, DefectSummary
from ara_sim.camera import VirtualRgbdCamera
from ara_sim.geometry import extrinsic_transform
from ara_sim.world import load_world, resolve_world
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image, PointCloud2, PointField
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from ara_inspection.sim_survey import MISSION_CAMERA, drive_poses, on_steel_of, truth_patches

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _stamp(msg, t):
    msg.header.stamp.sec = int(t)
    msg.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
    return msg


def _image(rgb, t):
    m = Image(height=rgb.shape[0], width=rgb.shape[1], encoding="rgb8", step=rgb.shape[1] * 3)
    m.header.frame_id = "camera_depth_optical_frame"
    m.data = np.ascontiguousarray(rgb).tobytes()
    return _stamp(m, t)


def _cloud(xyz, t, organized=True):
    h, w = xyz.shape[:2]
    rec = np.zeros((h, w, 4), np.float32)  # point_step 16 (x, y, z, padding), as ara_sim packs it
    rec[..., :3] = xyz
    m = PointCloud2(
        height=h if organized else 1,
        width=w if organized else h * w,
        point_step=16,
        row_step=16 * (w if organized else h * w),
        is_bigendian=False,
        is_dense=False,
    )
    m.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, n in enumerate("xyz")]
    m.header.frame_id = "camera_depth_optical_frame"
    m.data = rec.tobytes()
    return _stamp(m, t)


def _odom(T, t):
    from ara_common.transforms import matrix_to_pose

    p, q = matrix_to_pose(T)
    o = Odometry()
    o.header.frame_id = "odom"
    o.pose.pose.position.x, o.pose.pose.position.y, o.pose.pose.position.z = (float(v) for v in p)
    (o.pose.pose.orientation.x, o.pose.pose.orientation.y, o.pose.pose.orientation.z, o.pose.pose.orientation.w) = (
        float(v) for v in q
    )
    return _stamp(o, t)


@pytest.fixture(scope="module")
def scene():
    w = load_world(resolve_world("two_slabs"))  # its start pose is the world origin: odom = world
    cam = VirtualRgbdCamera(w)
    T_bc = extrinsic_transform(*MISSION_CAMERA)
    rng = np.random.default_rng(5)
    frames = [(T, cam.render(T @ T_bc, rng)) for T in drive_poses(w, 0.5, 0.8, 0.1)]
    k = cam.intrinsics
    info = CameraInfo(width=k.width, height=k.height)
    info.k = [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0]
    return w, frames, info


def test_registered_frames_build_the_defect_map(ros, launch_node, scene, tmp_path):
    w, frames, info = scene
    t_q = list(MISSION_CAMERA[1])
    proc = launch_node(
        "inspector",
        params={
            "log_dir": str(tmp_path / "log"),
            "camera_to_base.translation": list(MISSION_CAMERA[0]),
            "camera_to_base.rotation": t_q,
            "map.publish_period_s": 0.0,
        },
        timeout=60,  # torch and the model load slowly on a loaded machine
    )
    pubs = {
        "image": ros.publisher(Image, "image"),
        "points": ros.publisher(PointCloud2, "points"),
        "odom": ros.publisher(Odometry, "odom", qos=50),
        "info": ros.publisher(CameraInfo, "camera_info"),
    }
    summaries = ros.collector(DefectSummary, "defect_summary")
    maps = ros.collector(DefectMap, "defect_map", qos=LATCHED)
    markers = ros.collector(MarkerArray, "defect_markers", qos=LATCHED)
    for p in pubs.values():
        ros.wait_for_subscribers(p)
    summaries.wait_for_publishers()

    # No camera_info yet: the first pair is refused, and says why.
    t = 50.0
    pubs["odom"].publish(_odom(frames[0][0], t - 0.05))
    pubs["odom"].publish(_odom(frames[0][0], t + 0.05))
    pubs["points"].publish(_cloud(frames[0][1].xyz, t))
    pubs["image"].publish(_image(frames[0][1].rgb, t))
    wait_until(lambda: "no camera_info" in proc.output(), 20, message=proc.output())
    pubs["info"].publish(info)
    wait_until(lambda: "no camera_info" in proc.output(), 5)

    # An image whose cloud never comes is refused once a later pair is formed.
    pubs["image"].publish(_image(frames[0][1].rgb, 60.0))
    for i, (T, f) in enumerate(frames):
        t = 61.0 + i
        pubs["info"].publish(info)
        for dt in (-0.1, 0.0, 0.1):
            pubs["odom"].publish(_odom(T, t + dt))
        pubs["points"].publish(_cloud(f.xyz, t + 0.01))  # the depth's stamp a little off the image's
        pubs["image"].publish(_image(f.rgb, t))
        summaries.wait_for(1 + i, timeout=60)  # paced: the node inspects every frame
    last = wait_until(
        lambda: maps.messages and maps.messages[-1].frames_used >= len(frames) and maps.messages[-1],
        30,
        message="no defect map with every frame",
    )
    assert last.header.frame_id == "odom"
    assert last.frames_refused >= 2  # the pair without camera_info, the image without a cloud
    assert "had no cloud within" in proc.output()
    assert last.inspected_area_m2 > 0.3
    on_steel = on_steel_of(w)
    truth = {p.name: np.asarray(p.ring).mean(axis=0) for p in truth_patches(w)}
    assert last.defects
    for d in last.defects:
        c = np.array([d.centroid.x, d.centroid.y, d.centroid.z])
        assert on_steel(c[None])[0], f"defect {d.id} at {c} is not on the steel"
        near = min(np.linalg.norm(c - v) for v in truth.values())
        assert near < 0.06, f"defect {d.id} at {c} matches no painted patch"
        assert d.views >= 1 and 0.0 < d.mean_probability <= 1.0 and d.area_cm2 > 1.0
        assert len(d.outline) >= 3
    quad = truth["floor.rust[0]"]  # the floor's quadrilateral, 241 cm2
    big = min(last.defects, key=lambda d: np.linalg.norm(np.array([d.centroid.x, d.centroid.y, d.centroid.z]) - quad))
    assert big.area_cm2 == pytest.approx(241.0, rel=0.25)
    assert big.views >= 2 and big.last_seen.sec > big.first_seen.sec  # (out of view under the robot after x = 0.6)
    # only steel is inspected: the overlay's non-steel is dimmed, the summary's mask has no rust there
    s = summaries.messages[-1]
    assert 0.0 <= s.defect_fraction < 0.5

    arr = wait_until(
        lambda: (
            markers.messages and len(markers.messages[-1].markers) == 1 + 2 * len(last.defects) and markers.messages[-1]
        ),
        20,
    )
    assert arr.markers[0].action == Marker.DELETEALL
    lines = [m for m in arr.markers if m.type == Marker.LINE_STRIP]
    assert sorted(m.id for m in lines) == sorted(d.id for d in last.defects)

    cli = ros.client(Trigger, "save_defect_map")
    res = ros.call(cli, Trigger.Request(), timeout=20)
    assert res.success, res.message
    gj = json.loads((tmp_path / "log" / "defects.geojson").read_text())
    assert gj["type"] == "FeatureCollection" and gj["frame_id"] == "odom"
    assert len(gj["features"]) == len(maps.messages[-1].defects)
    ring = gj["features"][0]["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1] and len(ring[0]) == 3
    rows = (tmp_path / "log" / "defects.csv").read_text().splitlines()
    assert rows[0].startswith("id,surface,area_cm2") and len(rows) == 1 + len(gj["features"])

    # an unorganized cloud is refused clearly, and the node goes on
    pubs["points"].publish(_cloud(frames[0][1].xyz, 90.0, organized=False))
    pubs["image"].publish(_image(frames[0][1].rgb, 90.0))
    wait_until(lambda: "not organized" in proc.output(), 20, message=proc.output())
    assert proc.alive()
