"""Cloud I/O: PointCloud2 fields <-> numpy, PCD (ascii/binary/binary_compressed), PLY, npy."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from ara_perception.cloud_io import (
    FLOAT32,
    FLOAT64,
    UINT8,
    CloudFormatError,
    Field,
    cloud_from_msg,
    cloud_from_pointcloud2,
    finite_points,
    load_cloud,
    lzf_decompress,
    pointcloud2_fields,
    read_pcd,
    structured_to_xyz,
    write_pcd,
    xyz_to_structured,
)

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason="../shared/data not present")


def _cloud(n=60, seed=0):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n, 3)).astype(np.float32)
    pts[3] = np.nan
    pts[7, 2] = np.inf
    pts[11, 0] = -np.inf
    return pts


def test_pointcloud2_roundtrip_organized_keeps_shape_and_counts_invalid():
    pts = _cloud(60)
    f = pointcloud2_fields(pts, height=6)
    assert (f["width"], f["height"], f["row_step"]) == (10, 6, 160) and not f["is_dense"]
    c = cloud_from_pointcloud2(f["fields"], f["data"], f["width"], f["height"], f["point_step"], f["row_step"])
    assert c.organized and (c.height, c.width) == (6, 10)
    np.testing.assert_array_equal(c.points.astype(np.float32), pts)
    kept, dropped = finite_points(c.points)
    assert dropped == 3 and kept.shape == (57, 3) and np.isfinite(kept).all()


def test_real_pointcloud2_message_and_extra_fields_padding_big_endian():
    from sensor_msgs.msg import PointCloud2, PointField

    rng = np.random.default_rng(1)
    pts = rng.normal(size=(12, 3))
    # x, y, z as float64 big-endian after an rgb byte field, 32-byte points, padded rows
    dt = np.dtype(
        {
            "names": ["rgb", "x", "y", "z"],
            "formats": ["u1", ">f8", ">f8", ">f8"],
            "offsets": [0, 4, 12, 20],
            "itemsize": 32,
        }
    )
    rec = np.zeros(12, dtype=dt)
    rec["x"], rec["y"], rec["z"] = pts.T
    rows = rec.tobytes()
    width, height, row_step = 4, 3, 4 * 32 + 8
    data = b"".join(rows[r * 128 : (r + 1) * 128] + b"\0" * 8 for r in range(height))
    m = PointCloud2(height=height, width=width, is_bigendian=True, point_step=32, row_step=row_step, data=data)
    m.fields = [PointField(name="rgb", offset=0, datatype=UINT8, count=1)] + [
        PointField(name=a, offset=o, datatype=FLOAT64, count=1) for a, o in (("x", 4), ("y", 12), ("z", 20))
    ]
    c = cloud_from_msg(m)
    np.testing.assert_allclose(c.points, pts)


def test_pointcloud2_errors_are_typed():
    f = pointcloud2_fields(np.zeros((4, 3)))
    with pytest.raises(CloudFormatError, match="expected"):
        cloud_from_pointcloud2(f["fields"], f["data"][:-5], 4, 1, 16, 64)
    with pytest.raises(CloudFormatError, match="no 'z'"):
        cloud_from_pointcloud2(f["fields"][:2], f["data"], 4, 1, 16, 64)
    with pytest.raises(CloudFormatError, match="datatype"):
        cloud_from_pointcloud2(
            [Field("x", 0, 99, 1), Field("y", 4, FLOAT32, 1), Field("z", 8, FLOAT32, 1)], f["data"], 4, 1, 16, 64
        )
    empty = cloud_from_pointcloud2(f["fields"], b"", 0, 0, 16, 0)
    assert len(empty) == 0


@pytest.mark.parametrize("binary", [True, False])
def test_pcd_roundtrip(tmp_path, binary):
    pts = _cloud(30)
    p = tmp_path / "c.pcd"
    write_pcd(p, pts, height=5, binary=binary)
    c = load_cloud(p)
    assert (c.height, c.width) == (5, 6)
    np.testing.assert_allclose(c.points, pts.astype(np.float64), rtol=1e-6)


def test_lzf_literals_and_overlapping_backrefs():
    # "abcabcabcab": literal 'abc' (ctrl 2), then back-ref len 8 distance 3 (overlapping)
    ln, dist = 8, 3
    ctrl = ((ln - 2) << 5) | ((dist - 1) >> 8)
    stream = bytes([2]) + b"abc" + bytes([ctrl, (dist - 1) & 0xFF])
    assert lzf_decompress(stream, 11) == b"abcabcabcab"
    with pytest.raises(CloudFormatError):
        lzf_decompress(stream, 12)
    with pytest.raises(CloudFormatError):
        lzf_decompress(bytes([0x20, 0x05]), 4)  # back-reference before the start


def test_binary_compressed_pcd_written_by_hand(tmp_path):
    pts = np.arange(12, dtype="<f4").reshape(4, 3)
    body = b"".join(pts[:, i].tobytes() for i in range(3))  # column layout
    comp = b"".join(
        bytes([len(body[i : i + 32]) - 1]) + body[i : i + 32] for i in range(0, len(body), 32)
    )  # literal runs only
    head = (
        b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\n"
        b"HEIGHT 2\nPOINTS 4\nDATA binary_compressed\n"
    )
    p = tmp_path / "c.pcd"
    p.write_bytes(head + struct.pack("<II", len(comp), len(body)) + comp)
    c = read_pcd(p)
    assert (c.height, c.width) == (2, 2)
    np.testing.assert_array_equal(c.points, pts)


@needs_data
@pytest.mark.parametrize(
    "name,finite",
    [("table_scene_mug_stereo_textured.pcd", 209280), ("fragment.pcd", 113662), ("sac_plane_test.pcd", 3283)],
)
def test_real_pcd_files_match_open3d(name, finite):
    import open3d as o3d

    c = read_pcd(DATA / "clouds" / name)
    kept, dropped = finite_points(c.points)
    assert kept.shape[0] == finite and dropped == len(c) - finite
    ref = np.asarray(o3d.io.read_point_cloud(str(DATA / "clouds" / name)).points)
    ref = ref[np.isfinite(ref).all(axis=1)]
    np.testing.assert_allclose(np.sort(kept, axis=0), np.sort(ref, axis=0), atol=1e-6)
    if "table" in name:
        assert (c.height, c.width) == (480, 640)


def test_ply_and_npy(tmp_path):
    import open3d as o3d

    pts = np.random.default_rng(2).normal(size=(50, 3))
    o3d.io.write_point_cloud(str(tmp_path / "c.ply"), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts)))
    np.testing.assert_allclose(load_cloud(tmp_path / "c.ply").points, pts, rtol=1e-6)
    np.save(tmp_path / "c.npy", pts)
    np.testing.assert_array_equal(load_cloud(tmp_path / "c.npy").points, pts)
    np.save(tmp_path / "img.npy", pts[:48].reshape(6, 8, 3))
    c = load_cloud(tmp_path / "img.npy")
    assert (c.height, c.width) == (6, 8)


@pytest.mark.parametrize(
    "name,content",
    [
        ("garbage.pcd", b"\x00\xffnot a pcd at all"),
        ("trunc.pcd", b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 10\nPOINTS 10\nDATA binary\n\x00"),
        ("noz.pcd", b"FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2\n"),
        ("bad.npy", b"\x93NUMPY garbage"),
        ("bad.ply", b"not ply"),
        ("cloud.xyz", b"1 2 3"),
    ],
)
def test_garbage_files_raise_cloud_format_error(tmp_path, name, content):
    p = tmp_path / name
    p.write_bytes(content)
    with pytest.raises(CloudFormatError):
        load_cloud(p)


def test_npy_wrong_shape(tmp_path):
    np.save(tmp_path / "w.npy", np.zeros((5, 4)))
    with pytest.raises(CloudFormatError, match="N x 3"):
        load_cloud(tmp_path / "w.npy")


def test_structured_roundtrip_and_foreign_layouts():
    pts = _cloud(20)
    rec = xyz_to_structured(pts)
    assert rec.dtype.itemsize == 16 and rec.dtype.names == ("x", "y", "z")
    np.testing.assert_array_equal(structured_to_xyz(rec).astype(np.float32), pts)
    other = np.zeros(5, dtype=[("intensity", "u2"), ("z", "f8"), ("y", "f8"), ("x", "f8")])
    other["x"] = 1
    other["z"] = 3
    np.testing.assert_array_equal(structured_to_xyz(other)[0], [1, 0, 3])
    with pytest.raises(CloudFormatError):
        structured_to_xyz(np.zeros(3, dtype=[("x", "f4"), ("y", "f4")]))
