"""Random jump scenarios for the benchmark, with targets the arm can actually take.

Kinds (the terrain of the paper's bridge and its 7 cm step):
same_plane (steps 0.2-0.45 m), step_down (5-11 cm), step_up (up to 6 cm), wall (a perpendicular
surface facing the robot), tilted (10-45 deg). A fraction get a bar-shaped obstacle over the direct way.

A target foot pose is chosen as a surface point plus the yaw the arm can reach there: for a foot flat on
a surface, the sideways offset and the yaw are coupled on this chain, so a random yaw would simply be
unreachable. The yaw comes from a free-yaw IK solution of the contact pose (collision-free in touch).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

import numpy as np

from .collision import CollisionChecker
from .configurations import P_CONV
from .ik import IKSolver
from .planner import JumpPlanner, PlannerConfig
from .robot_model import ArmModel, make_transform, rpy_to_matrix
from .scene import Box, Scene, foot_on_surface_pose

KINDS = ("same_plane", "step_down", "step_up", "wall", "tilted")
# The draw's goal test ("a pre-contact pose with a free straight approach exists") with the approach
# tracked at one fixed orientation and unrefined 5 mm steps: kept as it was, so a seed's scenario set does
# not move with the planner's own approach tracking (the thing measured on it).
DRAW_CONFIG = PlannerConfig(approach_refine=0, approach_free_yaw=False)
FOOT_HALF = 0.095  # [m] half the foot's length along x


class CountingClock:
    """A deterministic stand-in for a clock: every reading advances ``step`` seconds.

    The scenario draw's IK and goal searches have time budgets; on the wall clock, how many random
    restarts fit in them (and so how much of the random stream they consume, and which targets pass)
    depended on the machine's load, so one seed gave different scenario sets on a busy and an idle
    machine. Budgets counted in readings make the draw a function of the seed alone. 0.5 ms a reading
    is about one IK restart on this chain (median solve 0.44 ms).
    """

    def __init__(self, step: float = 0.0005) -> None:
        self.step = step
        self.t = 0.0

    def __call__(self) -> float:
        self.t += self.step
        return self.t


def draw_ik(model: ArmModel) -> IKSolver:
    """The IK solver of the scenario draw (deterministic budgets, see :class:`CountingClock`)."""
    return IKSolver(model, clock=CountingClock())


@dataclass
class Scenario:
    kind: str
    scene: Scene  # target_foot_pose and start_joints filled in


def _block(x0, x1, y0, y1, top, depth=0.3, name=""):
    """An axis-aligned block with its top face at z = top, spanning x0..x1, y0..y1."""
    c = [(x0 + x1) / 2, (y0 + y1) / 2, top - depth / 2]
    return Box(make_transform(np.eye(3), c), np.array([abs(x1 - x0), abs(y1 - y0), depth]), name)


def random_scenario(
    model: ArmModel,
    rng: random.Random,
    kind: str | None = None,
    ik: IKSolver | None = None,
    obstacle_probability: float = 0.4,
    tries: int = 40,
) -> Scenario:
    """One scenario with a reachable target (raises RuntimeError after ``tries`` unlucky draws).

    With the default ``ik`` (:func:`draw_ik`) the scenario depends only on ``rng``'s state.
    """
    ik = ik or draw_ik(model)
    kind = kind or rng.choice(KINDS)
    for _ in range(tries):
        y = rng.uniform(-0.04, 0.04)
        gap = rng.uniform(0.01, 0.04)
        edge = -FOOT_HALF - gap  # where the standing surface ends (-x side)
        if kind == "same_plane":
            d = rng.uniform(0.2, 0.45)
            standing = _block(-1.0, 0.3, -0.5, 0.5, 0.0, name="standing_surface")
            target_s = _block(-d - 0.25, -d + 0.15, y - 0.3, y + 0.3, 0.0, depth=0.02, name="target_surface")
            pos, normal = [-d, y, 0.0], [0, 0, 1.0]
        elif kind == "step_down":
            h = rng.uniform(0.05, 0.11)
            d = rng.uniform(FOOT_HALF - edge + 0.01, 0.45)
            standing = _block(edge, 0.3, -0.5, 0.5, 0.0, name="standing_surface")
            target_s = _block(-1.0, edge + 0.2, -0.5, 0.5, -h, name="target_surface")
            pos, normal = [-d, y, -h], [0, 0, 1.0]
        elif kind == "step_up":
            h = rng.uniform(0.01, 0.06)
            d = rng.uniform(0.25, 0.45)
            riser = -d + FOOT_HALF + rng.uniform(0.01, 0.05)
            standing = _block(-1.0, 0.3, -0.5, 0.5, 0.0, name="standing_surface")
            target_s = _block(-1.0, riser, -0.5, 0.5, h, depth=h + 0.05, name="target_surface")
            pos, normal = [-d, y, h], [0, 0, 1.0]
        elif kind == "wall":
            w = rng.uniform(0.3, 0.55)
            zc = rng.uniform(0.12, 0.4)
            standing = _block(-w, 0.3, -0.5, 0.5, 0.0, name="standing_surface")
            r = rpy_to_matrix(0.0, -math.pi / 2, 0.0)  # box z -> +x: the wall's face looks at the robot
            c = [-w - 0.05, y, 0.3]
            target_s = Box(make_transform(r, c), np.array([0.6, 0.6, 0.1]), "target_surface")
            pos, normal = [-w, y, zc], [1.0, 0, 0]
        else:  # tilted
            tilt = math.radians(rng.uniform(10, 45)) * rng.choice([-1, 1])
            d = rng.uniform(0.28, 0.45)
            zc = rng.uniform(-0.05, 0.08)
            standing = _block(edge, 0.3, -0.5, 0.5, 0.0, name="standing_surface")
            r = rpy_to_matrix(0.0, tilt, 0.0)
            n = r[:, 2]
            center_top = np.array([-d, y, zc])
            target_s = Box(make_transform(r, center_top - n * 0.01), np.array([0.35, 0.5, 0.02]), "target_surface")
            pos, normal = center_top.tolist(), n.tolist()
        obstacles = []
        if rng.random() < obstacle_probability and kind != "wall":
            # A bar across the way, high enough to pass under or over.
            zb = rng.uniform(0.25, 0.5)
            xb = pos[0] * rng.uniform(0.35, 0.65)
            obstacles.append(Box(make_transform(np.eye(3), [xb, 0.0, zb]), np.array([0.04, 0.8, 0.04]), "bar"))
        scene = Scene(standing, target_s, obstacles)
        nominal = foot_on_surface_pose(pos, normal)
        touch = CollisionChecker(model, scene, allow_contact=("target_surface",))
        sols = ik.solve_many(
            nominal, 1, seed=P_CONV, yaw_tolerance=math.pi, timeout=0.15, rng=rng, accept=touch.is_valid
        )
        if not sols:
            continue
        target = model.fk(sols[0].q)
        start = np.array(P_CONV)
        # A jump needs a free start and at least one pre-contact pose with a free straight approach;
        # whether a path connects them is what the planners are measured on.
        planner = JumpPlanner(model, DRAW_CONFIG, ik=ik)
        plan_c, contact_c, _ = planner.checkers(scene)
        if not plan_c.is_valid(start):
            continue
        goals, _ = planner.find_goals(scene, target, start, plan_c, contact_c, rng, count=1, timeout=0.3)
        if not goals:
            continue
        scene.target_foot_pose = target
        scene.start_joints = start
        return Scenario(kind, scene)
    raise RuntimeError(f"no reachable {kind} target in {tries} draws")


START_KINDS = ("folded", "against")
# [m] windows of the start's smallest distance: the folded foot 1.5-8 mm from the standing foot, a foot
# resting 0.3-4 mm off an obstacle or surface (both exactly free, inside the 5 mm planning padding)
START_WINDOWS = {"folded": (0.0015, 0.008), "against": (0.0003, 0.004)}


def _start_pair_ok(kind: str, pair) -> bool:
    if kind == "folded":
        return set(pair) == {"base_link", "end_effector"}
    return pair[0] in ("end_effector", "link_06") and pair[1] not in ("", "base_link")


def near_contact_start(
    model: ArmModel, scene: Scene, rng: random.Random, kind: str = "folded", padding: float = 0.005, tries: int = 60
) -> np.ndarray | None:
    """A start that is collision-free exactly but inside the planning padding, or None.

    ``folded``: the moving foot 1.5-8 mm from the standing foot; ``against``: the moving foot (or its
    last link) 0.3-4 mm from a scene box. Drawn as a point of a straight joint-space line from a
    configuration free with padding towards a random one where that pair collides, placed by bisection
    on the exact distance (fcl) to a random value of the window. Independent of the planner's own
    start handling: the draw knows nothing of how a start is fixed.
    """
    exact = CollisionChecker(model, scene)
    padded = CollisionChecker(model, scene, padding=padding)
    lo, hi = START_WINDOWS[kind]

    def uniform():
        return np.array([rng.uniform(a, b) for a, b in zip(model.lower, model.upper)])

    for _ in range(tries):
        q_free = uniform()
        if not padded.is_valid(q_free):
            continue
        q_hit = None
        for _ in range(800):
            q = uniform()
            hit = exact.first_collision(q)
            if hit is not None and _start_pair_ok(kind, hit):
                q_hit = q
                break
        if q_hit is None:
            continue
        # first collision along the line q_free -> q_hit (0.01 rad resolution)
        n = max(2, int(math.ceil(float(np.max(np.abs(q_hit - q_free))) / 0.01)))
        t_hit = None
        for k in range(1, n + 1):
            if not exact.is_valid(q_free + (q_hit - q_free) * (k / n)):
                t_hit = k / n
                break
        if t_hit is None:
            continue
        want = rng.uniform(lo, hi)
        a, b = 0.0, t_hit
        if exact.nearest(q_free)[0] < want:
            continue
        for _ in range(40):
            m = 0.5 * (a + b)
            qm = q_free + (q_hit - q_free) * m
            d = exact.nearest(qm)[0] if exact.is_valid(qm) else -1.0
            if d > want:
                a = m
            else:
                b = m
        q = q_free + (q_hit - q_free) * a
        d, pair = exact.nearest(q)
        if exact.is_valid(q) and not padded.is_valid(q) and lo <= d <= hi and _start_pair_ok(kind, pair):
            return q
    return None
