"""pytest fixtures of the harness: ``ros``, ``launch_node``, ``shared_data``."""

from __future__ import annotations

import os

import pytest

from ara_harness.environment import shared_data_dir
from ara_harness.process import NodeProcess, NodeStartError
from ara_harness.wait import wait_until


@pytest.fixture(scope="module")
def ros():
    """An rclpy node in the test process (see :class:`ara_harness.client.RosTestClient`)."""
    from ara_harness.client import RosTestClient

    client = RosTestClient()
    try:
        yield client
    finally:
        client.close()


@pytest.fixture
def launch_node(ros):
    """Start nodes as separate processes; every one is stopped when the test ends.

    ``launch_node(executable, *, name=None, namespace=None, params=None, params_file=None,
    remaps=None, args=(), env=None, wait=True, timeout=20)`` returns a :class:`NodeProcess`
    once the node is in the ROS graph (``wait=True``), or raises :class:`NodeStartError` with
    the node's last log lines when it exits or never appears.
    """
    started: list[NodeProcess] = []

    def _launch(
        executable,
        *,
        name=None,
        namespace=None,
        params=None,
        params_file=None,
        remaps=None,
        args=(),
        env=None,
        wait=True,
        timeout=20.0,
        graph_name=None,
    ):
        proc = NodeProcess(
            executable,
            name=name,
            namespace=namespace,
            params=params,
            params_file=params_file,
            remaps=remaps,
            args=args,
            env=env,
        )
        started.append(proc)
        if wait:
            node_name = graph_name or proc.name
            ns = namespace if namespace else "/"
            if not ns.startswith("/"):
                ns = "/" + ns

            def up() -> bool:
                if not proc.alive():
                    raise NodeStartError(f"node exited during start-up\n{proc.describe()}")
                return (node_name, ns) in ros.node.get_node_names_and_namespaces()

            try:
                wait_until(up, timeout, interval=0.05)
            except TimeoutError as exc:
                raise NodeStartError(f"node not in the graph within {timeout:.0f} s\n{proc.describe()}") from exc
        return proc

    yield _launch
    for proc in reversed(started):
        proc.stop()


@pytest.fixture(scope="session")
def shared_data():
    """``../shared/data``; tests using it skip (with the reason) only when it is absent."""
    path = shared_data_dir()
    if not path.is_dir():
        pytest.skip(f"real data folder {path} is absent (it is present on CI)")
    return path


@pytest.fixture(scope="session")
def ros_domain_id() -> int:
    return int(os.environ["ROS_DOMAIN_ID"])
