"""Command-line tools: ``ara-plan-jump`` (plan one jump from a scene file) and ``ara-worm-bench``.

ara-plan-jump --scene SCENE.json [--seed S] [--json]
    SCENE = {"standing_surface": BOX, "target_surface": BOX, "obstacles": [BOX, ...],
             "target_foot_pose": {"position": [x, y, z], "orientation": [qx, qy, qz, qw]},
             "start_joints": [6]}    BOX = {"center", "orientation", "size": [lx, ly, lz]}, +z face = surface.
    Prints {"success", "reason", "planning_time_s", "trajectory": {"joint_names", "points": [...]}}.
    Exit status 0 planned, 1 no plan, 2 bad input.

ara-worm-bench --scenarios N --seed S [--json]
    Random scenarios; RRTConnect once (the lab's approach) vs the full planner, side by side.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import sys
import time

import numpy as np

from .configurations import P_CONV
from .ik import IKSolver
from .planner import REASON_BAD_INPUT, JumpPlanner, PlannerConfig, PlanResult
from .robot_model import default_model
from .scene import Scene, SceneError
from .validation import validate_jump


def _print_json(obj) -> None:
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def plan_jump_main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="ara-plan-jump", description="Plan one inch-worm foot motion for a scene.")
    ap.add_argument("--scene", required=True, help="scene JSON file (standing sole frame, metres)")
    ap.add_argument("--seed", type=int, default=None, help="seed of the IK restarts (OMPL keeps its own)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--time-limit", type=float, default=None, help="[s] per RRTConnect attempt")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        scene = Scene.load(args.scene)
        if scene.target_foot_pose is None:
            raise SceneError("scene lacks target_foot_pose")
    except SceneError as exc:
        res = PlanResult(False, REASON_BAD_INPUT, str(exc), time.perf_counter() - t0)
        _emit(res, args.json)
        return 2
    start = scene.start_joints if scene.start_joints is not None else np.array(P_CONV)
    cfg = PlannerConfig()
    if args.time_limit is not None:
        cfg.attempt_time = args.time_limit
    res = JumpPlanner(default_model(), cfg).plan(scene, start, scene.target_foot_pose, seed=args.seed)
    _emit(res, args.json)
    if res.reason == REASON_BAD_INPUT:
        return 2
    return 0 if res.success else 1


def _emit(res: PlanResult, as_json: bool) -> None:
    if as_json:
        _print_json(res.to_dict())
        return
    print(f"{'OK' if res.success else 'FAILED'} ({res.reason}): {res.message}  [{res.planning_time_s:.3f} s]")
    if res.trajectory is not None:
        print(
            f"{len(res.trajectory.times)} points, {res.trajectory.duration:.2f} s, "
            f"{res.trajectory.path_length():.2f} rad"
        )


# ---- benchmark ------------------------------------------------------------------------------------------
REFERENCE = dict(goal_count=40, goal_ik_timeout=3.0, attempts=6, attempt_time=2.8, max_planning_time=60.0)
METHODS = ("full", "full_without_start_fix", "rrtconnect_once", "full_without_approach_fix")
# The full planner with the approach tracked at one fixed orientation in unrefined 5 mm steps (see
# PlannerConfig.approach_refine / approach_free_yaw): what that tracking buys, on the same scenes.
WITHOUT_APPROACH_FIX = dict(approach_refine=0, approach_free_yaw=False)


def _stats(rows, key) -> dict:
    solv = [r for r in rows if r["solvable"]]
    ok = [r for r in solv if r[key]["success"]]
    times = [r[key]["time"] for r in solv]
    cpu = [r[key]["cpu"] for r in solv]
    lengths = [r[key]["length"] for r in ok]
    return {
        "scenarios": len(rows),
        "solvable": len(solv),
        "success_rate": (len(ok) / len(solv)) if solv else None,
        "median_time_s": float(np.median(times)) if times else None,
        "p95_time_s": float(np.percentile(times, 95)) if times else None,
        "mean_path_length_rad": float(np.mean(lengths)) if lengths else None,
        # The machine is shared: CPU time next to the wall-clock planning time.
        "median_cpu_time_s": float(np.median(cpu)) if cpu else None,
        "p95_cpu_time_s": float(np.percentile(cpu, 95)) if cpu else None,
        "invalid_trajectories": sum(1 for r in rows if r[key]["invalid"]),
    }


def run_benchmark(n: int, seed: int, progress=None, near_contact: float = 0.3) -> dict:
    """The ``ara-worm-bench`` result dict for ``n`` random scenarios.

    A fraction ``near_contact`` of them start near contact (``scenarios.near_contact_start``: the
    folded foot 1.5-8 mm from the standing foot, or the foot 0.3-4 mm off a box) instead of P_conv;
    ``full_without_start_fix`` is the full planner with ``fix_start`` off (the planner before the
    start-state fixing), ``full_without_approach_fix`` the full planner with the approach tracked at a
    fixed orientation in unrefined steps, on the same scenarios in the same run.
    """
    from .scenarios import START_KINDS, draw_ik, near_contact_start, random_scenario

    model = default_model()
    # Three streams: the scenario set is a function of ``seed`` alone (the draw's IK budgets count
    # clock readings, see scenarios.CountingClock), whatever the planners' timings do to theirs.
    scene_rng = random.Random(seed)
    rng = random.Random(seed + 0x5EED)
    draw = draw_ik(model)
    start_rng = random.Random(seed + 0x57A27)  # the near-contact starts: a fourth stream
    judge = JumpPlanner(model, ik=draw_ik(model))  # the "hard" classification, deterministic too

    # The planners budget on the CPU clock, as the planner node does (ik_clock: cpu): on this shared
    # machine the wall clock measured the neighbours' load, not the planner (planning_time_s is wall).
    def cpu_ik():
        return IKSolver(model, clock=time.process_time)

    full = JumpPlanner(model, ik=cpu_ik())
    before = JumpPlanner(model, PlannerConfig(fix_start=False), ik=cpu_ik())
    fixed_approach = JumpPlanner(model, PlannerConfig(**WITHOUT_APPROACH_FIX), ik=cpu_ik())
    unpadded = JumpPlanner(model, PlannerConfig(padding=0.0), ik=cpu_ik())  # a second reference (near contact)
    rows = []
    for i in range(n):
        sc = None
        while sc is None:  # a kind whose draws all missed: draw another
            try:
                sc = random_scenario(model, scene_rng, ik=draw)
            except RuntimeError:
                continue
        start_kind = "p_conv"
        if start_rng.random() < near_contact:
            kind = start_rng.choice(START_KINDS)
            q = near_contact_start(model, sc.scene, start_rng, kind)
            if q is not None:
                sc.scene.start_joints, start_kind = q, kind
        scene, target, start = sc.scene, sc.scene.target_foot_pose, sc.scene.start_joints
        row = {"kind": sc.kind, "start": start_kind}
        for key, planner, kwargs in (
            ("full", full, {}),
            ("full_without_start_fix", before, {}),
            (
                "rrtconnect_once",
                full,
                dict(goal_count=1, attempts=1, try_direct=False, check_approach=False, attempt_time=1.0),
            ),
            ("full_without_approach_fix", fixed_approach, {}),
        ):
            c0 = time.process_time()
            res = planner.plan(scene, start, target, seed=rng.randrange(1 << 30), **kwargs)
            cpu = time.process_time() - c0
            invalid = False
            length = 0.0
            if res.success:
                errs = validate_jump(model, scene, res.trajectory, target, start)
                invalid = bool(errs)
                length = res.trajectory.path_length()
            row[key] = {
                "success": res.success and not invalid,
                "time": res.planning_time_s,
                "cpu": cpu,
                "length": length,
                "invalid": invalid,
                "reason": res.reason,
            }
        solvable = any(row[k]["success"] for k in METHODS)
        if not solvable:  # a path found by any is proof; otherwise the long reference runs decide
            refs = [full] + ([unpadded] if start_kind != "p_conv" else [])
            for ref_planner in refs:
                ref = ref_planner.plan(scene, start, target, seed=rng.randrange(1 << 30), **_ref_kwargs(full))
                solvable = ref.success and not validate_jump(model, scene, ref.trajectory, target, start)
                if solvable:
                    break
        row["solvable"] = solvable
        row["hard"] = _is_hard(judge, scene, start, target, random.Random(seed * 100003 + i))
        rows.append(row)
        if progress:
            progress(i, row)
    out = {}
    for key in METHODS:
        s = _stats(rows, key)
        s["hard"] = _stats([r for r in rows if r["hard"]], key)
        s["near_contact"] = _stats([r for r in rows if r["start"] != "p_conv"], key)
        s["reasons"] = _reasons(rows, key)
        out[key] = s
    out["kinds"] = {k: sum(1 for r in rows if r["kind"] == k) for k in sorted({r["kind"] for r in rows})}
    out["starts"] = {k: sum(1 for r in rows if r["start"] == k) for k in sorted({r["start"] for r in rows})}
    out["seed"] = seed
    out["load_average"] = os.getloadavg()[0]
    return out


def _reasons(rows, key) -> dict:
    """Failure reasons over the solvable scenarios a method missed."""
    out: dict = {}
    for r in rows:
        if r["solvable"] and not r[key]["success"]:
            why = "invalid_trajectory" if r[key]["invalid"] else r[key]["reason"]
            out[why] = out.get(why, 0) + 1
    return out


def _ref_kwargs(planner: JumpPlanner) -> dict:
    """The reference: every IK goal it finds in 3 s, then six 2.8 s searches (about 20 s in all)."""
    return dict(
        goal_count=REFERENCE["goal_count"],
        goal_timeout=REFERENCE["goal_ik_timeout"],
        attempts=REFERENCE["attempts"],
        attempt_time=REFERENCE["attempt_time"],
        max_planning_time=REFERENCE["max_planning_time"],
    )


def _is_hard(planner: JumpPlanner, scene, start, target, rng) -> bool:
    """Hard: the straight joint-space line from the start to every pre-contact IK goal collides."""
    plan_c, contact_c, _ = planner.checkers(scene)
    goals, _ = planner.find_goals(
        scene, target, start, plan_c, contact_c, rng, count=8, timeout=0.3, check_approach=False
    )
    return bool(goals) and not any(plan_c.motion_valid(start, g[0], planner.config.check_resolution) for g in goals)


def worm_bench_main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="ara-worm-bench", description="RRTConnect once vs the full jump planner.")
    ap.add_argument("--scenarios", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--near-contact",
        type=float,
        default=0.3,
        help="fraction of scenarios starting near contact (folded foot, foot against a box)",
    )
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.scenarios < 1:
        ap.error("--scenarios must be >= 1")
    if not (0.0 <= args.near_contact <= 1.0):
        ap.error("--near-contact must be in [0, 1]")

    def progress(i, row):
        if not args.json:
            print(
                f"{i:4d} {row['kind']:10s} {row['start']:7s} full={row['full']['success']!s:5s} "
                f"{row['full']['time']:.3f}s before={row['full_without_start_fix']['success']!s:5s} "
                f"once={row['rrtconnect_once']['success']!s:5s} {row['rrtconnect_once']['time']:.3f}s "
                f"fixed_approach={row['full_without_approach_fix']['success']!s:5s} "
                f"solvable={row['solvable']} hard={row['hard']}",
                file=sys.stderr,
            )

    res = run_benchmark(args.scenarios, args.seed, progress, near_contact=args.near_contact)
    if args.json:
        _print_json(res)
    else:
        for key in METHODS:
            s = res[key]
            h = s["hard"]
            nc = s["near_contact"]
            print(
                f"{key:25s} success {_pct(s['success_rate'])} of {s['solvable']} solvable, median "
                f"{_f(s['median_time_s'])} s, p95 {_f(s['p95_time_s'])} s (CPU {_f(s['median_cpu_time_s'])} / "
                f"{_f(s['p95_cpu_time_s'])} s), path {_f(s['mean_path_length_rad'])} rad"
                f" | hard: {_pct(h['success_rate'])} of {h['solvable']}"
                f" | near contact: {_pct(nc['success_rate'])} of {nc['solvable']} | invalid "
                f"{s['invalid_trajectories']}"
            )
    return 0


def _pct(v):
    return "  n/a" if v is None else f"{100 * v:5.1f} %"


def _f(v):
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3f}"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(plan_jump_main())
