"""The integer codes the packages exchange, as :class:`~enum.IntEnum` (values pinned to ``ara_msgs``
by ``test/test_enums.py``): the feet, the magnet modes, the mission states and the surface modes.

Plain Python: the firmware protocol, the switching machine and the simulator use them without ROS.
"""

from __future__ import annotations

from enum import IntEnum


class Foot(IntEnum):
    """``ara_msgs/MagnetState`` and ``InchwormJump`` FRONT / REAR (the firmware's foot index too)."""

    FRONT = 0
    REAR = 1

    @property
    def other(self) -> "Foot":
        """The other foot."""
        return Foot.REAR if self is Foot.FRONT else Foot.FRONT

    @property
    def frame(self) -> str:
        """The foot's TF frame: ``foot_front`` / ``foot_rear``."""
        return f"foot_{self.name.lower()}"


class MagnetMode(IntEnum):
    """``ara_msgs/MagnetState`` modes (the firmware's mode codes too)."""

    UNTOUCHED = 0  # array held 1.0 mm above the steel: the wheels drive
    TOUCHED = 1  # array on the steel: full holding force
    MOVING = 2  # travelling between setpoints
    FAULT = 3  # sensor out of range, stalled motor, link lost


class MissionState(IntEnum):
    """``ara_msgs/RobotMode`` states of the switching controller."""

    IDLE = 0  # no mission running
    MOBILE = 1  # driving along the coverage path
    ASSESS = 2  # stopped, waiting for consistent surface assessments
    INCHWORM = 3  # executing an inch-worm jump
    HOLD = 4  # wheels stopped, magnets held; leaving needs an explicit resume
    DONE = 5  # mission finished
    APPROACH = 6  # driving slowly towards a foothold the arm can reach, then ASSESS again


class SurfaceMode(IntEnum):
    """``ara_msgs/SurfaceAssessment`` modes: what one assessment implies."""

    MOBILE = 0  # drivable: keep driving
    INCHWORM = 1  # a plane with room for a foot, not drivable: worm onto it
    HOLD = 2  # no usable plane: stop the wheels, hold both magnets


__all__ = ["Foot", "MagnetMode", "MissionState", "SurfaceMode"]
