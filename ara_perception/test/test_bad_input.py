"""Bad input never gives a traceback: a clear error line and exit 1 (ara-assess), or HOLD
with the reason (the core, which the node publishes)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ara_perception.assessment import assess
from ara_perception.cloud_io import CloudFormatError, cloud_from_pointcloud2, pointcloud2_fields, write_pcd

EXE = Path(sys.executable).parent / "ara-assess"


def _files(tmp: Path) -> dict[str, Path]:
    out = {}
    for name in ("empty.pcd", "empty.npy", "empty.ply"):
        (tmp / name).write_bytes(b"")
        out[name] = tmp / name
    write_pcd(tmp / "ok.pcd", np.random.default_rng(0).random((1000, 3)), binary=True)
    raw = (tmp / "ok.pcd").read_bytes()
    (tmp / "truncated.pcd").write_bytes(raw[: len(raw) // 2])
    np.save(tmp / "one.npy", np.array([[0.0, 0.0, 0.6]]))
    raw = (tmp / "one.npy").read_bytes()
    (tmp / "truncated.npy").write_bytes(raw[:-5])
    np.save(tmp / "zero.npy", np.zeros((0, 3)))
    np.save(tmp / "all_nan.npy", np.full((480, 640, 3), np.nan))
    for name in ("truncated.pcd", "one.npy", "truncated.npy", "zero.npy", "all_nan.npy"):
        out[name] = tmp / name
    return out


def test_ara_assess_bad_files_exit_1_with_an_error_line(tmp_path):
    files = _files(tmp_path)
    for name, path in files.items():
        r = subprocess.run([str(EXE), str(path), "--json"], capture_output=True, text=True, timeout=60)
        assert r.returncode == 1, (name, r.stdout, r.stderr)
        assert "Traceback" not in r.stderr + r.stdout, name
        err = [ln for ln in r.stderr.splitlines() if ln.strip()]
        assert err and err[-1].startswith("ara-assess: error: "), (name, r.stderr)
        assert '"mode": "hold"' in r.stdout, name


@pytest.mark.parametrize(
    "pts", [np.zeros((0, 3)), np.array([[0.1, 0.0, 0.6]]), np.full((307200, 3), np.nan)], ids=["zero", "one", "all_nan"]
)
def test_zero_one_and_all_nan_messages_hold_with_the_reason(pts):
    """What the node gets from such a PointCloud2 (decoded as the node decodes it)."""
    f = pointcloud2_fields(pts, height=480 if len(pts) == 307200 else 1)
    cloud = cloud_from_pointcloud2(f["fields"], f["data"], f["width"], f["height"], f["point_step"], f["row_step"])
    a = assess(cloud.points)
    assert a.mode == "hold" and "need at least 3" in a.reason and a.foot_position is None


def test_truncated_message_is_a_typed_error():
    f = pointcloud2_fields(np.random.default_rng(0).random((100, 3)))
    with pytest.raises(CloudFormatError, match="bytes"):
        cloud_from_pointcloud2(f["fields"], f["data"][:-7], f["width"], f["height"], f["point_step"], f["row_step"])
