"""ara-plan-jump and ara-worm-bench as installed console scripts."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from ara_inchworm.robot_model import default_model
from ara_inchworm.scene import Scene
from ara_inchworm.trajectory import Trajectory
from ara_inchworm.validation import validate_jump

BIN = Path(sys.executable).parent
DATA = Path(__file__).parent / "data"
M = default_model()


def run(*args, timeout=120):
    return subprocess.run([str(BIN / args[0]), *args[1:]], capture_output=True, text=True, timeout=timeout)


def test_plan_jump_json_is_a_valid_trajectory():
    scene_file = DATA / "hard_step_down.json"
    p = run("ara-plan-jump", "--scene", str(scene_file), "--seed", "5", "--json")
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout)
    assert out["success"] is True and isinstance(out["reason"], str) and out["planning_time_s"] > 0
    traj = out["trajectory"]
    assert traj["joint_names"] == M.joint_names
    sc = Scene.load(scene_file)
    pos = np.array([pt["positions"] for pt in traj["points"]])
    times = np.array([pt["time_from_start"] for pt in traj["points"]])
    tr = Trajectory(traj["joint_names"], pos, times)
    assert validate_jump(M, sc, tr, sc.target_foot_pose, sc.start_joints) == []


def test_plan_jump_bad_scene_and_unreachable(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"standing_surface": {"center": [0, 0], "size": [1, 1, 1]}}')
    p = run("ara-plan-jump", "--scene", str(bad), "--json")
    assert p.returncode == 2
    out = json.loads(p.stdout)
    assert out["success"] is False and out["reason"] == "bad_input"
    bad.write_text("not json")
    assert run("ara-plan-jump", "--scene", str(bad), "--json").returncode == 2
    sc = json.loads((DATA / "hard_step_down.json").read_text())
    sc["target_foot_pose"]["position"] = [-3.0, 0.0, 0.0]
    far = tmp_path / "far.json"
    far.write_text(json.dumps(sc))
    p = run("ara-plan-jump", "--scene", str(far), "--json")
    assert p.returncode == 1
    out = json.loads(p.stdout)
    assert out["success"] is False and out["reason"] == "unreachable" and out["trajectory"]["points"] == []


def test_worm_bench_json_keys():
    # --near-contact 1: both scenarios start near contact (folded foot / foot against a box)
    p = run("ara-worm-bench", "--scenarios", "2", "--seed", "3", "--near-contact", "1", "--json", timeout=200)
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout)
    assert sum(v for k, v in out["starts"].items() if k != "p_conv") >= 1
    for key in ("full", "full_without_start_fix", "rrtconnect_once", "full_without_approach_fix"):
        s = out[key]
        for k in (
            "success_rate",
            "median_time_s",
            "p95_time_s",
            "mean_path_length_rad",
            "scenarios",
            "solvable",
            "median_cpu_time_s",
            "hard",
        ):
            assert k in s
        assert s["scenarios"] == 2
        for k in ("success_rate", "median_time_s", "p95_time_s", "mean_path_length_rad", "scenarios", "solvable"):
            assert k in s["hard"] and k in s["near_contact"]
        assert s["invalid_trajectories"] == 0
