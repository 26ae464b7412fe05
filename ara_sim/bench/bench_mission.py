"""Mission benchmark: the whole ``ara-demo`` on N seeded worlds as users meet them.

Generates N worlds with ``ara_sim.world_gen`` (walls 0.9-1.8 m ahead, steps down 3-7 cm, steps up
3-6 cm, an ibeam-like 0.10 m gap, a 20 cm step down; started up to 8 cm sideways and 8 deg off),
runs ``ara-demo --world PATH --out DIR`` on each, one after the other (niced: the suite is 12
processes on a shared machine), and judges every run from its report and its bag:

- crossed: the demo's own verdict (a jump done, the ground-truth base on the new surface, driven on);
- held safely: ended in HOLD with both feet TOUCHED, no jump made;
- wheels off: ground-truth poses (``ground_truth_pose``) with a wheel contact not on any steel;
- releases of the only held foot: a foot leaving TOUCHED while the other foot is off the surface
  (``magnet_state``).

Prints the success rate per kind, the time to cross, and each failure's phase and reason.
Baseline in the same run: none is meaningful for a success rate; the figure of merit is the
done-when of issue 12 (>= 95 % of crossable worlds crossed, 100 % of the others held safely,
0 wheels off, 0 releases of the only held foot), checked at the end.

Run: .venv/bin/python ara_sim/bench/bench_mission.py [--n 10] [--seed 0] [--out /tmp/ara_mission_bench]
(``make bench PKG=ara_sim`` runs it with the defaults: ~60-120 s per world on a 2-core machine.)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from ara_common.events import MissionEvent
from ara_sim.robot import DEFAULT_WHEEL_CONTACTS
from ara_sim.world import load_world
from ara_sim.world_gen import KINDS, generate, world_doc

ROOT = Path(__file__).resolve().parents[2]


def bag_checks(bag: Path, world) -> dict:
    """Wheels off the steel and releases of the only held foot, from the run's bag."""
    from ara_bringup.bag import BagError, read_messages
    from ara_msgs.msg import MagnetState
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message

    from ara_sim.geometry import make_transform, quat_to_matrix

    out = {"poses": 0, "wheels_off": 0, "only_foot_releases": 0, "bag": "ok"}
    contacts = np.array([[x, y, 0.0, 1.0] for x, y in DEFAULT_WHEEL_CONTACTS])
    feet: dict[int, tuple[int, bool]] = {}
    try:
        for m in read_messages(bag, ["/ground_truth_pose", "/magnet_state"]):
            if m.topic == "/ground_truth_pose":
                msg = deserialize_message(m.data, PoseStamped)
                p, q = msg.pose.position, msg.pose.orientation
                T = make_transform(quat_to_matrix([q.x, q.y, q.z, q.w]), [p.x, p.y, p.z])
                pts = (T @ contacts.T).T[:, :3]
                on = np.zeros(len(pts), bool)
                for s in world.surfaces:
                    on |= s.on_steel(pts, tolerance=0.005)
                out["poses"] += 1
                out["wheels_off"] += int(not on.all())
            else:
                msg = deserialize_message(m.data, MagnetState)
                prev = feet.get(msg.foot)
                other = feet.get(1 - msg.foot)
                if (
                    prev is not None
                    and prev[0] == MagnetState.TOUCHED
                    and msg.mode != MagnetState.TOUCHED
                    and msg.mode != MagnetState.FAULT
                    and other is not None
                    and not other[1]
                ):
                    out["only_foot_releases"] += 1
                feet[msg.foot] = (msg.mode, bool(msg.on_surface))
    except BagError as exc:
        out["bag"] = str(exc)
    return out


def judge(spec, report: dict | None, checks: dict) -> dict:
    """One run's outcome: crossed / held safely / failed, with the phase and reason of a failure."""
    r = report or {}
    decisions = r.get("decisions") or []
    last = decisions[-1] if decisions else {}
    crossed = bool(r.get("success")) and r.get("jumps_done", 0) >= 1 and spec.expect != "hold"
    held = r.get("ending") == "hold" and bool(r.get("both_feet_held")) and r.get("jumps_done", 0) == 0
    cross_t = next((d["t_s"] for d in decisions if d.get("event") == MissionEvent.JUMP_DONE), None)
    if spec.expect == "cross":
        ok = crossed
    elif spec.expect == "hold":
        ok = held
    else:
        ok = crossed or held
    return {
        "world": spec.name,
        "kind": spec.kind,
        "expect": spec.expect,
        "distance": spec.distance,
        "height": spec.height,
        "offset": spec.offset,
        "heading_deg": spec.heading_deg,
        "ok": ok,
        "crossed": crossed,
        "held_safely": held,
        "time_to_cross_s": cross_t,
        "ending": r.get("ending", "no report"),
        "phase": last.get("from_state", "?"),
        "event": last.get("event", ""),
        "reason": last.get("reason") or r.get("stop_reason", ""),
        "mission_s": r.get("mission_s"),
        **checks,
    }


def run_one(spec, out: Path, timeout: float) -> dict:
    wdir = out / "worlds"
    wdir.mkdir(parents=True, exist_ok=True)
    path = wdir / f"{spec.name}.yaml"
    path.write_text(yaml.safe_dump(world_doc(spec), sort_keys=False))
    run_dir = out / "runs" / spec.name
    cmd = [
        "nice",
        "-n",
        "10",
        str(Path(sys.executable).parent / "ara-demo"),
        "--world",
        str(path),
        "--out",
        str(run_dir),
        "--timeout",
        str(timeout),
        "--start-timeout",
        "120",
    ]
    t0, c0 = time.monotonic(), os.times()
    with open(out / f"{spec.name}.log", "w") as log:
        try:
            subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, timeout=timeout + 300, check=False)
        except subprocess.TimeoutExpired:
            pass
    wall = time.monotonic() - t0
    c1 = os.times()
    cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
    report = None
    rp = run_dir / "report.json"
    if rp.is_file():
        try:
            report = json.loads(rp.read_text())
        except ValueError:
            report = None
    checks = (
        bag_checks(run_dir / "bag", load_world(path))
        if (run_dir / "bag").is_dir()
        else {"poses": 0, "wheels_off": 0, "only_foot_releases": 0, "bag": "no bag"}
    )
    res = judge(spec, report, checks)
    res.update({"wall_s": round(wall, 1), "cpu_s": round(cpu, 1)})
    return res


def table(results: list[dict]) -> str:
    lines = ["kind        expect  runs  ok  crossed  held  wheels_off  only_foot_rel  cross_s (median, max)"]
    for kind in KINDS:
        rs = [r for r in results if r["kind"] == kind]
        if not rs:
            continue
        ts = [r["time_to_cross_s"] for r in rs if r["time_to_cross_s"] is not None]
        tt = f"{np.median(ts):.0f}, {max(ts):.0f}" if ts else "-"
        lines.append(
            f"{kind:11s} {rs[0]['expect']:6s} {len(rs):5d} {sum(r['ok'] for r in rs):3d} "
            f"{sum(r['crossed'] for r in rs):8d} {sum(r['held_safely'] for r in rs):5d} "
            f"{sum(r['wheels_off'] for r in rs):11d} {sum(r['only_foot_releases'] for r in rs):14d}  {tt}"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--n",
        type=int,
        default=int(os.environ.get("ARA_MISSION_BENCH_N", "10")),
        help="worlds (cycling through the kinds); default 10 (ARA_MISSION_BENCH_N)",
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kinds", default=",".join(KINDS), help=f"comma-separated subset of {','.join(KINDS)}")
    ap.add_argument("--out", default="/tmp/ara_mission_bench", help="worlds, runs (reports, bags, logs), results")
    ap.add_argument("--timeout", type=float, default=150.0, help="[s] each mission's time limit (ara-demo --timeout)")
    args = ap.parse_args(argv)
    kinds = tuple(k for k in args.kinds.split(",") if k)
    bad = [k for k in kinds if k not in KINDS]
    if bad or args.n < 1:
        print(f"bench_mission: unknown kinds {bad} or n < 1", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    specs = generate(args.n, args.seed, kinds)
    print(f"mission benchmark: {len(specs)} worlds (seed {args.seed}), output {out}", flush=True)
    results = []
    t0 = time.monotonic()
    for i, spec in enumerate(specs):
        r = run_one(spec, out, args.timeout)
        results.append(r)
        verdict = "OK  " if r["ok"] else "FAIL"
        cross = f", crossed at {r['time_to_cross_s']:.0f} s" if r["time_to_cross_s"] is not None else ""
        print(
            f"[{i + 1}/{len(specs)}] {verdict} {spec.name}: d {spec.distance:.2f} m, h {spec.height:+.3f} m, "
            f"y {spec.offset:+.3f} m, {spec.heading_deg:+.1f} deg -> {r['ending']}{cross}; "
            f"{r['phase']} [{r['event']}] {r['reason'][:160]} (wall {r['wall_s']} s, cpu {r['cpu_s']} s)",
            flush=True,
        )
    (out / "results.json").write_text(json.dumps(results, indent=1))
    total = time.monotonic() - t0
    print()
    print(table(results))
    crossable = [r for r in results if r["expect"] == "cross"]
    others = [r for r in results if r["expect"] == "hold"]
    either = [r for r in results if r["expect"] == "either"]
    rate = (sum(r["crossed"] for r in crossable) / len(crossable)) if crossable else math.nan
    held = (sum(r["held_safely"] for r in others) / len(others)) if others else math.nan
    wheels = sum(r["wheels_off"] for r in results)
    rel = sum(r["only_foot_releases"] for r in results)
    print(
        f"\ncrossable crossed: {rate:.0%} of {len(crossable)}; uncrossable held safely: {held:.0%} of "
        f"{len(others)}; reach-dependent (step up) crossed or held: "
        f"{sum(r['ok'] for r in either)}/{len(either)}; wheels off: {wheels}; releases of the only held "
        f"foot: {rel}; total wall {total:.0f} s, ara-demo CPU {sum(r['cpu_s'] for r in results):.0f} s"
    )
    failures = [r for r in results if not r["ok"]]
    for r in failures:
        print(f"  failure {r['world']}: ended {r['ending']} in {r['phase']} [{r['event']}]: {r['reason']}")
    done = (not crossable or rate >= 0.95) and (not others or held == 1.0) and wheels == 0 and rel == 0
    print(
        f"done-when (>= 95 % crossed, 100 % held safely, 0 wheels off, 0 only-foot releases): "
        f"{'MET' if done else 'NOT MET'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
