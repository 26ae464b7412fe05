"""ara-track-bench: the JSON contract, path files, errors."""

import json
import subprocess
import sys
from pathlib import Path

from ara_mobile.cli import main

KEYS = {"rms_cross_track_m", "max_cross_track_m", "final_error_m", "time_s", "completed"}


def test_json_keys_for_a_standard_path(capsys):
    assert main(["--path", "line", "--json", "--seed", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == KEYS
    assert out["completed"] is True and out["rms_cross_track_m"] < 0.005 and 15 < out["time_s"] < 30


def test_path_file_pure_pursuit_and_seed(tmp_path, capsys):
    f = tmp_path / "xy.csv"
    f.write_text("0,0\n0.3,0\n0.3,0.3\n")
    assert main(["--path-file", str(f), "--controller", "pure_pursuit", "--speed", "0.15", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["completed"] and out["final_error_m"] < 0.01


def test_bad_path_file_exits_2(tmp_path, capsys):
    f = tmp_path / "bad.csv"
    f.write_text("0,0\nfoo,1\n")
    assert main(["--path-file", str(f), "--json"]) == 2
    assert "not a number" in capsys.readouterr().err


def test_console_script_runs():
    exe = Path(sys.executable).parent / "ara-track-bench"
    r = subprocess.run([str(exe), "--path", "square", "--json"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert set(json.loads(r.stdout)) == KEYS
