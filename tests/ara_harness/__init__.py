"""Test harness shared by every package's tests and the integration tests in ``tests/``.

- :mod:`ara_harness.environment` gives each pytest session its own ROS domain, loopback-only
  discovery and a temporary log directory (done by the root ``conftest.py`` before rclpy loads).
- :class:`NodeProcess` starts a node as its own process, the way ``ros2 run`` would.
- :class:`RosTestClient` is an rclpy node in the test process, spun in a background thread,
  with helpers that wait on the ROS graph (never on sleeps).
"""

from ara_harness.environment import configure_ros_environment, repo_root, shared_data_dir
from ara_harness.process import NodeProcess, NodeStartError, find_executable, stop_process
from ara_harness.wait import wait_until

__all__ = [
    "NodeProcess",
    "NodeStartError",
    "RosTestClient",
    "configure_ros_environment",
    "find_executable",
    "repo_root",
    "shared_data_dir",
    "stop_process",
    "wait_until",
]


def __getattr__(name):
    # RosTestClient imports rclpy: load it lazily so that the environment is configured first.
    if name == "RosTestClient":
        from ara_harness.client import RosTestClient

        return RosTestClient
    raise AttributeError(name)
