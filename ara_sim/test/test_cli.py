"""ara-sim: check, markers (a YAML marker map), render (PNG files), errors as exit code 2."""

import cv2
import numpy as np
import yaml

from ara_sim.cli import main


def test_check_markers_render_and_errors(tmp_path, capsys):
    assert main(["check", "step_down"]) == 0
    out = capsys.readouterr().out
    assert "surface lower" in out and "holes 1" in out and "marker   3" in out
    assert main(["markers", "two_slabs"]) == 0
    doc = yaml.safe_load(capsys.readouterr().out)
    assert doc["frame"] == "world" and [m["id"] for m in doc["markers"]] == [0, 1, 2]
    np.testing.assert_allclose(doc["markers"][2]["position"], [1.30, 0.0, 0.45])
    png = tmp_path / "f.png"
    assert main(["render", "ibeam", "-o", str(png), "--seed", "1"]) == 0
    rgb = cv2.imread(str(png))
    depth = cv2.imread(str(tmp_path / "f_depth.png"), cv2.IMREAD_UNCHANGED)
    assert rgb.shape == (480, 640, 3) and depth.dtype == np.uint16
    assert 300 < np.median(depth[depth > 0]) < 1500  # [mm] the deck and the flange ahead
    assert main(["plot", "two_slabs", "-o", str(tmp_path / "w.png")]) == 0
    fig = cv2.imread(str(tmp_path / "w.png"))
    assert fig is not None and fig.shape[0] > 300 and fig.std() > 10
    bad = tmp_path / "bad.yaml"
    bad.write_text("surfaces: []\nrobot: {surface: a, position: [0, 0, 0]}\n")
    assert main(["check", str(bad)]) == 2
    assert "non-empty list" in capsys.readouterr().err
