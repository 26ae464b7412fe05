"""The whole suite under one namespace keeps every name inside it.

``test_integration_bringup.py`` runs two robots side by side (two nodes each, to spare this
machine's two cores). This test runs every node of ``ara-bringup --sim`` under ``/ara1`` and
checks, from the ROS graph, that each of them publishes, subscribes, serves and calls only names
below ``/ara1/`` (the global ``/rosout`` and ``/parameter_events`` aside): a second robot under
``/ara2`` then shares no topic, service or action with it, so no message can cross.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ara_harness import repo_root, wait_until

sys.path.insert(0, str(Path(__file__).parent))
from test_integration_bringup import Bringup  # noqa: E402

GLOBAL = {"/rosout", "/parameter_events"}
EXPECTED = {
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
}


def _names_of(node, name: str, ns: str) -> set[str]:
    names = set()
    for getter in (
        node.get_publisher_names_and_types_by_node,
        node.get_subscriber_names_and_types_by_node,
        node.get_service_names_and_types_by_node,
        node.get_client_names_and_types_by_node,
    ):
        names |= {topic for topic, _types in getter(name, ns)}
    return names


def test_whole_suite_under_a_namespace_keeps_every_name_inside(ros, tmp_path):
    assert (repo_root() / "ara_bringup").is_dir()
    bringup = Bringup(tmp_path, "--sim", "--namespace", "/ara1")
    try:
        bringup.wait_line(r"all \d+ up", 180)
        graph = ros.node
        up = wait_until(
            lambda: EXPECTED <= {n for n, ns in graph.get_node_names_and_namespaces() if ns == "/ara1"} and True,
            30,
            message=f"not every node is up under /ara1:\n{bringup.text}",
        )
        assert up
        assert not [n for n, ns in graph.get_node_names_and_namespaces() if n in EXPECTED and ns != "/ara1"]
        leaks = {}
        for name in sorted(EXPECTED):
            names = _names_of(graph, name, "/ara1")
            assert names, f"{name} has no endpoints"
            outside = sorted(t for t in names - GLOBAL if not t.startswith("/ara1/"))
            if outside:
                leaks[name] = outside
        assert not leaks, f"names outside /ara1: {leaks}"
        # The suite's main channels are really there, inside the namespace.
        topics = {t for t, _ in graph.get_topic_names_and_types()}
        for t in (
            "points",
            "surface_assessment",
            "magnet_state",
            "odom",
            "cmd_vel",
            "robot_mode",
            "joint_states",
            "track_path/_action/status",
            "inchworm_jump/_action/status",
        ):
            assert f"/ara1/{t}" in topics, f"/ara1/{t} missing"
    finally:
        assert bringup.stop() is not None
