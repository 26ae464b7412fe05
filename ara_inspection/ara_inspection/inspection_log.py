"""The inspection log a civil inspector reads: one CSV row and one JSON line per inspected frame.

``inspection_log.csv`` (opens in a spreadsheet): capture time (UTC, ISO 8601), the robot position
in the odometry frame [m] and heading [deg], corroded area [% of the image], number of regions,
largest region [px] and the overlay image written for that frame (if any).
``inspection_log.jsonl``: the same plus every region's bounding box, for tools.

Rows are flushed as they are written, so a crash or power loss loses at most the current frame.
"""

from __future__ import annotations

import csv
import datetime as _dt
import json
import math
from dataclasses import dataclass
from pathlib import Path

CSV_FIELDS = [
    "frame",
    "capture_time_utc",
    "stamp_s",
    "camera_frame",
    "pose_valid",
    "x_m",
    "y_m",
    "z_m",
    "heading_deg",
    "corroded_percent",
    "regions",
    "largest_region_px",
    "inference_ms",
    "overlay_file",
]


class InspectionLogError(OSError):
    """The log folder cannot be created or written."""


@dataclass
class LoggedPose:
    """Robot pose at capture time (odom frame): position [m] and heading (yaw) [rad]."""

    x: float
    y: float
    z: float
    yaw: float


class InspectionLog:
    """Appends inspection records to ``folder/inspection_log.csv`` and ``.jsonl``.

    Raises:
        InspectionLogError: the folder cannot be created or the files cannot be opened.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder).expanduser()
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            csv_path = self.folder / "inspection_log.csv"
            new = not csv_path.exists() or csv_path.stat().st_size == 0
            self._csv_fh = open(csv_path, "a", newline="", encoding="utf-8")
            self._json_fh = open(self.folder / "inspection_log.jsonl", "a", encoding="utf-8")
        except OSError as exc:
            raise InspectionLogError(f"cannot write the inspection log in {self.folder}: {exc}") from exc
        self._csv = csv.DictWriter(self._csv_fh, fieldnames=CSV_FIELDS)
        if new:
            self._csv.writeheader()
            self._csv_fh.flush()
        self.rows = 0

    @property
    def csv_path(self) -> Path:
        return self.folder / "inspection_log.csv"

    @property
    def json_path(self) -> Path:
        return self.folder / "inspection_log.jsonl"

    def record(
        self,
        *,
        frame: int,
        stamp_s: float,
        camera_frame: str,
        pose: LoggedPose | None,
        defect_fraction: float,
        regions: list,
        inference_ms: float,
        overlay_file: str = "",
    ) -> None:
        """Write one frame's record (``regions``: objects with x, y, width, height, area_px)."""
        when = _dt.datetime.fromtimestamp(stamp_s, tz=_dt.timezone.utc).isoformat(timespec="milliseconds")
        largest = max((r.area_px for r in regions), default=0)
        row = {
            "frame": frame,
            "capture_time_utc": when,
            "stamp_s": f"{stamp_s:.3f}",
            "camera_frame": camera_frame,
            "pose_valid": pose is not None,
            "x_m": f"{pose.x:.3f}" if pose else "",
            "y_m": f"{pose.y:.3f}" if pose else "",
            "z_m": f"{pose.z:.3f}" if pose else "",
            "heading_deg": f"{math.degrees(pose.yaw):.1f}" if pose else "",
            "corroded_percent": f"{100.0 * defect_fraction:.3f}",
            "regions": len(regions),
            "largest_region_px": largest,
            "inference_ms": f"{inference_ms:.1f}",
            "overlay_file": overlay_file,
        }
        rec = dict(row)
        rec.update(
            pose_valid=pose is not None,
            stamp_s=stamp_s,
            defect_fraction=defect_fraction,
            regions=[{"x": r.x, "y": r.y, "width": r.width, "height": r.height, "area_px": r.area_px} for r in regions],
        )
        try:
            self._csv.writerow(row)
            self._csv_fh.flush()
            self._json_fh.write(json.dumps(rec) + "\n")
            self._json_fh.flush()
        except OSError as exc:
            raise InspectionLogError(f"cannot append to the inspection log in {self.folder}: {exc}") from exc
        self.rows += 1

    def close(self) -> None:
        for fh in (self._csv_fh, self._json_fh):
            try:
                fh.close()
            except OSError:
                pass
