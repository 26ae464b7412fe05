"""Cross-talk and lost nodes in the demo's graph: snapshots of one suite, two suites, stray nodes."""

from __future__ import annotations

import pytest

from ara_sim.demo_graph import (
    ACTIONS,
    PUBLISHERS,
    SERVICES,
    SUITE_NODES,
    GraphGuard,
    GraphSnapshot,
    GraphWatch,
    SuiteNames,
    foreign,
)
from ara_sim.demo_verdict import RunEnded

NAMES = SuiteNames()


def one_suite(ns: str = "") -> GraphSnapshot:
    """What the graph shows with one suite (plus the demo, the recorder and a probe)."""
    nodes = tuple(f"{ns}/{n}" for n in SUITE_NODES) + ("/ara_demo", "/ara_record", "/ara_bringup_probe_1")
    pubs = {f"{ns}/{t}": (f"{ns}/{n}",) for t, n in PUBLISHERS.items()}
    servers = {f"{ns}/{s}": 1 for s in SERVICES} | {f"{ns}/{a}/_action/send_goal": 1 for a in ACTIONS}
    return GraphSnapshot(nodes, pubs, servers)


def merged(a: GraphSnapshot, b: GraphSnapshot) -> GraphSnapshot:
    pubs = {t: a.publishers.get(t, ()) + b.publishers.get(t, ()) for t in set(a.publishers) | set(b.publishers)}
    servers = {s: a.servers.get(s, 0) + b.servers.get(s, 0) for s in set(a.servers) | set(b.servers)}
    return GraphSnapshot(a.nodes + b.nodes, pubs, servers)


def test_one_suite_is_clean_and_a_namespaced_suite_beside_it_too():
    assert foreign(one_suite(), NAMES) == []
    assert foreign(merged(one_suite(), one_suite("/ara2")), NAMES) == []  # other names: no cross-talk


def test_a_second_suite_on_the_same_names_is_found_everywhere():
    found = foreign(merged(one_suite(), one_suite()), NAMES)
    assert "2 nodes named /switching_controller" in found
    assert "2 publishers of /surface_assessment from nodes named /surface_assessor" in found
    assert "2 /track_path action servers" in found and "2 /start_mission servers" in found
    assert len(found) == len(SUITE_NODES) + len(PUBLISHERS) + len(SERVICES) + len(ACTIONS)


@pytest.mark.parametrize(
    "change, expect",
    [
        # a stray camera publishing assessments under another name
        (
            lambda s: s.publishers.update({"/surface_assessment": ("/surface_assessor", "/foreign_camera")}),
            "/surface_assessment published by /foreign_camera (only /surface_assessor should)",
        ),
        # a second tracker somewhere serving the suite's action
        (lambda s: s.servers.update({"/track_path/_action/send_goal": 2}), "2 /track_path action servers"),
        # a teleop node driving the wheels
        (lambda s: s.publishers.update({"/cmd_vel": ("/mobile_tracker", "/teleop")}), "/cmd_vel published by /teleop"),
    ],
)
def test_one_foreign_endpoint_is_named(change, expect):
    snap = one_suite()
    change(snap)
    found = foreign(snap, NAMES)
    assert len(found) == 1 and found[0].startswith(expect), found


def test_nodes_bringup_reported_are_checked_too():
    names = SuiteNames(own=("/coverage_planner",))
    snap = one_suite()
    snap = GraphSnapshot(snap.nodes + ("/coverage_planner", "/coverage_planner"), snap.publishers, snap.servers)
    assert foreign(snap, names) == ["2 nodes named /coverage_planner"]
    assert foreign(snap, NAMES) == []


def test_the_watch_confirms_over_consecutive_snapshots():
    w = GraphWatch(NAMES, confirm=2, confirm_lost=3)
    two = merged(one_suite(), one_suite())
    assert w.update(two) == ([], [])  # once: a restart's moment
    assert "2 nodes named /odometry" in w.pending  # (but no mission starts on it)
    assert w.update(one_suite()) == ([], [])  # gone again: the count starts anew
    assert w.pending == []
    assert w.update(two)[0] == []
    assert "2 nodes named /odometry" in w.update(two)[0]


def test_a_suite_node_that_leaves_the_graph_is_lost_after_three_snapshots():
    w = GraphWatch(NAMES)
    partial = GraphSnapshot(tuple(n for n in one_suite().nodes if n != "/inspector"))
    assert w.update(partial) == ([], [])  # never seen yet: still coming up, not lost
    assert not w.all_seen()
    w.update(one_suite())
    assert w.all_seen()
    for _ in range(2):
        assert w.update(partial)[1] == []
    assert w.update(partial)[1] == ["/inspector"]


def test_the_guard_raises_the_ending_with_the_reason():
    snaps = [one_suite(), merged(one_suite(), one_suite()), merged(one_suite(), one_suite())]
    g = GraphGuard(GraphWatch(NAMES), lambda: snaps.pop(0), interval=1.0)
    g.check(0.0)
    assert g.controller_up() and g.checks == 1
    g.check(0.5)  # within the interval: no graph query
    assert g.checks == 1
    g.check(0.6, force=True)
    assert g.checks == 2 and g.watch.pending  # the second suite, seen once
    snaps.insert(0, merged(one_suite(), one_suite()))
    g.check(1.0)
    with pytest.raises(RunEnded) as exc:
        g.check(2.0)
    assert exc.value.ending == "cross_talk" and "2 /inchworm_jump action servers" in exc.value.reason
    dead = GraphGuard(GraphWatch(NAMES), one_suite, alive=lambda: False)
    with pytest.raises(RunEnded) as exc:
        dead.check(0.0)
    assert exc.value.ending == "node_died" and "ara-bringup" in exc.value.reason


class _Info:
    def __init__(self, ns: str, name: str) -> None:
        self.node_namespace, self.node_name = ns, name


class _GraphNode:
    """Duck-typed graph queries: the suite, plus endpoints whose node is not discovered yet."""

    def __init__(self, unknown_on: str, foreign_on: str | None = None) -> None:
        self.unknown_on, self.foreign_on = unknown_on, foreign_on

    def get_node_names_and_namespaces(self):
        return [(n, "/") for n in SUITE_NODES]

    def get_publishers_info_by_topic(self, topic):
        owner = PUBLISHERS[topic.lstrip("/")]
        infos = [_Info("/", owner)]
        if topic.lstrip("/") == self.unknown_on:
            infos.append(_Info("/_NODE_NAMESPACE_UNKNOWN_", "_NODE_NAME_UNKNOWN_"))
        if topic.lstrip("/") == self.foreign_on:
            infos.append(_Info("/", "foreign_camera"))
        return infos

    def count_services(self, name):
        return 1


def test_an_endpoint_of_an_undiscovered_node_is_no_cross_talk_but_a_named_stranger_is():
    from ara_sim.demo_graph import take_snapshot

    assert foreign(take_snapshot(_GraphNode("magnet_state"), NAMES), NAMES) == []
    found = foreign(take_snapshot(_GraphNode("magnet_state", foreign_on="surface_assessment"), NAMES), NAMES)
    assert found and "/foreign_camera" in found[0]
