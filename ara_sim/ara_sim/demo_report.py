"""The mission demo's bookkeeping (no rclpy): phases, switching decisions, defects, the verdict.

``MissionLog`` is fed the switching controller's ``robot_mode`` changes, the simulator's ground
truth and the inspector's defect summaries (as plain values, so it is tested without ROS) and
turns them into the report the demo writes (``report.json``) and the summary it prints.

Success is judged on the world, not on the controller's word: the mission succeeded when an
inch-worm jump finished (``INCHWORM -> MOBILE`` with event ``jump_done``), the simulated base is
then standing on another surface than the one it started on, and it drove on there (at least
``drive_on_m`` along the ground truth) or finished its coverage path.

Every run ends in one of ``ENDINGS`` and writes a report: :meth:`MissionLog.close` closes every
phase and freezes the log (a ``robot_mode`` change that arrives later, such as the HOLD of the
demo's own stop, is kept under ``after_stop``, never as a phase without a duration).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ara_common.events import MissionEvent


class ReportError(ValueError):
    """A report that does not have the documented shape (see ``validate_report``)."""


# How a run can end (the report's ``ending``); only the first three can be a success.
ENDINGS = ("success", "hold", "done", "time_limit", "node_died", "interrupted", "cross_talk", "not_started", "error")
SUCCESS_ENDINGS = ("success", "hold", "done")


@dataclass
class Phase:
    """One stay in a controller state: name, start [s since the mission start], duration, result."""

    name: str
    start_s: float
    duration_s: float | None = None
    result: str = ""


@dataclass
class Decision:
    """One transition of the switching controller and why it happened."""

    t_s: float
    from_state: str
    to_state: str
    event: str
    reason: str


@dataclass
class Defect:
    """A corroded region the inspector reported, with where the robot was (odom) when it saw it."""

    t_s: float
    defect_fraction: float
    regions: int
    largest_region_px: int
    robot_xy: list[float] | None


@dataclass
class MissionLog:
    """Accumulates the mission; every ``t`` is seconds on one monotonic clock."""

    t0: float
    drive_on_m: float = 0.10
    phases: list[Phase] = field(default_factory=list)
    decisions: list[Decision] = field(default_factory=list)
    defects: list[Defect] = field(default_factory=list)
    trajectory: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, x, y, z (world)
    surfaces: list[tuple[float, str]] = field(default_factory=list)  # (t, surface name) changes
    jumps_done: int = 0
    faults: list[str] = field(default_factory=list)
    stop_reason: str = ""
    closed: bool = False
    after_stop: list[Decision] = field(default_factory=list)  # robot_mode changes after close()
    _jump_done_at: float | None = None
    _start_surface: str | None = None

    def restart(self, t0: float) -> None:
        """Forget everything seen so far (a run on a suite that was already up: after the reset)."""
        fresh = MissionLog(t0=t0, drive_on_m=self.drive_on_m)
        self.__dict__.update(fresh.__dict__)

    def rel(self, t: float) -> float:
        return round(t - self.t0, 3)

    @property
    def state(self) -> str:
        return self.phases[-1].name if self.phases else ""

    def on_mode(self, t: float, state: str, previous: str, event: str, reason: str) -> Phase | None:
        """A ``robot_mode`` message; returns the new phase when the state changed (else None).
        After :meth:`close` a change is only kept in ``after_stop``."""
        if self.closed:
            last = self.after_stop[-1].to_state if self.after_stop else self.state
            if state != last:
                self.after_stop.append(Decision(self.rel(t), previous, state, event, reason))
            return None
        if self.phases and self.phases[-1].name == state:
            return None  # a repeat of the latched value
        if self.phases:
            last = self.phases[-1]
            last.duration_s = round(self.rel(t) - last.start_s, 3)
            last.result = f"{event}: {reason}" if reason else event
            self.decisions.append(Decision(self.rel(t), last.name, state, event, reason))
        elif state != "IDLE":
            self.decisions.append(Decision(self.rel(t), previous or "?", state, event, reason))
        if previous == "INCHWORM" and state == "MOBILE" and event == MissionEvent.JUMP_DONE:
            self.jumps_done += 1
            self._jump_done_at = t
        ph = Phase(state, self.rel(t))
        self.phases.append(ph)
        return ph

    def on_pose(self, t: float, xyz: tuple[float, float, float], surface: str | None = None) -> None:
        """A ground-truth base position in the world frame, and the surface it stands on (if known)."""
        if self.closed or not all(math.isfinite(v) for v in xyz):
            return
        self.trajectory.append((self.rel(t), float(xyz[0]), float(xyz[1]), float(xyz[2])))
        if surface is not None:
            if self._start_surface is None:
                self._start_surface = surface
            if not self.surfaces or self.surfaces[-1][1] != surface:
                self.surfaces.append((self.rel(t), surface))

    def on_defects(self, t: float, fraction: float, region_px: list[int], robot_xy: list[float] | None) -> None:
        """A defect summary; only images with at least one corroded region are kept."""
        if self.closed or not region_px:
            return
        self.defects.append(
            Defect(
                self.rel(t),
                round(float(fraction), 5),
                len(region_px),
                int(max(region_px)),
                None if robot_xy is None else [round(float(v), 3) for v in robot_xy],
            )
        )

    def current_surface(self) -> str | None:
        return self.surfaces[-1][1] if self.surfaces else None

    def on_new_surface(self) -> bool:
        s = self.current_surface()
        return s is not None and self._start_surface is not None and s != self._start_surface

    def driven_since_jump(self) -> float:
        """Ground-truth path length [m] driven on the new surface since the last completed jump (0
        before one). The simulator puts the base on the new surface just after ``jump_done``: the
        distance counts from the first pose there, and that move itself is not driving."""
        if self._jump_done_at is None:
            return 0.0
        t = self.rel(self._jump_done_at)
        if self.surfaces and self.surfaces[-1][0] >= t:
            t = self.surfaces[-1][0]  # arrived on the current surface after the jump
        pts = [p[1:] for p in self.trajectory if p[0] >= t]
        return float(sum(math.dist(a, b) for a, b in zip(pts, pts[1:])))

    def succeeded(self) -> bool:
        """The paper's cycle completed in the world (see the module docstring)."""
        if self.jumps_done < 1 or not self.on_new_surface():
            return False
        return self.driven_since_jump() >= self.drive_on_m or self.state == "DONE"

    def close(self, t: float, why: str) -> None:
        """End the log: every open phase gets its duration (never negative) and the demo's reason
        for stopping; later input is ignored (robot_mode changes: ``after_stop``). Idempotent."""
        if self.closed:
            return
        self.closed = True
        self.stop_reason = why
        for i, p in enumerate(self.phases):
            if p.duration_s is None:
                end = self.phases[i + 1].start_s if i + 1 < len(self.phases) else self.rel(t)
                p.duration_s = max(0.0, round(end - p.start_s, 3))
                p.result = p.result or f"demo stopped: {why}"

    def report(self, ending: str, **extra: Any) -> dict:
        """The ``report.json`` content (``validate_report`` checks its shape); the log must be closed."""
        if not self.closed:
            raise ReportError("report of a mission log that was not closed (MissionLog.close)")
        out = {
            "success": self.succeeded(),
            "ending": ending,
            "stop_reason": self.stop_reason,
            "phases": [asdict(p) for p in self.phases],
            "decisions": [asdict(d) for d in self.decisions],
            "defects": [asdict(d) for d in self.defects],
            "jumps_done": self.jumps_done,
            "surfaces": [{"t_s": t, "surface": s} for t, s in self.surfaces],
            "driven_after_jump_m": round(self.driven_since_jump(), 3),
            "faults": list(self.faults),
            "after_stop": [asdict(d) for d in self.after_stop],
        }
        out.update(extra)
        return out

    def summary(self, success: bool | None = None, why: str | None = None) -> str:
        """The human-readable end-of-run summary.

        ``success`` overrides the verdict of :meth:`succeeded` (a fault-injection run succeeds when
        the fault ends in HOLD with both feet held, not by completing the cycle), ``why`` the reason
        printed with it (default: the demo's reason for stopping).
        """
        lines = ["", "=== mission summary ===", "phases:"]
        for p in self.phases:
            d = "running" if p.duration_s is None else f"{p.duration_s:6.1f} s"
            lines.append(f"  {p.start_s:7.1f} s  {p.name:9s} {d:>9s}  {p.result}")
        lines.append("switching decisions:")
        for d in self.decisions:
            lines.append(f"  {d.t_s:7.1f} s  {d.from_state} -> {d.to_state} ({d.event}): {d.reason}")
        if self.defects:
            worst = max(self.defects, key=lambda x: x.defect_fraction)
            lines.append(
                f"defects: corrosion in {len(self.defects)} images, worst {100 * worst.defect_fraction:.1f} %"
                f" of the image at t = {worst.t_s:.1f} s (robot at {worst.robot_xy})"
            )
        else:
            lines.append("defects: none reported")
        lines.append("surfaces: " + " -> ".join(f"{s} ({t:.1f} s)" for t, s in self.surfaces))
        lines.append(f"jumps done: {self.jumps_done}; driven after the jump: {self.driven_since_jump():.2f} m")
        ok = self.succeeded() if success is None else success
        lines.append(f"result: {'SUCCESS' if ok else 'FAILED'} ({why or self.stop_reason})")
        return "\n".join(lines)


def validate_report(doc: Any) -> None:
    """Raise ``ReportError`` unless ``doc`` has the documented report shape."""
    if not isinstance(doc, dict):
        raise ReportError(f"report must be an object, got {type(doc).__name__}")
    for key, typ in (("success", bool), ("phases", list), ("decisions", list), ("defects", list)):
        if not isinstance(doc.get(key), typ):
            raise ReportError(f"report[{key!r}] must be {typ.__name__}, got {doc.get(key)!r:.60}")
    for i, p in enumerate(doc["phases"]):
        if not isinstance(p, dict) or set(p) < {"name", "start_s", "duration_s", "result"}:
            raise ReportError(f"phases[{i}] lacks name/start_s/duration_s/result: {p!r:.80}")
        if not isinstance(p["name"], str) or not isinstance(p["start_s"], (int, float)):
            raise ReportError(f"phases[{i}]: bad name or start_s: {p!r:.80}")
        if not isinstance(p["duration_s"], (int, float)) or p["duration_s"] < 0:
            raise ReportError(f"phases[{i}]: duration_s must be a number >= 0, got {p['duration_s']!r}")
    starts = [p["start_s"] for p in doc["phases"]]
    if starts != sorted(starts):
        raise ReportError(f"phases are not in time order: {starts}")
    if doc.get("ending") not in ENDINGS:
        raise ReportError(f"report['ending'] must be one of {ENDINGS}, got {doc.get('ending')!r:.60}")
    if not isinstance(doc.get("stop_reason"), str) or not doc["stop_reason"]:
        raise ReportError(f"report['stop_reason'] must be a non-empty string, got {doc.get('stop_reason')!r:.60}")
    if doc["success"] and doc["ending"] not in SUCCESS_ENDINGS:
        raise ReportError(f"a run that ended '{doc['ending']}' cannot be a success")


def write_report(path: str | Path, doc: dict) -> Path:
    """Validate and write ``doc`` as indented JSON."""
    validate_report(doc)
    path = Path(path)
    path.write_text(json.dumps(doc, indent=2) + "\n")
    return path
