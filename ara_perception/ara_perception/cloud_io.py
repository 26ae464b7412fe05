"""Point clouds in and out: PointCloud2 fields/data <-> numpy, PCD / PLY / .npy files.

Nothing here imports rclpy: the PointCloud2 conversion works on the message's plain fields
(``fields``, ``data``, ``width``, ``height``, ``point_step``, ``row_step``, ``is_bigendian``), so
that the simulator and record/replay can reuse it with or without a ROS message object.
Clouds keep their organisation (``height`` x ``width``); invalid points (NaN / inf) stay in
:class:`Cloud` and are dropped and counted by :func:`finite_points`.
"""

from __future__ import annotations

import struct
from collections import namedtuple
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


class CloudFormatError(ValueError):
    """The bytes or the file do not hold a readable point cloud with x, y, z."""


# sensor_msgs/PointField datatypes
INT8, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 = range(1, 9)
_PF_TO_NP = {
    INT8: "i1",
    UINT8: "u1",
    INT16: "i2",
    UINT16: "u2",
    INT32: "i4",
    UINT32: "u4",
    FLOAT32: "f4",
    FLOAT64: "f8",
}

#: a PointField without ROS (same attribute names, so a real PointField works everywhere too)
Field = namedtuple("Field", "name offset datatype count")


@dataclass
class Cloud:
    """Raw points ``(N, 3)`` in metres, NaN/inf kept; ``height`` x ``width`` = N (height 1 =
    unorganized)."""

    points: np.ndarray
    width: int
    height: int = 1

    @property
    def organized(self) -> bool:
        return self.height > 1

    def __len__(self) -> int:
        return int(self.points.shape[0])


def finite_points(points: np.ndarray) -> tuple[np.ndarray, int]:
    """Return ``(finite points (M, 3) float64, dropped count)``; NaN and inf rows are dropped."""
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise CloudFormatError(f"points must be (N, 3), got shape {pts.shape}")
    ok = np.isfinite(pts).all(axis=1)
    kept = np.ascontiguousarray(pts[ok], dtype=np.float64)
    return kept, int(pts.shape[0] - kept.shape[0])


# -- PointCloud2 -----------------------------------------------------------------------------


def fields_dtype(fields: Any, point_step: int, is_bigendian: bool = False) -> np.dtype:
    """Structured numpy dtype of one point described by PointField-like ``fields``."""
    names, formats, offsets = [], [], []
    end = ">" if is_bigendian else "<"
    for f in fields:
        if f.datatype not in _PF_TO_NP:
            raise CloudFormatError(f"field {f.name!r} has unknown datatype {f.datatype}")
        count = max(int(f.count), 1)
        fmt = end + _PF_TO_NP[f.datatype]
        names.append(f.name)
        formats.append((fmt, (count,)) if count > 1 else fmt)
        offsets.append(int(f.offset))
    try:
        return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": int(point_step)})
    except ValueError as exc:
        raise CloudFormatError(f"fields do not fit point_step {point_step}: {exc}") from exc


def cloud_from_pointcloud2(
    fields: Any,
    data: bytes | bytearray | memoryview | np.ndarray,
    width: int,
    height: int,
    point_step: int,
    row_step: int,
    is_bigendian: bool = False,
) -> Cloud:
    """Decode PointCloud2 fields into a :class:`Cloud` (x, y, z as float64).

    Raises :class:`CloudFormatError` when x/y/z are missing or the data is shorter than
    ``height * row_step`` (a truncated message must not be half-read silently).
    """
    width, height, point_step, row_step = int(width), int(height), int(point_step), int(row_step)
    names = [f.name for f in fields]
    for axis in "xyz":
        if axis not in names:
            raise CloudFormatError(f"PointCloud2 has no {axis!r} field (fields: {names})")
    n = width * height
    if n == 0:
        return Cloud(np.zeros((0, 3)), 0, 1)
    if point_step <= 0 or row_step < width * point_step:
        raise CloudFormatError(f"inconsistent point_step {point_step} / row_step {row_step} for width {width}")
    buf = np.frombuffer(data if not isinstance(data, np.ndarray) else data.tobytes(), dtype=np.uint8)
    if buf.size < height * row_step:
        raise CloudFormatError(f"data holds {buf.size} bytes, expected {height * row_step}")
    dt = fields_dtype([f for f in fields if f.name in ("x", "y", "z")], point_step, is_bigendian)
    if row_step == width * point_step:
        rec = np.frombuffer(buf[: n * point_step].tobytes(), dtype=dt, count=n)
    else:  # padded rows: drop the padding of every row first
        rows = buf[: height * row_step].reshape(height, row_step)[:, : width * point_step]
        rec = np.frombuffer(np.ascontiguousarray(rows).tobytes(), dtype=dt, count=n)
    return Cloud(structured_to_xyz(rec), width, height)


#: PointCloud2-compatible record of one point (float32 x, y, z, 4 bytes padding: point_step 16)
XYZ_DTYPE = np.dtype({"names": ["x", "y", "z"], "formats": ["<f4"] * 3, "offsets": [0, 4, 8], "itemsize": 16})


def xyz_to_structured(points: np.ndarray) -> np.ndarray:
    """``(N, 3)`` -> structured array of :data:`XYZ_DTYPE` (the PointCloud2 memory layout)."""
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise CloudFormatError(f"points must be (N, 3), got shape {pts.shape}")
    rec = np.zeros(pts.shape[0], dtype=XYZ_DTYPE)
    rec["x"], rec["y"], rec["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    return rec


def structured_to_xyz(rec: np.ndarray) -> np.ndarray:
    """Any structured array with x, y, z fields (any numeric types) -> ``(N, 3)`` float64."""
    names = rec.dtype.names or ()
    for axis in "xyz":
        if axis not in names:
            raise CloudFormatError(f"structured array has no {axis!r} field (fields: {names})")
    out = np.empty((rec.shape[0], 3), dtype=np.float64)
    for i, axis in enumerate("xyz"):
        col = rec[axis]
        out[:, i] = col[:, 0] if col.ndim > 1 else col
    return out


def cloud_from_msg(msg: Any) -> Cloud:
    """Decode any PointCloud2-like object (attributes as in sensor_msgs/PointCloud2)."""
    return cloud_from_pointcloud2(
        msg.fields, msg.data, msg.width, msg.height, msg.point_step, msg.row_step, msg.is_bigendian
    )


def pointcloud2_fields(points: np.ndarray, height: int = 1, width: int | None = None) -> dict[str, Any]:
    """Encode ``(N, 3)`` points as PointCloud2 fields (float32 x, y, z; point_step 16).

    Returns a dict with ``fields`` (list of :class:`Field`), ``data`` (bytes), ``width``,
    ``height``, ``point_step``, ``row_step``, ``is_bigendian`` and ``is_dense`` ready to be
    copied onto a message.  Pass ``height``/``width`` for an organized cloud.
    """
    pts = np.asarray(points, dtype=np.float32)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise CloudFormatError(f"points must be (N, 3), got shape {pts.shape}")
    n = pts.shape[0]
    if width is None:
        width = n // max(height, 1) if n else 0
    if width * height != n:
        raise CloudFormatError(f"{n} points do not make a {height} x {width} cloud")
    rec = xyz_to_structured(pts)
    return {
        "fields": [Field("x", 0, FLOAT32, 1), Field("y", 4, FLOAT32, 1), Field("z", 8, FLOAT32, 1)],
        "data": rec.tobytes(),
        "width": int(width),
        "height": int(height if n else 1),
        "point_step": 16,
        "row_step": 16 * int(width),
        "is_bigendian": False,
        "is_dense": bool(np.isfinite(pts).all()),
    }


# -- LZF (PCD binary_compressed) ---------------------------------------------------------------


def lzf_decompress(src: bytes, out_len: int) -> bytes:
    """Decompress liblzf data (as written by PCL) into exactly ``out_len`` bytes."""
    out = bytearray(out_len)
    i = o = 0
    n = len(src)
    try:
        while i < n:
            ctrl = src[i]
            i += 1
            if ctrl < 32:  # literal run of ctrl + 1 bytes
                ln = ctrl + 1
                if o + ln > out_len or i + ln > n:
                    raise CloudFormatError("LZF literal run overflows")
                out[o : o + ln] = src[i : i + ln]
                i += ln
                o += ln
                continue
            ln = ctrl >> 5
            ref = o - ((ctrl & 0x1F) << 8) - 1
            if ln == 7:
                ln += src[i]
                i += 1
            ref -= src[i]
            i += 1
            ln += 2
            if ref < 0 or o + ln > out_len:
                raise CloudFormatError("LZF back reference out of range")
            dist = o - ref
            if dist >= ln:
                out[o : o + ln] = out[ref : ref + ln]
            else:  # overlapping copy repeats the last `dist` bytes
                chunk = bytes(out[ref:o])
                out[o : o + ln] = (chunk * (ln // dist + 1))[:ln]
            o += ln
    except IndexError as exc:
        raise CloudFormatError("LZF stream truncated") from exc
    if o != out_len:
        raise CloudFormatError(f"LZF stream gave {o} bytes, header says {out_len}")
    return bytes(out)


# -- PCD -----------------------------------------------------------------------------------------

_PCD_TYPES = {
    ("F", 4): "f4",
    ("F", 8): "f8",
    ("I", 1): "i1",
    ("I", 2): "i2",
    ("I", 4): "i4",
    ("I", 8): "i8",
    ("U", 1): "u1",
    ("U", 2): "u2",
    ("U", 4): "u4",
    ("U", 8): "u8",
}


def _parse_pcd_header(raw: bytes) -> tuple[dict[str, list[str]], int]:
    header: dict[str, list[str]] = {}
    pos = 0
    while True:
        end = raw.find(b"\n", pos)
        if end < 0:
            raise CloudFormatError("PCD header has no DATA line")
        line = raw[pos:end].decode("ascii", errors="replace").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, *vals = line.split()
        header[key.upper()] = vals
        if key.upper() == "DATA":
            return header, pos


def read_pcd(path: str | Path) -> Cloud:
    """Read a PCD file (ascii, binary or binary_compressed); x, y, z in metres."""
    raw = Path(path).read_bytes()
    header, pos = _parse_pcd_header(raw)
    try:
        names = header["FIELDS"]
        sizes = [int(s) for s in header["SIZE"]]
        types = header["TYPE"]
        counts = [int(c) for c in header.get("COUNT", ["1"] * len(names))]
        width = int(header["WIDTH"][0])
        height = int(header.get("HEIGHT", ["1"])[0])
        npts = int(header.get("POINTS", [str(width * height)])[0])
        kind = header["DATA"][0].lower()
    except (KeyError, IndexError, ValueError) as exc:
        raise CloudFormatError(f"{path}: malformed PCD header ({exc})") from exc
    if not (len(names) == len(sizes) == len(types) == len(counts)):
        raise CloudFormatError(f"{path}: FIELDS/SIZE/TYPE/COUNT lengths differ")
    for axis in "xyz":
        if axis not in names:
            raise CloudFormatError(f"{path}: no {axis!r} field (fields: {names})")
    if width * height != npts:
        height, width = 1, npts
    try:
        fmts = [_PCD_TYPES[(t.upper(), s)] for t, s in zip(types, sizes)]
    except KeyError as exc:
        raise CloudFormatError(f"{path}: unsupported TYPE/SIZE {exc}") from exc
    cols = [names.index(a) for a in "xyz"]
    body = raw[pos:]
    if kind == "ascii":
        rows = [ln.split() for ln in body.decode("ascii", errors="replace").splitlines() if ln.strip()]
        starts = np.cumsum([0] + counts)
        try:
            arr = np.array([[float(r[starts[c]]) for c in cols] for r in rows[:npts]], dtype=np.float64).reshape(-1, 3)
        except (ValueError, IndexError) as exc:
            raise CloudFormatError(f"{path}: bad ascii PCD row ({exc})") from exc
    elif kind == "binary":
        dt = np.dtype([(f"f{i}", "<" + f, (c,)) for i, (f, c) in enumerate(zip(fmts, counts))])
        if len(body) < dt.itemsize * npts:
            raise CloudFormatError(f"{path}: binary PCD truncated")
        rec = np.frombuffer(body, dtype=dt, count=npts)
        arr = np.stack([rec[f"f{c}"][:, 0] for c in cols], axis=1).astype(np.float64)
    elif kind == "binary_compressed":
        if len(body) < 8:
            raise CloudFormatError(f"{path}: compressed PCD truncated")
        csize, usize = struct.unpack("<II", body[:8])
        data = lzf_decompress(body[8 : 8 + csize], usize)
        # column layout: every field's values for all points, one field after the other
        arr = np.empty((npts, 3), dtype=np.float64)
        off = 0
        for i, (f, s, c) in enumerate(zip(fmts, sizes, counts)):
            nbytes = s * c * npts
            if i in cols:
                vals = np.frombuffer(data, dtype="<" + f, count=npts * c, offset=off)
                arr[:, cols.index(i)] = vals.reshape(npts, c)[:, 0]
            off += nbytes
        if off > usize:
            raise CloudFormatError(f"{path}: compressed PCD shorter than its fields")
    else:
        raise CloudFormatError(f"{path}: unknown PCD DATA kind {kind!r}")
    if arr.shape[0] != npts:
        raise CloudFormatError(f"{path}: {arr.shape[0]} points read, header says {npts}")
    return Cloud(arr, width, height)


def write_pcd(path: str | Path, points: np.ndarray, height: int = 1, binary: bool = True) -> None:
    """Write x, y, z as a float32 PCD (binary or ascii); NaN points are kept."""
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    n = pts.shape[0]
    width = n // height if height else n
    head = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\n"
        "SIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\n"
        f"DATA {'binary' if binary else 'ascii'}\n"
    )
    with open(path, "wb") as fh:
        fh.write(head.encode("ascii"))
        if binary:
            fh.write(pts.astype("<f4").tobytes())
        else:
            fh.write("\n".join(f"{x:.7g} {y:.7g} {z:.7g}" for x, y, z in pts).encode())
            fh.write(b"\n")


# -- any file -------------------------------------------------------------------------------------


def load_cloud(path: str | Path) -> Cloud:
    """Load ``.pcd``, ``.ply`` or ``.npy`` (N x 3 or H x W x 3, metres) as a :class:`Cloud`."""
    path = Path(path)
    if not path.is_file():
        raise CloudFormatError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".pcd":
        return read_pcd(path)
    if suffix == ".npy":
        try:
            arr = np.load(path, allow_pickle=False)
        except (ValueError, OSError, EOFError) as exc:  # EOFError: an empty file
            raise CloudFormatError(f"{path}: not a numpy array file ({exc})") from exc
        if arr.ndim == 3 and arr.shape[2] == 3:
            return Cloud(arr.reshape(-1, 3).astype(np.float64), arr.shape[1], arr.shape[0])
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise CloudFormatError(f"{path}: expected N x 3 points, got shape {arr.shape}")
        if not np.issubdtype(arr.dtype, np.number):
            raise CloudFormatError(f"{path}: non-numeric dtype {arr.dtype}")
        return Cloud(arr.astype(np.float64), arr.shape[0], 1)
    if suffix == ".ply":
        import open3d as o3d  # only needed for PLY

        if not path.read_bytes()[:3] == b"ply":
            raise CloudFormatError(f"{path}: not a PLY file")
        pc = o3d.io.read_point_cloud(str(path), format="ply", remove_nan_points=False, remove_infinite_points=False)
        arr = np.asarray(pc.points, dtype=np.float64)
        return Cloud(arr, arr.shape[0], 1)
    raise CloudFormatError(f"{path}: unsupported cloud format {suffix!r} (pcd, ply, npy)")
