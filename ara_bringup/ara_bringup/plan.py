"""What ``ara-bringup`` starts: the node table, executables and parameter files (no rclpy).

One entry per node of ARCHITECTURE.md. A node whose executable is not installed is skipped with
a printed line, so bringup works while packages land one by one.

Parameter files, each one passed with its own ``--params-file`` so that a later file overrides
only the parameters it names (ROS 2 semantics), in this order:
  1. the node's package ``config/<node>.yaml`` (installed share folder, or the source tree);
  2. ``ara_bringup/config/<node>.yaml`` (overrides shipped with bringup for this robot);
  3. with ``--sim``: ``ara_bringup/config/sim/<node>.yaml`` (e.g. the simulated camera's extrinsic);
  4. ``--params DIR``/<node>.yaml (a robot's own folder).
"""

from __future__ import annotations

import os
import re
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from ara_common.share import PackageShareError, package_share


class PlanError(ValueError):
    """Bad bringup options (namespace syntax, unknown node name, missing params folder)."""


@dataclass(frozen=True)
class NodeSpec:
    """One node of the suite."""

    package: str
    executable: str
    name: str  # node name in the graph
    config: str | None  # parameter file name in config/ (None: the node has none)
    mode: str = "all"  # all | sim | robot
    ros: bool = True  # False: a helper process (no node in the graph), ready when ready_file exists

    @property
    def key(self) -> str:
        return f"{self.package}/{self.executable}"


# Start order: the plant and the hardware link first, then perception, estimation, actuation,
# and the switching controller last (it needs the servers of everything else).
NODES: tuple[NodeSpec, ...] = (
    NodeSpec("ara_sim", "sim_world", "sim_world", "sim_world.yaml", mode="sim"),
    NodeSpec("ara_magnet", "ara-fake-arduino", "fake_arduino", None, mode="sim", ros=False),
    NodeSpec("ara_magnet", "arduino_bridge", "arduino_bridge", "arduino_bridge.yaml"),
    NodeSpec("ara_perception", "surface_assessor", "surface_assessor", "surface_assessor.yaml"),
    NodeSpec("ara_mobile", "odometry", "odometry", "odometry.yaml"),
    NodeSpec("ara_mobile", "marker_localizer", "marker_localizer", "marker_localizer.yaml"),
    NodeSpec("ara_mobile", "mobile_tracker", "mobile_tracker", "mobile_tracker.yaml"),
    NodeSpec("ara_inchworm", "ara-fake-dynamixel", "fake_dynamixel", None, mode="fake_dynamixel", ros=False),
    NodeSpec("ara_inchworm", "arm_driver", "arm_driver", "arm_driver.yaml"),
    NodeSpec("ara_inchworm", "inchworm_planner", "inchworm_planner", "inchworm_planner.yaml"),
    NodeSpec("ara_inspection", "inspector", "inspector", "inspector.yaml"),
    NodeSpec("ara_switching", "switching_controller", "switching_controller", "switching_controller.yaml"),
    NodeSpec("ara_inspection", "live_view", "live_view", "live_view.yaml", mode="foxglove"),
)

_NS_RE = re.compile(r"^(/[A-Za-z][A-Za-z0-9_]*)+$")


def normalize_namespace(ns: str | None) -> str:
    """``None``/'' -> '/'; 'ara1' -> '/ara1'; refuses names ROS would refuse."""
    if not ns or ns == "/":
        return "/"
    ns = "/" + ns.strip("/")
    if not _NS_RE.match(ns):
        raise PlanError(f"namespace {ns!r} is not a valid ROS namespace (letters, digits, _; no leading digit)")
    return ns


def bin_dirs() -> list[Path]:
    """Where console scripts live: this interpreter's bin (the venv), then PATH."""
    dirs = [Path(sys.executable).parent]
    dirs += [Path(p) for p in os.environ.get("PATH", "").split(os.pathsep) if p]
    return dirs


def find_executable(spec: NodeSpec, search: list[Path] | None = None) -> Path | None:
    """The executable of ``spec``: a console script on the search path, or colcon's install tree."""
    for d in search or bin_dirs():
        p = d / spec.executable
        if p.is_file() and os.access(p, os.X_OK):
            return p
    # colcon: install/<pkg>/lib/<pkg>/<exe>
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            p = Path(prefix) / "lib" / spec.package / spec.executable
            if p.is_file() and os.access(p, os.X_OK):
                return p
    found = shutil.which(spec.executable)
    return Path(found) if found and search is None else None


def package_config_dirs(package: str) -> list[Path]:
    """The package's installed config/ folder (none when the package has no share directory)."""
    try:
        return [package_share(package, "config")]
    except PackageShareError:
        return []


def find_params(spec: NodeSpec, params_dir: Path | None, sim: bool = False) -> list[Path]:
    """The parameter files for ``spec``, lowest priority first (see the module docstring)."""
    if spec.config is None:
        return []
    out: list[Path] = []
    for d in package_config_dirs(spec.package):
        if (d / spec.config).is_file():
            out.append(d / spec.config)
            break
    bringup = bringup_config_dir()
    out.append(bringup / spec.config)
    if sim:
        out.append(bringup / "sim" / spec.config)
    if params_dir is not None:
        out.append(params_dir / spec.config)
    return [p for p in out if p.is_file()]


def bringup_config_dir() -> Path:
    return package_share("ara_bringup", "config")


@dataclass
class Launch:
    """A resolved entry: what to run and how to tell it is up."""

    spec: NodeSpec
    command: list[str]
    namespace: str
    params_files: list[Path]
    ready_file: Path | None = None

    @property
    def full_name(self) -> str:
        return (self.namespace.rstrip("/") + "/" + self.spec.name) if self.spec.ros else self.spec.name


@dataclass
class Plan:
    launches: list[Launch] = field(default_factory=list)
    skipped: list[tuple[NodeSpec, str]] = field(default_factory=list)


def build_plan(
    *,
    sim: bool = False,
    params_dir: str | Path | None = None,
    namespace: str | None = None,
    only: list[str] | None = None,
    skip: list[str] | None = None,
    search: list[Path] | None = None,
    run_dir: Path | None = None,
    fake_dynamixel: bool = False,
    foxglove: bool = False,
) -> Plan:
    """Resolve the node table into command lines; nodes not installed go to ``skipped``.

    ``fake_dynamixel``: the arm runs on ``ara-fake-dynamixel`` (a Protocol 2.0 servo bus on a pty,
    fault commands on ``<link>.control``) with ``arm_driver``'s ``backend: dynamixel``, not SimulatedArm.
    ``foxglove``: also the live view (``live_view``: a Foxglove WebSocket server, its own process).
    """
    ns = normalize_namespace(namespace)
    pdir = Path(params_dir) if params_dir else None
    if pdir is not None and not pdir.is_dir():
        raise PlanError(f"--params {pdir}: no such folder")
    names = {s.name for s in NODES} | {s.executable for s in NODES}
    for n in (only or []) + (skip or []):
        if n not in names:
            raise PlanError(f"unknown node {n!r}: one of {sorted({s.name for s in NODES})}")
    run_dir = run_dir or Path(tempfile.mkdtemp(prefix="ara_bringup_"))
    link = run_dir / ("arduino" + ns.replace("/", "_").rstrip("_"))
    dxl_link = run_dir / ("dynamixel" + ns.replace("/", "_").rstrip("_"))
    plan = Plan()
    for spec in NODES:
        if spec.mode == "sim" and not sim or spec.mode == "robot" and sim:
            continue
        if spec.mode == "fake_dynamixel" and not fake_dynamixel:
            continue
        if spec.mode == "foxglove" and not foxglove:
            continue
        if only and spec.name not in only and spec.executable not in only:
            continue
        if skip and (spec.name in skip or spec.executable in skip):
            plan.skipped.append((spec, "skipped (--skip)"))
            continue
        exe = find_executable(spec, search)
        if exe is None:
            plan.skipped.append((spec, f"not installed (no executable {spec.executable})"))
            continue
        if not spec.ros:
            if spec.mode == "fake_dynamixel":
                cmd = [str(exe), "--link", str(dxl_link), "--control", f"{dxl_link}.control"]
                plan.launches.append(Launch(spec, cmd, ns, [], ready_file=dxl_link))
                continue
            plan.launches.append(Launch(spec, [str(exe), "--link", str(link)], ns, [], ready_file=link))
            continue
        params = find_params(spec, pdir, sim)
        cmd = [str(exe), "--ros-args", "-r", f"__node:={spec.name}"]
        if ns != "/":
            cmd += ["-r", f"__ns:={ns}"]
        for p in params:
            cmd += ["--params-file", str(p)]
        if sim and spec.name == "arduino_bridge":
            cmd += ["-p", f"port:={link}"]
        if fake_dynamixel and spec.name == "arm_driver":
            cmd += ["-p", "backend:=dynamixel", "-p", f"port:={dxl_link}"]
        plan.launches.append(Launch(spec, cmd, ns, params))
    return plan
