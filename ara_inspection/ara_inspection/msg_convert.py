"""sensor_msgs Image and organized PointCloud2 as numpy arrays (duck-typed: no rclpy needed).

Shared by the inspector and the live view nodes.
"""

from __future__ import annotations

import numpy as np

FLOAT32 = 7  # sensor_msgs/PointField.FLOAT32


class ImageMessageError(ValueError):
    """A sensor_msgs/Image the inspector cannot use (encoding, size, data length)."""


class CloudMessageError(ValueError):
    """A sensor_msgs/PointCloud2 the inspector cannot use (unorganized, no float32 x/y/z, short data)."""


def image_to_rgb(msg) -> np.ndarray:
    """sensor_msgs/Image (rgb8/bgr8) -> RGB uint8 (H, W, 3) copy.

    Raises:
        ImageMessageError: another encoding, zero size, or data shorter than height x step.
    """
    enc = msg.encoding.lower()
    if enc not in ("rgb8", "bgr8"):
        raise ImageMessageError(f"image encoding '{msg.encoding}' is not supported (rgb8 or bgr8)")
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    if h == 0 or w == 0:
        raise ImageMessageError(f"zero-size image ({w}x{h})")
    if step < 3 * w:
        raise ImageMessageError(f"step {step} < 3 x width {w} for {enc}")
    # rclpy hands uint8[] over as array.array: np.frombuffer reads it without a copy.
    data = np.frombuffer(msg.data, np.uint8) if len(msg.data) else np.zeros(0, np.uint8)
    if data.size < h * step:
        raise ImageMessageError(f"image data has {data.size} bytes, expected height x step = {h * step}")
    arr = data[: h * step].reshape(h, step)[:, : 3 * w].reshape(h, w, 3)
    if enc == "bgr8":
        arr = arr[..., ::-1]
    return np.ascontiguousarray(arr)


def cloud_to_xyz(msg) -> np.ndarray:
    """An organized sensor_msgs/PointCloud2 with float32 x, y, z -> (H, W, 3) float32 copy.

    Raises:
        CloudMessageError: an unorganized cloud (height 1), missing or non-float32 x/y/z fields,
            big-endian data, or data shorter than height x row_step.
    """
    h, w = int(msg.height), int(msg.width)
    if h <= 1 or w == 0:
        raise CloudMessageError(f"the cloud is not organized ({w}x{h}): the depth must be registered to the image")
    if msg.is_bigendian:
        raise CloudMessageError("big-endian clouds are not supported")
    offs = {}
    for f in msg.fields:
        if f.name in ("x", "y", "z"):
            if f.datatype != FLOAT32:
                raise CloudMessageError(f"field {f.name} has datatype {f.datatype}, not FLOAT32")
            offs[f.name] = int(f.offset)
    if len(offs) != 3:
        raise CloudMessageError(f"the cloud has no float32 x, y, z fields (has {[f.name for f in msg.fields]})")
    step, row = int(msg.point_step), int(msg.row_step)
    if step < 12 or row < step * w or max(offs.values()) + 4 > step:
        raise CloudMessageError(f"point_step {step} / row_step {row} do not fit {w} points of x, y, z")
    data = np.frombuffer(msg.data, np.uint8) if len(msg.data) else np.zeros(0, np.uint8)
    if data.size < h * row:
        raise CloudMessageError(f"cloud data has {data.size} bytes, expected height x row_step = {h * row}")
    rows = data[: h * row].reshape(h, row)[:, : step * w].reshape(h, w, step)
    out = np.empty((h, w, 3), np.float32)
    for i, k in enumerate("xyz"):
        out[..., i] = rows[..., offs[k] : offs[k] + 4].copy().view(np.float32)[..., 0]
    return out
