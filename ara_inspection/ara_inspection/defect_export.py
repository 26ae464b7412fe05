"""The defect map as files: GeoJSON (outlines and properties) and CSV (one row per defect).

Coordinates are metres in the map frame (x, y, z), not longitude/latitude: the GeoJSON names the
frame in its top-level ``frame_id`` member and carries z as each position's third value, so GIS
tools show the plan view and keep the height. Defects come as the plain dicts of
:meth:`ara_inspection.defect_map.DefectMap.summary` or of :func:`defects_from_msg`.
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

CSV_COLUMNS = (
    "id",
    "surface",
    "area_cm2",
    "centroid_x_m",
    "centroid_y_m",
    "centroid_z_m",
    "normal_x",
    "normal_y",
    "normal_z",
    "first_seen_s",
    "last_seen_s",
    "views",
    "mean_probability",
    "outline_points",
)


class DefectExportError(OSError):
    """The output folder cannot be written."""


def _t(stamp) -> float:
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def defects_from_msg(msg) -> list[dict]:
    """The defects of an ``ara_msgs/DefectMap`` message as plain dicts (no rclpy needed)."""
    out = []
    for d in msg.defects:
        out.append(
            {
                "id": int(d.id),
                "surface": d.surface_id,
                "area_cm2": float(d.area_cm2),
                "centroid": [d.centroid.x, d.centroid.y, d.centroid.z],
                "normal": [d.surface_normal.x, d.surface_normal.y, d.surface_normal.z],
                "first_seen": _t(d.first_seen),
                "last_seen": _t(d.last_seen),
                "views": int(d.views),
                "mean_probability": float(d.mean_probability),
                "outline": [[p.x, p.y, p.z] for p in d.outline],
            }
        )
    return out


def to_geojson(defects: list[dict], frame_id: str = "map", **meta) -> dict:
    """A GeoJSON FeatureCollection of the defects (one Polygon feature each)."""
    feats = []
    for d in defects:
        ring = [list(map(float, p)) for p in d["outline"]]
        if ring and ring[0] != ring[-1]:
            ring.append(ring[0])
        props = {
            k: d[k]
            for k in (
                "id",
                "surface",
                "area_cm2",
                "centroid",
                "normal",
                "first_seen",
                "last_seen",
                "views",
                "mean_probability",
            )
            if k in d
        }
        feats.append(
            {
                "type": "Feature",
                "id": d["id"],
                "geometry": {"type": "Polygon", "coordinates": [ring]},
                "properties": props,
            }
        )
    fc = {"type": "FeatureCollection", "frame_id": frame_id, "units": "m", "features": feats}
    fc.update({k: v for k, v in meta.items() if v is not None})
    return fc


def write_defect_files(
    defects: list[dict], folder: str | os.PathLike, frame_id: str = "map", stem: str = "defects", **meta
) -> tuple[Path, Path]:
    """Write ``folder/<stem>.geojson`` and ``folder/<stem>.csv``; returns both paths.

    Raises:
        DefectExportError: the folder cannot be created or written.
    """
    folder = Path(folder).expanduser()
    gj, cs = folder / f"{stem}.geojson", folder / f"{stem}.csv"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = gj.with_suffix(".geojson.tmp")
        tmp.write_text(json.dumps(to_geojson(defects, frame_id, **meta), indent=1))
        os.replace(tmp, gj)
        tmp = cs.with_suffix(".csv.tmp")
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(CSV_COLUMNS)
            for d in defects:
                c = d["centroid"]
                n = d.get("normal", [math.nan] * 3)
                w.writerow(
                    [
                        d["id"],
                        d["surface"],
                        f"{d['area_cm2']:.2f}",
                        f"{c[0]:.4f}",
                        f"{c[1]:.4f}",
                        f"{c[2]:.4f}",
                        f"{n[0]:.4f}",
                        f"{n[1]:.4f}",
                        f"{n[2]:.4f}",
                        f"{d['first_seen']:.3f}",
                        f"{d['last_seen']:.3f}",
                        d["views"],
                        f"{d['mean_probability']:.3f}",
                        len(d["outline"]),
                    ]
                )
        os.replace(tmp, cs)
    except OSError as exc:
        raise DefectExportError(f"cannot write the defect map into {folder}: {exc.strerror or exc}") from exc
    return gj, cs
