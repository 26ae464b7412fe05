import csv
import json
import math

import pytest

from ara_common.transforms import yaw_from_quaternion
from ara_inspection.inspection_log import InspectionLog, InspectionLogError, LoggedPose
from ara_inspection.inspector import Region
from ara_inspection.pose_history import PoseHistory, PoseHistoryError

Q0 = (0.0, 0.0, 0.0, 1.0)


def _yaw_q(yaw):
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def test_pose_at_capture_time_is_interpolated():
    h = PoseHistory(horizon_s=5.0, tolerance_s=0.25)
    h.add(10.0, (0.0, 0.0, 0.0), _yaw_q(0.0))
    h.add(10.2, (0.2, 0.0, 0.0), _yaw_q(0.2))
    p = h.at(10.05)
    assert p.position[0] == pytest.approx(0.05)
    assert yaw_from_quaternion(p.orientation) == pytest.approx(0.05, abs=1e-3)


def test_no_pose_when_odometry_is_too_far_from_the_stamp():
    h = PoseHistory(tolerance_s=0.1)
    assert h.at(1.0) is None
    h.add(1.0, (1.0, 2.0, 0.0), Q0)
    assert h.at(1.05).position == (1.0, 2.0, 0.0)
    assert h.at(1.5) is None and h.at(0.5) is None
    h.add(3.0, (5.0, 2.0, 0.0), Q0)  # a 2 s gap: nearest within tolerance, no interpolation across it
    assert h.at(1.08).position == (1.0, 2.0, 0.0)
    assert h.at(2.0) is None


def test_history_is_bounded_and_ordered():
    h = PoseHistory(horizon_s=1.0)
    for i in range(100):
        h.add(i * 0.1, (i, 0, 0), Q0)
    assert len(h) <= 11
    h.add(9.85, (-1, 0, 0), Q0)  # out of order
    assert h.at(9.85).position[0] == -1


def test_bad_odometry_is_refused():
    h = PoseHistory()
    with pytest.raises(PoseHistoryError):
        h.add(float("nan"), (0, 0, 0), Q0)
    with pytest.raises(PoseHistoryError):
        h.add(1.0, (0, 0, 0), (0, 0, 0, 0))
    with pytest.raises(PoseHistoryError):
        PoseHistory(horizon_s=0)


def test_inspection_log_is_readable_csv_and_jsonl(tmp_path):
    log = InspectionLog(tmp_path / "log")
    regions = [Region(1, 2, 3, 4, 10, 10 / 307200)]
    log.record(
        frame=1,
        stamp_s=1700000000.25,
        camera_frame="camera_link",
        pose=LoggedPose(1.5, -2.0, 0.0, math.pi / 2),
        defect_fraction=0.0123,
        regions=regions,
        inference_ms=31.2,
    )
    log.record(
        frame=2,
        stamp_s=1700000001.0,
        camera_frame="camera_link",
        pose=None,
        defect_fraction=0.0,
        regions=[],
        inference_ms=30.0,
    )
    log.close()
    rows = list(csv.DictReader(open(tmp_path / "log" / "inspection_log.csv")))
    assert rows[0]["capture_time_utc"].startswith("2023-11-14T22:13:20.250")
    assert rows[0]["x_m"] == "1.500" and rows[0]["heading_deg"] == "90.0" and rows[0]["corroded_percent"] == "1.230"
    assert rows[1]["pose_valid"] == "False" and rows[1]["x_m"] == ""
    recs = [json.loads(line) for line in open(tmp_path / "log" / "inspection_log.jsonl")]
    assert recs[0]["regions"][0]["area_px"] == 10
    # appending to an existing log keeps one header
    log2 = InspectionLog(tmp_path / "log")
    log2.record(frame=3, stamp_s=1.0, camera_frame="c", pose=None, defect_fraction=0, regions=[], inference_ms=1)
    log2.close()
    assert len(list(csv.DictReader(open(tmp_path / "log" / "inspection_log.csv")))) == 3


def test_inspection_log_unwritable_folder(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(InspectionLogError):
        InspectionLog(tmp_path / "file" / "sub")
