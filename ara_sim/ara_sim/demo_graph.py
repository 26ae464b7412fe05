"""Cross-talk and lost nodes in the demo's ROS graph (no rclpy: plain snapshots, checked here).

The demo must not drive on mixed inputs: if the graph holds a second instance of one of the
suite's nodes, a second server of one of its actions or services, or a publisher of one of its
topics from another node than the one that owns it, two graphs have met (another suite on the
same domain, a stray node) and the run stops. A suite node that was in the graph and is gone is a
node that died. The node module takes a :class:`GraphSnapshot` with :func:`take_snapshot` (graph
queries only) and :class:`GraphWatch` decides, over consecutive snapshots so that one odd
discovery moment is not a verdict.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from ara_sim.demo_verdict import RunEnded

# The suite's nodes (ara-bringup --sim), and the names the mission depends on with their owner.
SUITE_NODES = (
    "sim_world",
    "arduino_bridge",
    "surface_assessor",
    "odometry",
    "marker_localizer",
    "mobile_tracker",
    "arm_driver",
    "inchworm_planner",
    "inspector",
    "switching_controller",
)
PUBLISHERS = {  # topic -> the one node that publishes it
    "robot_mode": "switching_controller",
    "surface_assessment": "surface_assessor",
    "magnet_state": "arduino_bridge",
    "wheel_joint_states": "arduino_bridge",
    "odom": "odometry",
    "marker_pose": "marker_localizer",
    "cmd_vel": "mobile_tracker",
    "joint_states": "arm_driver",
    "arm_trajectory": "inchworm_planner",
    "defect_summary": "inspector",
    "points": "sim_world",
    "ground_truth_pose": "sim_world",
}
SERVICES = ("start_mission", "pause_mission", "abort_mission", "set_magnet_mode", "reset_base")
ACTIONS = ("track_path", "inchworm_jump")


UNKNOWN_NODE_NAME = "_NODE_NAME_UNKNOWN_"  # rmw's name for an endpoint of an undiscovered node


def _full(ns: str, name: str) -> str:
    ns = ns if ns.startswith("/") else "/" + ns
    return f"{ns.rstrip('/')}/{name}"


@dataclass(frozen=True)
class GraphSnapshot:
    """What the graph showed at one moment (fully qualified names)."""

    nodes: tuple[str, ...]  # one entry per node in the graph: duplicates are two nodes
    publishers: dict[str, tuple[str, ...]] = field(default_factory=dict)  # topic -> publishing nodes
    servers: dict[str, int] = field(default_factory=dict)  # service (an action: its send_goal) -> count


@dataclass(frozen=True)
class SuiteNames:
    """The names one suite owns, under its namespace (``own`` adds nodes ara-bringup reported)."""

    namespace: str = "/"
    own: tuple[str, ...] = ()

    def nodes(self) -> list[str]:
        names = dict.fromkeys([_full(self.namespace, n) for n in SUITE_NODES] + list(self.own))
        return list(names)

    def topics(self) -> dict[str, str]:
        return {_full(self.namespace, t): _full(self.namespace, n) for t, n in PUBLISHERS.items()}

    def services(self) -> list[str]:
        return [_full(self.namespace, s) for s in SERVICES] + [
            _full(self.namespace, a) + "/_action/send_goal" for a in ACTIONS
        ]


def take_snapshot(node, names: SuiteNames) -> GraphSnapshot:
    """Graph queries on an rclpy node (duck-typed: this module imports no rclpy)."""
    nodes = tuple(_full(ns, n) for n, ns in node.get_node_names_and_namespaces())
    # An endpoint whose participant's node names are not discovered yet reads as rmw's placeholder
    # name: it cannot be told from the owner (seen at start-up on the suite's own arduino_bridge), so
    # it is no evidence; a second suite shows by its node names and their endpoints.
    pubs = {
        t: tuple(
            _full(i.node_namespace, i.node_name)
            for i in node.get_publishers_info_by_topic(t)
            if i.node_name != UNKNOWN_NODE_NAME
        )
        for t in names.topics()
    }
    servers = {s: int(node.count_services(s)) for s in names.services()}
    return GraphSnapshot(nodes, pubs, servers)


def foreign(snap: GraphSnapshot, names: SuiteNames) -> list[str]:
    """Every sign of a second graph in ``snap``: duplicated suite nodes, publishers of the suite's
    topics that are not their owner (or the owner twice), second servers. Empty: none."""
    found = []
    counts = Counter(snap.nodes)
    for n in names.nodes():
        if counts[n] > 1:
            found.append(f"{counts[n]} nodes named {n}")
    for topic, owner in names.topics().items():
        pubs = Counter(snap.publishers.get(topic, ()))
        others = sorted(p for p in pubs if p != owner)
        if others:
            found.append(f"{topic} published by {', '.join(others)} (only {owner} should)")
        elif pubs[owner] > 1:
            found.append(f"{pubs[owner]} publishers of {topic} from nodes named {owner}")
    for s in names.services():
        if snap.servers.get(s, 0) > 1:
            what = (
                s[: -len("/_action/send_goal")] + " action servers"
                if s.endswith("/_action/send_goal")
                else s + " servers"
            )
            found.append(f"{snap.servers[s]} {what}")
    return found


class GraphWatch:
    """Decides cross-talk and lost nodes over consecutive snapshots.

    A finding counts once it is in ``confirm`` snapshots in a row (discovery can show a node twice
    for a moment while it restarts); a suite node counts as lost once it was seen and is missing
    from ``confirm_lost`` snapshots in a row (a loaded machine can delay discovery, never undo it).
    ``pending`` holds the newest snapshot's findings, confirmed or not: the demo starts no mission
    while there is one.
    """

    def __init__(self, names: SuiteNames, confirm: int = 2, confirm_lost: int = 3) -> None:
        self.names = names
        self.confirm, self.confirm_lost = confirm, confirm_lost
        self.seen: set[str] = set()
        self.pending: list[str] = []  # findings of the newest snapshot, confirmed or not
        self._foreign_run: dict[str, int] = {}
        self._lost_run: dict[str, int] = {}

    def update(self, snap: GraphSnapshot) -> tuple[list[str], list[str]]:
        """(confirmed cross-talk findings, confirmed lost nodes) after ``snap``."""
        self.pending = foreign(snap, self.names)
        now = set(self.pending)
        self._foreign_run = {f: self._foreign_run.get(f, 0) + 1 for f in now}
        present = set(snap.nodes)
        for n in self.names.nodes():
            if n in present:
                self.seen.add(n)
        missing = {n for n in self.seen if n not in present}
        self._lost_run = {n: self._lost_run.get(n, 0) + 1 for n in missing}
        crosstalk = sorted(f for f, k in self._foreign_run.items() if k >= self.confirm)
        lost = sorted(n for n, k in self._lost_run.items() if k >= self.confirm_lost)
        return crosstalk, lost

    def all_seen(self) -> bool:
        return set(self.names.nodes()) <= self.seen


class GraphGuard:
    """Checks, at most every ``interval`` seconds, that the suite is alone and whole; raises
    :class:`~ara_sim.demo_verdict.RunEnded` (``cross_talk`` or ``node_died``) otherwise.

    ``snapshot``: takes a :class:`GraphSnapshot` (the demo's node); ``alive``: whether the process
    that runs the suite (ara-bringup) still runs (None: not ours, attached).
    """

    def __init__(self, watch: GraphWatch, snapshot, alive=None, interval: float = 1.0) -> None:
        self.watch, self.snapshot, self.alive, self.interval = watch, snapshot, alive, interval
        self.checks = 0
        self._next = -float("inf")

    def check(self, now: float, force: bool = False) -> None:
        if self.alive is not None and not self.alive():
            raise RunEnded("node_died", "a node died: ara-bringup stopped the suite (see bringup.log and logs/)")
        if now < self._next and not force:
            return
        self._next = now + self.interval
        crosstalk, lost = self.watch.update(self.snapshot())
        self.checks += 1
        if crosstalk:
            raise RunEnded("cross_talk", "another ROS graph shares this domain: " + "; ".join(crosstalk))
        if lost:
            raise RunEnded("node_died", "suite node(s) left the ROS graph: " + ", ".join(lost))

    def controller_up(self) -> bool:
        return any(n.endswith("/switching_controller") for n in self.watch.seen)
