"""IK benchmark, TRAC-IK style: solve rate and time on random reachable poses (FK of random joints).

The restarting bounded solver (this package) against a single-seed KDL-style Newton-Raphson with
joint-limit clamping (ChainIkSolverPos_NR_JL, seeded at mid-range), measured in the same run on the
same poses. Both wall-clock and CPU time (``time.process_time``) are measured for every solve: this
machine is shared, and the wall clock then measures the neighbours as much as the solver. Ours runs
twice: with its 50 ms budget on the wall clock and on the CPU clock.

Field library side by side (when ``pin``, Pinocchio 4.1, is installed): the URDF read by
``pinocchio.buildModelFromUrdf`` instead of this package's parser, its forward kinematics and frame
Jacobian against ours (agreement, time per call), the same IK solver with Pinocchio's FK + Jacobian in
its inner loop on the same poses, collision checking (``pinocchio.computeCollisions`` on coal with the
same shapes and pairs as ``CollisionChecker``: verdicts compared, time per check), and ``JumpPlanner.plan``
with either FK on the same jump scenarios (``--plan N``; the ``ara-worm-bench`` scenarios, CPU clock).
Ratios are Pinocchio / ours.

Usage: bench_ik.py [N=10000] [seed=0] [--plan M=30]
"""

from __future__ import annotations

import argparse
import os
import random
import time

import numpy as np

from ara_inchworm.fast_kinematics import FastChain
from ara_inchworm.ik import IKError, IKSolver, NewtonIK, pose_error
from ara_inchworm.robot_model import DEFAULT_URDF, ArmModel, default_model

try:  # the field library is optional: the bench reports without it
    import pinocchio
except ImportError:  # pragma: no cover - depends on the environment
    pinocchio = None


class PinocchioChain:
    """``FastChain``'s interface (fk_jacobian -> R 9-tuple, p 3-tuple, dof x 6 Jacobian rows) on Pinocchio."""

    def __init__(self, urdf, tip: str = "end_effector"):
        self.pm = pinocchio.buildModelFromUrdf(str(urdf))
        self.data = self.pm.createData()
        self.fid = self.pm.getFrameId(tip)
        self.dof = self.pm.nq
        self.lower = self.pm.lowerPositionLimit.tolist()
        self.upper = self.pm.upperPositionLimit.tolist()
        self._world = pinocchio.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def fk_jacobian(self, q):
        # computeFrameJacobian runs the forward kinematics itself; oMf is filled by it for this frame
        jac = pinocchio.computeFrameJacobian(self.pm, self.data, np.asarray(q, float), self.fid, self._world)
        m = self.data.oMi[self.pm.frames[self.fid].parentJoint] * self.pm.frames[self.fid].placement
        return m.rotation.ravel().tolist(), m.translation.tolist(), jac.T

    def fk(self, q):
        pinocchio.framesForwardKinematics(self.pm, self.data, np.asarray(q, float))
        m = self.data.oMf[self.fid]
        return m.rotation.ravel().tolist(), m.translation.tolist()


def _measure(model, targets, solve) -> dict:
    wall, cpu, ok_wall, ok_cpu = [], [], 0, 0
    for t in targets:
        w0, c0 = time.perf_counter(), time.process_time()
        try:
            q = solve(t)
            good = True
        except IKError:
            q, good = None, False
        dw, dc = time.perf_counter() - w0, time.process_time() - c0
        if good:
            perr, rerr = pose_error(model, q, t)
            good = perr < 2e-4 and rerr < 2e-3
        ok_wall += good and dw <= 0.05
        ok_cpu += good and dc <= 0.05
        wall.append(dw)
        cpu.append(dc)
    wall, cpu, n = np.array(wall), np.array(cpu), len(targets)
    return {
        "solved_wall": ok_wall / n,
        "solved_cpu": ok_cpu / n,
        "median_wall_ms": float(np.median(wall) * 1e3),
        "median_cpu_ms": float(np.median(cpu) * 1e3),
        "p99_wall_ms": float(np.percentile(wall, 99) * 1e3),
        "p99_cpu_ms": float(np.percentile(cpu, 99) * 1e3),
    }


def _per_call_us(fn, qs, repeat: int = 3) -> float:
    """Best of ``repeat`` runs over ``qs``: CPU microseconds per call."""
    best = float("inf")
    for _ in range(repeat):
        c0 = time.process_time()
        for q in qs:
            fn(q)
        best = min(best, (time.process_time() - c0) / len(qs))
    return best * 1e6


def run(n: int, seed: int) -> dict:
    model = default_model()
    rng = np.random.default_rng(seed)
    targets = [model.fk(q) for q in model.random_joints(rng, n)]
    out = {}
    for name, clock in (("ours, wall budget", time.perf_counter), ("ours, CPU budget", time.process_time)):
        ik = IKSolver(model, timeout=0.05, clock=clock)
        r = random.Random(seed)
        out[name] = _measure(model, targets, lambda t, ik=ik, r=r: ik.solve(t, rng=r).q)
    if pinocchio is not None:
        ik = IKSolver(model, timeout=0.05, clock=time.process_time)
        ik.chain = PinocchioChain(DEFAULT_URDF)
        r = random.Random(seed)
        out["pinocchio FK, CPU"] = _measure(model, targets, lambda t, ik=ik, r=r: ik.solve(t, rng=r).q)
    newton = NewtonIK(model)
    out["newton single-seed"] = _measure(model, targets, newton.solve)
    return out


def kinematics(seed: int, n: int = 2000) -> dict:
    """URDF read, FK and FK + Jacobian per call: ours (NumPy, scalar) against Pinocchio; their agreement."""
    model = default_model()
    qs = [q.tolist() for q in model.random_joints(np.random.default_rng(seed + 1), n)]
    fast = FastChain(model)
    res = {}
    c0 = time.process_time()
    for _ in range(20):
        ArmModel.from_urdf(DEFAULT_URDF)
    res["urdf ours"] = (time.process_time() - c0) / 20 * 1e6
    res["fk numpy"] = _per_call_us(model.fk, qs)
    res["fk+J numpy"] = _per_call_us(model.fk_jacobian, qs)
    res["fk+J scalar"] = _per_call_us(fast.fk_jacobian, qs)
    if pinocchio is not None:
        c0 = time.process_time()
        for _ in range(20):
            pinocchio.buildModelFromUrdf(str(DEFAULT_URDF))
        res["urdf pinocchio"] = (time.process_time() - c0) / 20 * 1e6
        pc = PinocchioChain(DEFAULT_URDF)
        res["fk pinocchio"] = _per_call_us(pc.fk, qs)
        res["fk+J pinocchio"] = _per_call_us(pc.fk_jacobian, qs)
        dp = dj = 0.0
        for q in qs[:500]:
            t, jac = model.fk_jacobian(np.array(q))
            r_p, p_p, j_p = pc.fk_jacobian(q)
            dp = max(
                dp,
                float(np.max(np.abs(np.array(p_p) - t[:3, 3]))),
                float(np.max(np.abs(np.array(r_p) - t[:3, :3].ravel()))),
            )
            dj = max(dj, float(np.max(np.abs(j_p.T - jac))))
        res["max |fk diff|"] = dp
        res["max |J diff|"] = dj
        res["same limits"] = bool(np.allclose(pc.lower, model.lower) and np.allclose(pc.upper, model.upper))
    return res


def collisions(seed: int, n: int = 2000) -> dict:
    """``CollisionChecker.is_valid`` (python-fcl behind sphere pre-checks) against Pinocchio + coal with the
    same robot shapes, scene boxes and pairs (every moving shape x every box, our self pairs), in one
    ``ara-worm-bench`` scene with a bar; the verdicts must agree."""
    import coal

    from ara_inchworm.collision import CollisionChecker
    from ara_inchworm.scenarios import draw_ik, random_scenario

    model = default_model()
    scene = random_scenario(
        model, random.Random(seed), kind="step_down", ik=draw_ik(model), obstacle_probability=1.0
    ).scene
    ours = CollisionChecker(model, scene)
    pm = pinocchio.buildModelFromUrdf(str(DEFAULT_URDF))
    gm = pinocchio.buildGeomFromUrdf(pm, str(DEFAULT_URDF), pinocchio.GeometryType.COLLISION)
    n_robot = gm.ngeoms
    links = [pm.frames[g.parentFrame].name for g in gm.geometryObjects]
    if links != [model.link_names[s.link_index] for s in ours._shapes]:
        return {"error": f"shape order differs: {links}"}
    for box in scene.boxes():
        gm.addGeometryObject(
            pinocchio.GeometryObject(box.name, 0, pinocchio.SE3(box.pose[:3, :3], box.pose[:3, 3]), coal.Box(*box.size))
        )
    for i in range(n_robot):
        if ours._shapes[i].link_index != 0:  # the standing foot is not checked against the scene
            for k in range(n_robot, gm.ngeoms):
                gm.addCollisionPair(pinocchio.CollisionPair(i, k))
    for a, b in ours._self_pairs:
        gm.addCollisionPair(pinocchio.CollisionPair(a, b))
    gd, data = pinocchio.GeometryData(gm), pm.createData()
    qs = model.random_joints(np.random.default_rng(seed + 2), n)
    agree = sum(
        (ours.first_collision(q) is None) == (not pinocchio.computeCollisions(pm, data, gm, gd, q, True)) for q in qs
    )
    free = sum(ours.first_collision(q) is None for q in qs)
    ql = [q.tolist() for q in qs]
    return {
        "pairs": len(gm.collisionPairs),
        "agree": agree / n,
        "free": free / n,
        "ours_us": _per_call_us(ours.is_valid, ql),
        "pinocchio_us": _per_call_us(lambda q: pinocchio.computeCollisions(pm, data, gm, gd, q, True), qs),
    }


def plans(m: int, seed: int) -> dict:
    """``JumpPlanner.plan`` on the first ``m`` ``ara-worm-bench`` scenarios of ``seed`` (P_conv starts),
    with our FK and with Pinocchio's in the IK, CPU clock; each trajectory validated."""
    from ara_inchworm.planner import JumpPlanner
    from ara_inchworm.scenarios import draw_ik, random_scenario
    from ara_inchworm.validation import validate_jump

    model = default_model()
    scene_rng, draw = random.Random(seed), draw_ik(model)
    scenes = []
    while len(scenes) < m:
        try:
            scenes.append(random_scenario(model, scene_rng, ik=draw).scene)
        except RuntimeError:
            continue
    variants = {"ours": IKSolver(model, clock=time.process_time)}
    if pinocchio is not None:
        ik = IKSolver(model, clock=time.process_time)
        ik.chain = PinocchioChain(DEFAULT_URDF)
        variants["pinocchio"] = ik
    out = {}
    for name, ik in variants.items():
        planner = JumpPlanner(model, ik=ik)
        ok, invalid, cpu = 0, 0, []
        for i, sc in enumerate(scenes):
            c0 = time.process_time()
            res = planner.plan(sc, sc.start_joints, sc.target_foot_pose, seed=seed * 1000 + i)
            cpu.append(time.process_time() - c0)
            if res.success:
                bad = validate_jump(model, sc, res.trajectory, sc.target_foot_pose, sc.start_joints)
                invalid += bool(bad)
                ok += not bad
        out[name] = {
            "success": ok / m,
            "invalid": invalid,
            "median_cpu_s": float(np.median(cpu)),
            "p95_cpu_s": float(np.percentile(cpu, 95)),
            "total_cpu_s": float(np.sum(cpu)),
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", nargs="?", type=int, default=10000, help="random poses")
    ap.add_argument("seed", nargs="?", type=int, default=0)
    ap.add_argument("--plan", type=int, default=30, help="jump scenarios planned with each FK (0: none)")
    args = ap.parse_args()
    n, seed = args.n, args.seed
    load0 = os.getloadavg()[0]
    w0, c0 = time.perf_counter(), time.process_time()
    res = run(n, seed)
    print(
        f"IK on {n} random reachable poses (FK of uniform joint samples), 50 ms, seed {seed}; "
        f"load average {load0:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )
    print(
        f"{'solver':20s} {'ok<=50ms wall':>13s} {'ok<=50ms CPU':>12s} {'med wall':>9s} {'med CPU':>8s} "
        f"{'p99 wall':>9s} {'p99 CPU':>8s}"
    )
    for name, r in res.items():
        print(
            f"{name:20s} {100 * r['solved_wall']:12.2f}% {100 * r['solved_cpu']:11.2f}% {r['median_wall_ms']:7.2f}ms "
            f"{r['median_cpu_ms']:6.2f}ms {r['p99_wall_ms']:7.2f}ms {r['p99_cpu_ms']:6.2f}ms"
        )
    a, b = res["ours, CPU budget"], res["newton single-seed"]
    print(
        f"ratio solve rate (CPU, 50 ms) ours/newton: {a['solved_cpu'] / max(b['solved_cpu'], 1e-9):.2f}x; "
        f"median CPU time ours/newton: {a['median_cpu_ms'] / b['median_cpu_ms']:.2f}x"
    )
    if pinocchio is None:
        print("pinocchio not installed (pip install pin==4.1.0): the field-library comparison is skipped")
    else:
        p = res["pinocchio FK, CPU"]
        print(
            f"ratio pinocchio FK / ours in the IK (CPU budget): solve rate {p['solved_cpu'] / a['solved_cpu']:.4f}x, "
            f"median CPU time {p['median_cpu_ms'] / a['median_cpu_ms']:.2f}x, "
            f"p99 CPU time {p['p99_cpu_ms'] / a['p99_cpu_ms']:.2f}x"
        )
    k = kinematics(seed)
    print("kinematics, CPU us per call (best of 3 over 2000 random joint vectors):")
    for key, v in k.items():
        print(f"  {key:16s} {v:.3g}" if isinstance(v, float) else f"  {key:16s} {v}")
    if pinocchio is not None:
        print(
            f"ratio pinocchio / ours: FK {k['fk pinocchio'] / k['fk numpy']:.2f}x (NumPy FK), FK+J "
            f"{k['fk+J pinocchio'] / k['fk+J scalar']:.2f}x (the IK's scalar FK+J), "
            f"{k['fk+J pinocchio'] / k['fk+J numpy']:.2f}x (NumPy FK+J), URDF read "
            f"{k['urdf pinocchio'] / k['urdf ours']:.2f}x"
        )
    if pinocchio is not None:
        c = collisions(seed)
        if "error" in c:
            print(f"collision comparison skipped: {c['error']}")
        else:
            print(
                f"collision check, {c['pairs']} pairs, 2000 random configurations "
                f"({100 * c['free']:.1f} % free): verdicts agree {100 * c['agree']:.2f} %; CPU us per check: "
                f"ours {c['ours_us']:.1f}, pinocchio + coal {c['pinocchio_us']:.1f}; ratio pinocchio / ours "
                f"{c['pinocchio_us'] / c['ours_us']:.2f}x"
            )
    if args.plan > 0:
        pr = plans(args.plan, seed)
        print(
            f"JumpPlanner.plan on the first {args.plan} ara-worm-bench scenarios of seed {seed} (P_conv starts, "
            "CPU clock):"
        )
        for name, r in pr.items():
            print(
                f"  {name:10s} success {100 * r['success']:.1f} %, invalid {r['invalid']}, median CPU "
                f"{r['median_cpu_s']:.3f} s, p95 CPU {r['p95_cpu_s']:.3f} s, total CPU {r['total_cpu_s']:.1f} s"
            )
        if "pinocchio" in pr:
            o, p = pr["ours"], pr["pinocchio"]
            print(
                f"ratio pinocchio / ours: success {p['success'] / max(o['success'], 1e-9):.3f}x, median CPU "
                f"{p['median_cpu_s'] / o['median_cpu_s']:.2f}x, total CPU {p['total_cpu_s'] / o['total_cpu_s']:.2f}x"
            )
    print(f"bench wall {time.perf_counter() - w0:.1f} s, CPU {time.process_time() - c0:.1f} s")


if __name__ == "__main__":
    main()
