"""GeoJSON / CSV files and the figure of a defect map (true sim masks, no network)."""

import csv
import json

import numpy as np
import pytest
from ara_msgs.msg import Defect, DefectMap
from ara_sim.camera import VirtualRgbdCamera
from ara_sim.geometry import extrinsic_transform
from ara_sim.world import load_world, resolve_world
from geometry_msgs.msg import Point, Vector3

from ara_inspection.defect_export import DefectExportError, defects_from_msg, to_geojson, write_defect_files
from ara_inspection.defect_figure import defect_figure, defect_lines, to_world
from ara_inspection.defect_map import DefectMap as CoreMap
from ara_inspection.sim_survey import MISSION_CAMERA, drive_poses
from ara_inspection.steel_registration import CameraModel, RegistrationParams, register_frame


@pytest.fixture(scope="module")
def mapped():
    w = load_world(resolve_world("two_slabs"))
    cam = VirtualRgbdCamera(w)
    k = cam.intrinsics
    model = CameraModel(k.width, k.height, k.fx, k.fy, k.cx, k.cy)
    dmap = CoreMap()
    poses = drive_poses(w, 0.3, 0.6, 0.3)
    for i, T in enumerate(poses):
        Tc = T @ extrinsic_transform(*MISSION_CAMERA)
        f = cam.render(Tc, np.random.default_rng(i))
        reg = register_frame(f.xyz, RegistrationParams())
        dmap.add_frame(reg, f.xyz, f.rust & reg.steel, f.rust.astype(np.float32), model, Tc, 10.0 + i)
    return w, dmap, np.array([p[:3, 3] for p in poses])


def test_geojson_and_csv_hold_every_defect(mapped, tmp_path):
    w, dmap, _ = mapped
    defects = dmap.summary()
    assert defects
    gj, cs = write_defect_files(defects, tmp_path / "out", frame_id="odom", inspected_area_m2=1.0)
    doc = json.loads(gj.read_text())
    assert doc["type"] == "FeatureCollection" and doc["frame_id"] == "odom" and doc["inspected_area_m2"] == 1.0
    assert [f["id"] for f in doc["features"]] == [d["id"] for d in defects]
    for f, d in zip(doc["features"], defects):
        ring = np.array(f["geometry"]["coordinates"][0])
        assert ring.shape[1] == 3 and np.allclose(ring[0], ring[-1])
        assert f["properties"]["area_cm2"] == pytest.approx(d["area_cm2"])
        assert f["properties"]["views"] == d["views"]
    rows = list(csv.DictReader(cs.open()))
    assert [int(r["id"]) for r in rows] == [d["id"] for d in defects]
    assert float(rows[0]["area_cm2"]) == pytest.approx(defects[0]["area_cm2"], abs=0.01)
    assert not list((tmp_path / "out").glob("*.tmp"))


def test_a_folder_that_cannot_be_written_is_a_clear_error(mapped, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(DefectExportError, match="cannot write"):
        write_defect_files(mapped[1].summary(), blocker / "sub")


def test_message_round_trip_and_world_frame(mapped):
    defects = mapped[1].summary()
    msg = DefectMap()
    for d in defects:
        m = Defect(
            id=d["id"],
            surface_id=d["surface"],
            area_cm2=d["area_cm2"],
            views=d["views"],
            mean_probability=d["mean_probability"],
        )
        m.surface_normal = Vector3(x=d["normal"][0], y=d["normal"][1], z=d["normal"][2])
        m.centroid = Point(x=d["centroid"][0], y=d["centroid"][1], z=d["centroid"][2])
        m.outline = [Point(x=p[0], y=p[1], z=p[2]) for p in d["outline"]]
        m.first_seen.sec, m.last_seen.sec = int(d["first_seen"]), int(d["last_seen"])
        msg.defects.append(m)
    back = defects_from_msg(msg)
    assert [b["id"] for b in back] == [d["id"] for d in defects]
    assert np.allclose(back[0]["outline"], defects[0]["outline"])
    T = np.eye(4)
    T[:3, 3] = (1.0, 2.0, 3.0)
    moved = to_world(back, T)
    assert moved[0]["centroid"] == pytest.approx((np.array(back[0]["centroid"]) + (1, 2, 3)).tolist())
    assert to_geojson(moved)["features"][0]["geometry"]["coordinates"][0][0][2] == pytest.approx(
        back[0]["outline"][0][2] + 3.0
    )


def test_figure_and_summary_lines(mapped, tmp_path):
    w, dmap, traj = mapped
    png = defect_figure(tmp_path / "defect_map.png", w, dmap.summary(), traj)
    assert png.stat().st_size > 10_000
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img.shape[1] > img.shape[0]  # the view from above and the unfolded wall side by side
    entry = {
        "available": True,
        "count": 1,
        "total_area_cm2": 5.0,
        "inspected_area_m2": 1.0,
        "frames_used": 2,
        "frames_refused": 0,
        "defects": [
            {
                "id": 1,
                "surface": "surface_0",
                "area_cm2": 5.0,
                "centroid_m": [0.1, 0.2, 0.0],
                "views": 2,
                "mean_probability": 0.9,
            }
        ],
    }
    lines = defect_lines(entry)
    assert "1 defects" in lines[0] and "#1" in lines[1]
    assert "no defect_map" in defect_lines({"available": False, "why": "no defect_map message"})[0]
