"""Root pytest configuration: every package's tests and tests/ share the ROS harness.

The ROS environment (a private ROS_DOMAIN_ID, loopback discovery, a temporary ROS_LOG_DIR) is
set here, at import time, before any test module can import rclpy.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "tests"))

from ara_harness.environment import configure_ros_environment  # noqa: E402

configure_ros_environment()

pytest_plugins = ["ara_harness.fixtures"]
