"""The reach model against the planner itself: what it calls reachable is planned, what it calls
unreachable is refused; the table's queries, margins, reasons and bad input; ara-reach-table."""

import dataclasses
import math
import random
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ara_inchworm.configurations import P_CONV
from ara_inchworm.ik import IKSolver
from ara_inchworm.planner import JumpPlanner
from ara_inchworm.reach import FRONT, LEVEL, REAR, WALL, ReachError, ReachModel, ReachTable
from ara_inchworm.reach_table import CellChecker
from ara_inchworm.robot_model import SOLE_FLIP, base_swapped_model, default_model, make_transform, rpy_to_matrix
from ara_inchworm.scene import plates_scene

M = default_model()
BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def model():
    return ReachModel.default()


def planners():
    # as the planner node: IK budgets on the CPU clock, one planner per standing foot
    return {
        REAR: JumpPlanner(M, ik=IKSolver(M, clock=time.process_time)),
        FRONT: JumpPlanner(base_swapped_model(M), ik=IKSolver(base_swapped_model(M), clock=time.process_time)),
    }


def tip_of(model: ReachModel, position, yaw, normal, standing, frame="base_link"):
    """The chain tip's pose (standing URDF frame) for a flat foot as the node builds it from a goal."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    x = model.axis_of(yaw, n, standing, frame)
    pose = make_transform(np.column_stack([x, np.cross(n, x), n]), position)  # surface_normal convention
    if frame == "base_link":
        x0 = 0.5 * model.foot_separation * (-1 if standing == REAR else 1)
        pose = make_transform(np.eye(3), [-x0, 0, 0]) @ pose
    urdf_in_foot = make_transform(rpy_to_matrix(0, 0, math.pi if standing == REAR else 0.0), [0, 0, 0])
    return np.linalg.inv(urdf_in_foot) @ pose @ SOLE_FLIP


def plan(planners, model, position, yaw, normal=(0, 0, 1), standing=REAR, frame="base_link", seed=0):
    tip = tip_of(model, position, yaw, normal, standing, frame)
    return planners[standing].plan(plates_scene(tip), np.array(P_CONV), tip, seed=seed)


def test_the_shipped_table_is_found_and_covers_both_feet(model):
    fams = model.table.families
    assert {(REAR, LEVEL), (REAR, WALL), (FRONT, LEVEL)} <= set(fams)
    for f in fams.values():
        assert f.reach.any() and not f.reach.all()
        assert np.all(np.isfinite(f.yaw[f.reach])) and np.all(np.isnan(f.yaw[~f.reach]))
    assert model.table.meta.get("precontact_offset") == pytest.approx(0.04)


def test_reach_on_the_papers_7cm_step(model):
    near = model.query([0.25, 0.0, -0.07], None, [0, 0, 1])
    assert near.reachable, near.reason
    assert abs(near.yaw) < 0.05  # straight ahead: the foot points ahead
    lo, hi = model.s_limits([0, 0, 1], [0.25, 0.0, -0.07])
    # the far limit, standing-foot frame: 0.11 m (half the feet's separation) more than from base_link
    assert 0.40 <= hi <= 0.45 and lo < 0.30
    far = model.query([hi - 0.11 + 0.03, 0.0, -0.07], 0.0, [0, 0, 1])
    assert not far.reachable
    assert "beyond reach" in far.reason and "dz -0.070" in far.reason
    assert far.s_max == pytest.approx(hi)


def test_reachable_footholds_are_planned_and_unreachable_ones_refused(model):
    """Sampled from the table: every one called reachable plans, every one beyond the reach (or at a
    yaw the arm does not reach there) is refused by JumpPlanner.plan."""
    pl = planners()
    rng = random.Random(3)
    f = model.table.families[(REAR, LEVEL)]
    ok = []
    while len(ok) < 6:
        p = [rng.uniform(0.05, 0.33), rng.uniform(-0.06, 0.06), rng.choice([0.0, -0.04, -0.07, -0.12, 0.04])]
        r = model.query(p, None, [0, 0, 1])
        if r.reachable:
            ok.append((p, r.yaw))
    for p, yaw in ok:
        res = plan(pl, model, p, yaw)
        assert res.success, f"{p} yaw {yaw:.3f}: called reachable, planner: {res.reason}: {res.message}"
    bad = []
    for dz, y in ((-0.07, 0.0), (0.0, 0.03), (-0.12, -0.04)):
        _, hi = model.s_limits([0, 0, 1], [0.2, y, dz])
        p = [hi - 0.11 + 0.03, y, dz]
        r = model.query(p, None, [0, 0, 1])
        assert not r.reachable and "beyond reach" in r.reason
        bad.append((p, 0.0))
    # at a reachable place, a yaw far from the one the arm reaches there
    p, yaw = ok[0]
    r = model.query(p, yaw + 0.4, [0, 0, 1])
    assert not r.reachable and "yaw" in r.reason
    bad.append((p, yaw + 0.4))
    assert f.reach.any()
    for p, yaw in bad:
        res = plan(pl, model, p, yaw)
        assert not res.success, f"{p} yaw {yaw:.3f}: called unreachable, but planned"


WALL_N = [-1.0, 0.0, 0.0]  # a wall ahead, facing the robot (base_link)


def test_walls_and_steps_reachable_is_planned_unreachable_refused(model):
    """The wall family and a step up / down against JumpPlanner.plan: where two_slabs meets its wall
    (0.41-0.48 m ahead of base_link, 0.19-0.25 m up), sideways on a wall at the yaw the table gives,
    7 cm lower / 5 cm higher; and above the wall's reach, low and sideways on it, beyond the step-up
    reach: refused."""
    pl = planners()
    ok = []
    # two_slabs' band, straight ahead: the table reaches all of it
    for x, z in ((0.41, 0.19), (0.48, 0.25)):
        r = model.query([x, 0.0, z], None, WALL_N)
        assert r.reachable and r.family == WALL, r.reason
        ok.append(([x, 0.0, z], r.yaw, WALL_N))
    # sideways on the wall: the foot turned as the table says (on a wall the yaw follows the offset)
    side = [model.query([0.44, 0.03, z], None, WALL_N) for z in np.arange(0.24, 0.40, 0.02)]
    hit = [(r.s, r) for r in side if r.reachable]
    assert hit, [r.reason for r in side]
    r = hit[len(hit) // 2][1]
    assert abs(r.yaw) > 0.1  # turned: the lateral offset is reached with the yaw
    ok.append(([0.44, 0.03, r.s], r.yaw, WALL_N))
    # a step up of 5 cm and a step down of 7 cm, 0.27 m ahead of base_link
    for dz in (0.05, -0.07):
        r = model.query([0.27, 0.0, dz], None, [0, 0, 1])
        assert r.reachable and r.family == LEVEL, r.reason
        ok.append(([0.27, 0.0, dz], r.yaw, [0, 0, 1]))
    for p, yaw, n in ok:
        res = plan(pl, model, p, yaw, normal=n)
        assert res.success, f"{p} yaw {yaw:.3f} on {n}: called reachable, planner: {res.reason}: {res.message}"

    bad = []
    # above the wall's reach straight ahead
    _, hi = model.s_limits(WALL_N, [0.44, 0.0, 0.3])
    high = model.query([0.44, 0.0, hi + 0.04], 0.0, WALL_N)
    assert not high.reachable and "beyond reach" in high.reason and "wall" in high.reason
    bad.append(([0.44, 0.0, hi + 0.04], 0.0, WALL_N))
    # low on the wall and 4 cm sideways
    low = model.query([0.44, 0.04, 0.10], None, WALL_N)
    assert not low.reachable, low.reason
    bad.append(([0.44, 0.04, 0.10], 0.0, WALL_N))
    # a 5 cm step up, 3 cm beyond the reach there
    _, hi = model.s_limits([0, 0, 1], [0.2, 0.0, 0.05])
    up = model.query([hi - 0.11 + 0.03, 0.0, 0.05], None, [0, 0, 1])
    assert not up.reachable and "beyond reach" in up.reason and "dz +0.050" in up.reason
    bad.append(([hi - 0.11 + 0.03, 0.0, 0.05], 0.0, [0, 0, 1]))
    for p, yaw, n in bad:
        res = plan(pl, model, p, yaw, normal=n)
        assert not res.success, f"{p} yaw {yaw:.3f} on {n}: called unreachable, but planned"


def test_follow_step_and_wall(model):
    pl = planners()
    # the follow step: the front foot stands, the rear one lands 0.30 m behind it on the same plane
    r = model.query([-0.30, 0.0, 0.0], 0.0, [0, 0, 1], standing=FRONT, frame="foot")
    assert r.reachable, r.reason
    res = plan(pl, model, [-0.30, 0.0, 0.0], r.yaw, standing=FRONT, frame="foot")
    assert res.success, res.message
    far = model.query([-0.62, 0.0, 0.0], 0.0, [0, 0, 1], standing=FRONT, frame="foot")
    assert not far.reachable
    # a wall 0.41 m ahead of base_link (0.52 m of the rear foot), facing the robot, as in two_slabs:
    # reachable from 0.2 to 0.4 m up, straight ahead at yaw 0 (the foot's length up the wall)
    found = [(z, model.query([0.41, 0.0, z], None, WALL_N)) for z in np.arange(0.2, 0.42, 0.02)]
    assert all(r.family == WALL and r.reachable for _, r in found), [r.reason for _, r in found]
    assert all(abs(r.yaw) < 0.02 for _, r in found)
    high = model.query([0.41, 0.0, 0.70], 0.0, WALL_N)
    assert not high.reachable and "wall" in high.reason
    near = model.query([0.15, 0.0, 0.18], 0.0, WALL_N)
    assert not near.reachable and "outside the reach table" in near.reason


def test_yaw_across_ik_branches_is_not_interpolated(model):
    """Where the cells around a point hold yaws of different IK branches (one at -0.5, the next at
    +0.3 rad), no yaw in between is known to be reachable: unreachable, and the reason says so."""
    g = dataclasses.replace(model.table.families[(REAR, WALL)])
    g.yaw = g.yaw.copy()
    fake = ReachTable({(REAR, WALL): g}, dict(model.table.meta))
    i = int(np.argmin(np.abs(g.c + 0.53)))
    k = int(np.argmin(np.abs(g.t)))
    js = np.flatnonzero(g.reach[i, :, k])
    j = int(js[len(js) // 2])
    g.yaw[i, j, k], g.yaw[i, j + 1, k] = -0.5, 0.3
    m = ReachModel(fake)
    x = -float(g.c[i]) - 0.11
    mid = 0.5 * float(g.s[j] + g.s[j + 1])
    r = m.query([x, 0.0, mid], None, WALL_N)
    assert not r.reachable and "branch" in r.reason
    # the same point on the shipped table (one branch) is reachable
    assert model.query([x, 0.0, mid], None, WALL_N).reachable


def test_margin_shrinks_the_region(model):
    wide = ReachModel(model.table, margin=0.0)
    tight = ReachModel(model.table, margin=0.04)
    _, hi0 = wide.s_limits([0, 0, 1], [0.2, 0.0, -0.07])
    _, hi4 = tight.s_limits([0, 0, 1], [0.2, 0.0, -0.07])
    assert hi4 <= hi0 - 0.039
    p = [hi0 - 0.11 - 0.01, 0.0, -0.07]
    assert wide.query(p, None, [0, 0, 1]).reachable
    assert not tight.query(p, None, [0, 0, 1]).reachable


def test_vectorised_query_agrees_with_single_queries(model):
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(0.0, 0.45, 40), rng.uniform(-0.1, 0.1, 40), np.full(40, -0.05)])
    ok, yaw, _ = model.evaluate(pts, [0, 0, 1])
    for i, p in enumerate(pts):
        r = model.query(p, None, [0, 0, 1])
        assert r.reachable == ok[i]
        if r.reachable:
            assert r.yaw == pytest.approx(yaw[i])
    assert ok.any() and not ok.all()


@pytest.mark.parametrize("family, normal", [(LEVEL, [0, 0, 1]), (WALL, [-1, 0, 0])])
def test_only_points_inside_the_family_grid_are_reachable(model, family, normal):
    # family_coords' grid test is the cheap pre-filter of reach_choice: it must never drop a point
    # evaluate calls reachable, and the coordinates must be evaluate's
    rng = np.random.default_rng(2)
    pts = np.column_stack([rng.uniform(-0.1, 0.8, 3000), rng.uniform(-0.2, 0.2, 3000), rng.uniform(-0.15, 0.6, 3000)])
    if family == LEVEL:
        pts[:, 2] = rng.uniform(-0.12, 0.08, 3000)
    ok, _, (fam, c, s, t, _, _) = model.evaluate(pts, normal, reasons=False)
    assert fam == family and ok.any()
    c2, s2, t2, inside = model.family_coords(pts, family)
    assert np.allclose(c, c2) and np.allclose(s, s2) and np.allclose(t, t2)
    assert not (ok & ~inside).any() and (inside & ~ok).any()


def test_tilted_and_out_of_table_planes_say_why(model):
    r = model.query([0.25, 0.0, 0.0], 0.0, [math.sin(0.7), 0, math.cos(0.7)])
    assert not r.reachable and "tilted 40 deg" in r.reason
    deep = model.query([0.2, 0.0, -0.30], 0.0, [0, 0, 1])
    assert not deep.reachable and "outside the reach table" in deep.reason


def test_bad_input_gets_a_clear_error(model, tmp_path):
    with pytest.raises(ReachError):
        model.query([float("nan"), 0, 0], 0.0, [0, 0, 1])
    with pytest.raises(ReachError):
        model.query([0.2, 0, 0], 0.0, [0, 0, 0])
    with pytest.raises(ReachError):
        model.query([0.2, 0, 0], 0.0, [0, 0, 1], frame="odom")
    with pytest.raises(ReachError):
        model.query([0.2, 0, 0], 0.0, [0, 0, 1], standing="left")
    with pytest.raises(ReachError, match="ara-reach-table"):
        ReachTable.load(tmp_path / "none.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ReachError):
        ReachTable.load(tmp_path / "junk.npz")
    with pytest.raises(ReachError):
        ReachModel(model.table, margin=-1.0)


def test_cell_checker_is_the_planners_goal_test():
    c = CellChecker(M, JumpPlanner(M).config)
    ok, yaw = c.check(LEVEL, -0.07, 0.36, 0.0)
    assert ok and abs(yaw) < 0.05
    assert c.check(LEVEL, -0.07, 0.52, 0.0) == (False, pytest.approx(float("nan"), nan_ok=True))


def test_reach_table_command(tmp_path):
    out = tmp_path / "t.npz"
    p = subprocess.run(
        [str(BIN / "ara-reach-table"), "--quick", "--out", str(out)], capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0, p.stderr[-2000:]
    t = ReachTable.load(out)
    f = t.families[(REAR, LEVEL)]
    assert f.reach.any() and not f.reach.all()
    bad = subprocess.run(
        [str(BIN / "ara-reach-table"), "--budget", "-1", "--out", str(out)], capture_output=True, text=True, timeout=60
    )
    assert bad.returncode == 2 and "budget" in bad.stderr and "Traceback" not in bad.stderr
