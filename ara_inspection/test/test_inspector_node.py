"""The inspector node over DDS, as its own process (harness fixtures ``ros`` and ``launch_node``).

These run it on whole images (``require_depth: false``); test_inspector_map_node.py runs it on
registered image + depth pairs and checks the defect map."""

import csv
from pathlib import Path

import numpy as np
import pytest
from ara_harness import wait_until
from ara_inspection_testutil import ASBIR
from ara_msgs.msg import DefectSummary
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import Image

from ara_inspection.corrosion_data import list_images, read_image
from ara_inspection.synthetic_corrosion import SyntheticConfig, generate_sample

CONFIG = Path(__file__).resolve().parents[1] / "config" / "inspector.yaml"


def _image_msg(rgb: np.ndarray, stamp_s: float, encoding: str = "bgr8") -> Image:
    msg = Image()
    msg.header.stamp.sec = int(stamp_s)
    msg.header.stamp.nanosec = int(round((stamp_s - int(stamp_s)) * 1e9))
    msg.header.frame_id = "camera_link"
    msg.height, msg.width = rgb.shape[:2]
    msg.encoding = encoding
    arr = rgb[..., ::-1] if encoding == "bgr8" else rgb
    msg.step = msg.width * (arr.shape[2] if arr.ndim == 3 else 1)
    msg.data = np.ascontiguousarray(arr).tobytes()
    return msg


def _odom(t: float, x: float) -> Odometry:
    o = Odometry()
    o.header.frame_id = "odom"
    o.header.stamp.sec = int(t)
    o.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
    o.pose.pose.position.x = x
    o.pose.pose.orientation.w = 1.0
    return o


def _stamp(h) -> float:
    return h.stamp.sec + h.stamp.nanosec * 1e-9


def _test_frame() -> np.ndarray:
    if ASBIR.is_dir():
        return read_image(list_images(ASBIR / "images")[112])  # a heavy-rust close-up
    img, _ = generate_sample(np.random.default_rng(0), SyntheticConfig(size=(640, 480)))
    return img


@pytest.fixture
def io(ros):
    pubs = {"image": ros.publisher(Image, "image"), "odom": ros.publisher(Odometry, "odom", qos=50)}
    cols = {
        "summary": ros.collector(DefectSummary, "defect_summary"),
        "mask": ros.collector(Image, "defect_mask"),
        "overlay": ros.collector(Image, "defect_overlay"),
    }
    return pubs, cols


def _connect(ros, pubs, cols):
    ros.wait_for_subscribers(pubs["image"])
    ros.wait_for_subscribers(pubs["odom"])
    for c in cols.values():
        c.wait_for_publishers()
        c.clear()


def test_inspector_publishes_mask_overlay_and_summary_with_capture_pose(ros, launch_node, io, tmp_path):
    pubs, cols = io
    launch_node(
        "inspector", params_file=CONFIG, params={"log_dir": str(tmp_path / "log"), "require_depth": False}, timeout=60
    )
    _connect(ros, pubs, cols)
    t0 = 1000.0
    for k in range(11):  # odometry at 10 Hz, x = 0.1 m per sample
        pubs["odom"].publish(_odom(t0 + 0.1 * k, 0.1 * k))
    img = _test_frame()
    t_img = t0 + 0.55  # between two odometry samples: x = 0.55 m
    pubs["image"].publish(_image_msg(img, t_img, "bgr8"))
    summary = cols["summary"].wait_for(1, timeout=20)[0]
    mask = cols["mask"].wait_for(1, timeout=10)[0]
    overlay = cols["overlay"].wait_for(1, timeout=10)[0]

    assert _stamp(summary.header) == pytest.approx(t_img, abs=1e-6)
    assert summary.header.frame_id == "camera_link"
    assert summary.robot_pose_valid
    assert summary.robot_pose.header.frame_id == "odom"
    assert summary.robot_pose.pose.position.x == pytest.approx(0.55, abs=1e-6)
    assert summary.inference_ms > 0

    assert mask.encoding == "mono8" and (mask.height, mask.width) == img.shape[:2]
    m = np.frombuffer(mask.data, np.uint8).reshape(mask.height, mask.width)
    assert set(np.unique(m).tolist()) <= {0, 255}
    assert summary.defect_fraction == pytest.approx(np.count_nonzero(m) / m.size, abs=1e-6)
    assert sum(r.area_px for r in summary.regions) <= np.count_nonzero(m)
    assert overlay.encoding == "rgb8" and (overlay.height, overlay.width) == img.shape[:2]
    if ASBIR.is_dir():
        assert summary.defect_fraction > 0.1 and summary.regions  # a heavy-rust close-up is found

    # an image long after the last odometry has no pose, and says so
    cols["summary"].clear()
    pubs["image"].publish(_image_msg(img, t0 + 30.0, "rgb8"))
    late = cols["summary"].wait_for(1, timeout=20)[0]
    assert not late.robot_pose_valid

    log = tmp_path / "log" / "inspection_log.csv"
    wait_until(log.is_file, 10)
    rows = wait_until(lambda: len(list(csv.DictReader(open(log)))) >= 2 and list(csv.DictReader(open(log))), 10)
    assert rows[0]["x_m"] == "0.550" and rows[0]["pose_valid"] == "True"
    assert float(rows[0]["corroded_percent"]) == pytest.approx(100 * summary.defect_fraction, abs=1e-3)


def _set(ros, name, value):
    cli = ros.client(SetParameters, "/inspector/set_parameters")
    p = Parameter(name=name)
    if isinstance(value, float):
        p.value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    else:
        p.value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    return ros.call(cli, SetParameters.Request(parameters=[p])).results[0]


def test_bad_frames_are_refused_clearly_and_lose_nothing(ros, launch_node, io):
    pubs, cols = io
    proc = launch_node("inspector", params={"log_dir": "", "require_depth": False}, timeout=60)
    _connect(ros, pubs, cols)
    img = _test_frame()
    grey = Image(height=4, width=4, encoding="mono8", step=4, data=bytes(16))
    pubs["image"].publish(grey)
    wait_until(lambda: "not supported" in proc.output(), 15, message="no error for a mono8 image")
    short = _image_msg(img, 5.0)
    short.data = bytes(100)  # data shorter than height x step
    pubs["image"].publish(short)
    wait_until(lambda: "expected height x step" in proc.output(), 15, message=proc.output())
    empty = Image(height=0, width=0, encoding="rgb8", step=0)
    pubs["image"].publish(empty)
    wait_until(lambda: "zero-size" in proc.output(), 15)
    mask_copy = np.zeros((48, 64, 3), np.uint8)
    mask_copy[10:20, 10:20] = 1
    pubs["image"].publish(_image_msg(mask_copy, 6.0, "rgb8"))
    wait_until(lambda: "0/1" in proc.output(), 15)
    # after all that the node still inspects a good frame
    pubs["image"].publish(_image_msg(img, 7.0))
    s = cols["summary"].wait_for(1, timeout=20)
    assert [_stamp(m.header) for m in s] == [pytest.approx(7.0)]
    assert proc.alive()

    refused = _set(ros, "threshold", 5.0)
    assert not refused.successful and "threshold" in refused.reason
    assert not _set(ros, "model_path", "/tmp/other.pt").successful
    assert _set(ros, "threshold", 0.6).successful


def test_drops_frames_when_behind_and_says_so(ros, launch_node, io):
    pubs, cols = io
    proc = launch_node("inspector", params={"log_dir": "", "drop_report_s": 0.1, "require_depth": False}, timeout=60)
    _connect(ros, pubs, cols)
    img = _test_frame()
    n = 40
    for k in range(n):  # a burst far faster than inference
        pubs["image"].publish(_image_msg(img, 100.0 + 0.01 * k))
    wait_until(lambda: "falling behind: dropped" in proc.output(), 20, message="no dropped-frames warning")
    got = cols["summary"].wait_for(1, timeout=20)
    assert len(got) < n
    stamps = [_stamp(m.header) for m in cols["summary"].messages]
    assert stamps == sorted(stamps)  # no stale frame inspected after a newer one
    assert proc.alive()


def test_missing_model_stops_the_node_with_a_clear_error(launch_node, tmp_path):
    proc = launch_node("inspector", params={"model_path": str(tmp_path / "missing.pt"), "log_dir": ""}, wait=False)
    wait_until(lambda: not proc.alive(), 90, message="the node kept running without a model")
    assert proc.proc.returncode == 2
    assert "cannot start" in proc.output() and "no such model file" in proc.output()
