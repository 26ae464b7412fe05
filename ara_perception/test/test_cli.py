"""ara-assess: exactly one JSON object with the documented keys; bad input -> hold + reason."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ara_perception.cli import main
from ara_perception.cloud_io import write_pcd
from ara_perception.geometry import RigidTransform
from ara_perception.params import AssessorParams
from ara_perception.synthetic import Shape, base_surface, render_depth

KEYS = {
    "plane_available",
    "area_available",
    "height_available",
    "switch_value",
    "mode",
    "foot_pose",
    "plane",
    "height_difference",
    "reason",
    "timing_ms",
    "foot_clearance",
    "approach_distance",
    "standing_edge_distance",
}
CONFIG = Path(__file__).resolve().parents[1] / "config" / "surface_assessor.yaml"
EXE = Path(sys.executable).parent / "ara-assess"


@pytest.fixture(scope="module")
def step_cloud(tmp_path_factory):
    p = AssessorParams()
    cam = RigidTransform(p.camera_to_base_translation, p.camera_to_base_rotation)
    pts = render_depth([base_surface(Shape([(-0.5, -2, 0.2, 2)])), base_surface(Shape([(0.2, -2, 3, 2)]), -0.07)], cam)
    path = tmp_path_factory.mktemp("cli") / "step.pcd"
    write_pcd(path, pts, height=480)
    return path


def run(capsys, *args) -> tuple[int, dict]:
    rc = main([str(a) for a in args])
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1, out  # exactly one JSON object, nothing else on stdout
    return rc, json.loads(out[0])


def test_json_contract(capsys, step_cloud):
    # reach none: the foothold of most clearance (this view's footholds are beyond the arm's reach,
    # test_reach_choice.py covers that)
    rc, j = run(capsys, step_cloud, "--params", CONFIG, "--set", "reach.method=none", "--json")
    assert rc == 0 and set(j) == KEYS
    assert j["mode"] == "inchworm" and j["switch_value"] is False
    assert j["approach_distance"] == 0.0 and j["standing_edge_distance"] is None
    assert j["plane_available"] and j["area_available"] and not j["height_available"]
    assert j["height_difference"] == pytest.approx(-0.07, abs=0.005)
    pose = j["foot_pose"]
    assert len(pose["position"]) == 3 and len(pose["orientation"]) == 4
    assert np.linalg.norm(pose["orientation"]) == pytest.approx(1.0)
    assert pose["position"][2] == pytest.approx(-0.07, abs=0.01)
    assert set(j["plane"]) == {"normal", "centroid", "inliers"} and j["plane"]["inliers"] > 100
    assert j["timing_ms"]["total"] > 0 and "planes" in j["timing_ms"]


def test_set_and_dotted_params_file(capsys, step_cloud, tmp_path):
    y = tmp_path / "p.yaml"
    y.write_text("surface_assessor:\n  ros__parameters:\n    height.tolerance: 0.1\n")
    rc, j = run(capsys, step_cloud, "--params", y, "--json")
    assert rc == 0 and j["mode"] == "mobile"  # 7 cm now within tolerance
    rc, j = run(capsys, step_cloud, "--json", "--set", "foot.length=0.6", "--set", "foot.width=0.6")
    assert rc == 0 and j["mode"] == "hold" and j["foot_pose"] is None


def test_paper_method_and_plot(capsys, step_cloud, tmp_path):
    png = tmp_path / "out.png"
    rc, j = run(capsys, step_cloud, "--json", "--set", "area.method=paper", "--plot", png)
    assert rc == 0 and j["plane_available"] and "boundary" in j["timing_ms"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("content,rc", [(b"garbage\x00\xff", 1), (None, 1)])
def test_unreadable_cloud_holds(capsys, tmp_path, content, rc):
    p = tmp_path / "bad.pcd"
    if content is not None:
        p.write_bytes(content)
    code, j = run(capsys, p, "--json")
    assert code == rc and j["mode"] == "hold" and "cannot read cloud" in j["reason"]
    assert set(j) == KEYS and j["plane"] is None and j["foot_pose"] is None


@pytest.mark.parametrize(
    "setting", ["voxel_size=-1", "foot.length=abc", "area.method=magic", "nonsense.key=1", "passthrough.min=[1,2]"]
)
def test_absurd_parameters_hold(capsys, step_cloud, setting):
    code, j = run(capsys, step_cloud, "--json", "--set", setting)
    assert code == 2 and j["mode"] == "hold" and j["reason"].startswith("parameter error")


def test_empty_and_all_nan_cloud_files(capsys, tmp_path):
    np.save(tmp_path / "empty.npy", np.zeros((0, 3)))
    code, j = run(capsys, tmp_path / "empty.npy", "--json")
    assert code == 1 and j["mode"] == "hold" and "need at least 3" in j["reason"]
    write_pcd(tmp_path / "nan.pcd", np.full((100, 3), np.nan))
    code, j = run(capsys, tmp_path / "nan.pcd", "--json")
    assert code == 1 and j["mode"] == "hold" and "0 finite" in j["reason"]


def test_console_script(step_cloud):
    out = subprocess.run([str(EXE), str(step_cloud), "--json"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    j = json.loads(out.stdout)
    # the lab's view sees the lower plate only beyond the arm's reach, and not the standing edge
    assert j["mode"] == "hold" and "beyond reach" in j["reason"] and j["approach_distance"] is None


def test_human_readable_output(capsys, step_cloud):
    assert main([str(step_cloud), "--set", "reach.method=none"]) == 0
    out = capsys.readouterr().out
    assert "mode: inchworm" in out and "foot pose" in out and "height difference" in out
    assert "approach distance: 0.000 m  standing edge: none" in out
