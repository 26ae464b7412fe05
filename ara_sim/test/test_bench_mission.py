"""The mission benchmark's judgement: wheels off the steel and releases of the only held foot are
counted from a run's bag (written here with rclpy's own serialisation), and each run is classified."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

bag = pytest.importorskip("ara_bringup.bag", reason="ara_bringup is not installed")
from ara_msgs.msg import MagnetState  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402

from ara_sim.world import parse_world  # noqa: E402
from ara_sim.world_gen import draw, world_doc  # noqa: E402

_spec = importlib.util.spec_from_file_location(
    "bench_mission", Path(__file__).resolve().parents[1] / "bench" / "bench_mission.py"
)
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


def pose(x, y=0.0, yaw=0.0, z=0.0):
    m = PoseStamped()
    m.header.frame_id = "world"
    m.pose.position.x, m.pose.position.y, m.pose.position.z = x, y, z
    m.pose.orientation.z, m.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return m


def magnet(foot, mode, on):
    m = MagnetState()
    m.foot, m.mode, m.requested_mode, m.on_surface = foot, mode, mode, on
    return m


def write_bag(path, poses, magnets):
    with bag.BagWriter(path) as w:
        w.add_topic("/ground_truth_pose", "geometry_msgs/msg/PoseStamped")
        w.add_topic("/magnet_state", "ara_msgs/msg/MagnetState")
        t = 1_000_000_000
        for p in poses:
            t += 1000
            w.write("/ground_truth_pose", t, serialize_message(p))
        for m in magnets:
            t += 1000
            w.write("/magnet_state", t, serialize_message(m))


def test_wheels_off_and_only_foot_releases_are_counted(tmp_path):
    spec = draw("step_down", 0)  # the riser at spec.distance, the slabs 0.45 m to each side
    world = parse_world(world_doc(spec), spec.name)
    d = spec.distance
    poses = [
        pose(0.0, spec.offset),
        pose(d - 0.20),  # on the upper slab, front wheels 3 cm short
        pose(d - 0.15),  # front wheels 2 cm past the riser: in the air
        pose(0.0, 0.40),
    ]  # the left wheels off the side edge
    T, U, M = MagnetState.TOUCHED, MagnetState.UNTOUCHED, MagnetState.MOVING
    magnets = [
        magnet(0, T, True),
        magnet(1, T, True),
        magnet(0, M, False),  # the front foot lifts (the rear one holds): fine
        magnet(1, T, True),
        magnet(1, U, True),  # the rear foot released while the front is in the air: counted
        magnet(0, T, True),
        magnet(1, T, True),
        magnet(0, U, True),
        magnet(1, U, True),
    ]  # both released for driving: fine
    write_bag(tmp_path / "bag", poses, magnets)
    c = bench.bag_checks(tmp_path / "bag", world)
    assert c["bag"] == "ok" and c["poses"] == 4
    assert c["wheels_off"] == 2
    assert c["only_foot_releases"] == 1


def test_a_missing_bag_is_reported_not_raised(tmp_path):
    spec = draw("wall", 0)
    c = bench.bag_checks(tmp_path / "nothing", parse_world(world_doc(spec), spec.name))
    assert c["bag"] != "ok" and c["wheels_off"] == 0


def _report(success, ending, jumps, feet_held, decisions=()):
    return {
        "success": success,
        "ending": ending,
        "jumps_done": jumps,
        "both_feet_held": feet_held,
        "decisions": [
            {"t_s": t, "from_state": a, "to_state": b, "event": e, "reason": r} for t, a, b, e, r in decisions
        ],
        "stop_reason": "x",
    }


def test_runs_are_judged_by_their_kind():
    ok = {"poses": 1, "wheels_off": 0, "only_foot_releases": 0, "bag": "ok"}
    crossed = _report(True, "success", 1, False, [(40.0, "INCHWORM", "MOBILE", "jump_done", "jump")])
    held = _report(True, "hold", 0, True, [(30.0, "ASSESS", "HOLD", "assessment", "out of reach")])
    stale = _report(False, "hold", 0, True, [(10.0, "MOBILE", "HOLD", "stale_input", "stale")])
    wall, gap, up = draw("wall", 0), draw("gap", 0), draw("step_up", 0)
    r = bench.judge(wall, crossed, ok)
    assert r["ok"] and r["crossed"] and r["time_to_cross_s"] == 40.0
    assert not bench.judge(wall, held, ok)["ok"]  # a crossable world held: a failure
    assert bench.judge(gap, held, ok)["ok"] and not bench.judge(gap, crossed, ok)["ok"]
    assert bench.judge(up, crossed, ok)["ok"] and bench.judge(up, held, ok)["ok"]
    r = bench.judge(wall, stale, ok)
    assert not r["ok"] and r["phase"] == "MOBILE" and r["event"] == "stale_input"
    assert not bench.judge(wall, None, ok)["ok"]  # no report
