"""The wheel plant of the mobile DDS tests, seen from the test: ara_mobile's
``test/nodes/diff_drive_plant.py`` in its own process, the commands it is sent (``cmd_vel``, with
the time each arrived here) and its true pose (``plant_truth``)."""

from __future__ import annotations

import math
import threading
import time

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from std_srvs.srv import SetBool

from ara_harness.environment import repo_root
from ara_harness.wait import wait_until

PLANT_SCRIPT = repo_root() / "ara_mobile" / "test" / "nodes" / "diff_drive_plant.py"


class PlantProcess:
    """``launch_node`` the plant under ``namespace`` with ``params`` (see the script's docstring);
    returns once the plant's true pose arrives here and it hears ``cmd_vel``."""

    def __init__(self, ros, launch_node, namespace: str, **params) -> None:
        self.ros = ros
        self.namespace = namespace
        self.lock = threading.Lock()
        self.cmds: list[tuple[float, float, float]] = []  # (time.monotonic() here, v, w)
        self._truth: Odometry | None = None
        self.process = launch_node(str(PLANT_SCRIPT), namespace=namespace, params=params)
        ros.node.create_subscription(Twist, f"{namespace}/cmd_vel", self._on_cmd, 50)
        ros.node.create_subscription(Odometry, f"{namespace}/plant_truth", self._on_truth, 10)
        self._publishing = ros.client(SetBool, f"{namespace}/diff_drive_plant/set_publishing")
        wait_until(lambda: self._truth is not None, 15, message="the plant's true pose")

    def _on_cmd(self, msg: Twist) -> None:
        with self.lock:
            self.cmds.append((time.monotonic(), msg.linear.x, msg.angular.z))

    def _on_truth(self, msg: Odometry) -> None:
        self._truth = msg

    @property
    def pose(self) -> tuple[float, float, float]:
        """The true (x, y, yaw) last received."""
        m = self._truth
        q = m.pose.pose.orientation
        return m.pose.pose.position.x, m.pose.pose.position.y, 2.0 * math.atan2(q.z, q.w)

    def settled_pose(self, timeout: float = 5.0) -> tuple[float, float, float]:
        """The true pose once a fresh one (sent after this call) has arrived."""
        seen = self._truth
        wait_until(lambda: self._truth is not seen, timeout, message="a fresh true pose")
        return self.pose

    def last_cmd(self) -> tuple[float, float, float] | None:
        with self.lock:
            return self.cmds[-1] if self.cmds else None

    def set_publishing(self, on: bool) -> float:
        """Stop or resume the plant's sensor stream; the plant's monotonic time of the switch."""
        resp = self.ros.call(self._publishing, SetBool.Request(data=on))
        assert resp.success
        return float(resp.message)
