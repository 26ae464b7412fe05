"""ARA shared core (plain Python; rclpy only inside :mod:`ara_common.ros_node`).

- :mod:`ara_common.transforms`: quaternions and rigid transforms (one validation rule), yaw
- :mod:`ara_common.stamps`: ``builtin_interfaces/Time`` <-> seconds
- :mod:`ara_common.enums`: Foot, MagnetMode, MissionState, SurfaceMode (the ``ara_msgs`` codes)
- :mod:`ara_common.events`: the mission event names
- :mod:`ara_common.params`: typed node parameters (Spec, range check, describe)
- :mod:`ara_common.ros_node`: declare / on_set for rclpy nodes, and ``run_node()``, every node's main
- :mod:`ara_common.process`: stop child processes (SIGINT -> SIGTERM -> SIGKILL)
"""

__version__ = "0.1.0"
