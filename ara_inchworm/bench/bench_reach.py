"""Reach of a flat foot at its far end: what limits it, and the planner over the paper's 7 cm step.

1. Far end (rear foot standing, foot straight ahead, exact yaw, the planner node's plates scene, IK
   seeded from P_CONV), by a 1 cm scan and bisection to 2.5 mm, for: the contact pose alone
   (collision-free in touch), the 4 cm pre-contact pose along the normal with its straight approach
   (the planner's goal test), the same set back 3 cm towards the standing foot (``precontact_back``),
   and lifted 2 cm only.
2. ``JumpPlanner.plan`` from MOBILE and from P_CONV over a 7 cm step whose edge is 0.29 m from the
   standing foot (blocks), with and without ``precontact_back``.

Distances are from the standing foot (base_link = minus half the feet's separation, 0.11 m).
Budgets count clock readings (deterministic); the planner runs on the CPU clock as the node.

Usage: bench_reach.py [heights...]   (default +0.04 0 -0.04 -0.07 -0.12)
"""

from __future__ import annotations

import random
import sys
import time

import numpy as np

from ara_inchworm.configurations import MOBILE, P_CONV
from ara_inchworm.ik import IKSolver
from ara_inchworm.planner import JumpPlanner, PlannerConfig, precontact_pose
from ara_inchworm.reach import LEVEL
from ara_inchworm.reach_table import CellChecker
from ara_inchworm.robot_model import default_model, make_transform
from ara_inchworm.scene import Box, Scene, foot_on_surface_pose, plates_scene

M = default_model()


def far_end(ok, lo=0.30, hi=0.56) -> float:
    """Last s of the first reachable run (1 cm scan from ``lo``), bisected to 2.5 mm."""
    s, last = lo, None
    while s <= hi:
        if ok(s):
            last = s
        elif last is not None:
            break
        s = round(s + 0.01, 4)
    if last is None:
        return float("nan")
    a, b = last, last + 0.01
    while b - a > 0.0026:
        m = 0.5 * (a + b)
        a, b = (m, b) if ok(m) else (a, m)
    return a


def main(argv) -> int:
    heights = [float(v) for v in argv] or [0.04, 0.0, -0.04, -0.07, -0.12]
    ck = CellChecker(M, PlannerConfig(), budget=0.15)
    pl = ck.planner

    def contact(c, s):
        tip = ck.target(LEVEL, c, s, 0.0)
        _, cc, _ = pl.checkers(plates_scene(tip))
        return bool(
            ck.ik.solve_many(
                tip,
                1,
                seed=np.array(P_CONV),
                yaw_tolerance=0.0,
                timeout=0.15,
                rng=random.Random(1),
                accept=cc.is_valid,
                patience=12,
            )
        )

    def pre(c, s, up=0.04, back=0.0):
        tip = ck.target(LEVEL, c, s, 0.0)
        pc, cc, _ = pl.checkers(plates_scene(tip))
        found = []

        def accept(q):
            if pc.first_collision(q) is None and pl.approach_from(q, tip, cc, up, back) is not None:
                found.append(q)
                return True
            return False

        ck.ik.solve_many(
            precontact_pose(tip, up, back),
            1,
            seed=np.array(P_CONV),
            yaw_tolerance=0.0,
            timeout=0.15,
            rng=random.Random(1),
            accept=accept,
            patience=12,
        )
        return bool(found)

    t0, c0 = time.perf_counter(), time.process_time()
    print(
        "far end [m from the standing foot]: height | contact pose | pre-contact 4 cm along the normal | "
        "set back 3 cm | lifted 2 cm"
    )
    for c in heights:
        r = [
            far_end(lambda s, c=c: contact(c, s)),
            far_end(lambda s, c=c: pre(c, s)),
            far_end(lambda s, c=c: pre(c, s, back=0.03)),
            far_end(lambda s, c=c: pre(c, s, up=0.02)),
        ]
        print(f"{c:+.2f} | " + " | ".join(f"{v:.4f}" for v in r), flush=True)

    def step_scene(edge=0.29, h=0.07):
        stand = Box(
            make_transform(np.eye(3), [(0.3 - edge) / 2, 0, -0.15]),
            np.array([0.3 + edge, 0.8, 0.3]),
            "standing_surface",
        )
        low = Box(make_transform(np.eye(3), [-edge - 0.3, 0, -h - 0.15]), np.array([0.6, 0.8, 0.3]), "target_surface")
        return Scene(stand, low)

    print("JumpPlanner.plan over a 7 cm step, edge 0.29 m from the standing foot: target distance -> result")
    for back in (0.0, 0.03):
        planner = JumpPlanner(M, PlannerConfig(precontact_back=back), ik=IKSolver(M, clock=time.process_time))
        for name, start in (("MOBILE", MOBILE), ("P_CONV", P_CONV)):
            row = []
            for d in (0.40, 0.42, 0.43, 0.435, 0.44, 0.45):
                res = planner.plan(
                    step_scene(), np.array(start), foot_on_surface_pose([-d, 0, -0.07], [0, 0, 1]), seed=1
                )
                row.append(f"{d:.3f} {'ok' if res.success else res.reason}")
            print(f"precontact_back {back:.2f}, from {name}: " + ", ".join(row), flush=True)
    print(f"wall {time.perf_counter() - t0:.1f} s, CPU {time.process_time() - c0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
