"""ROS 2 node ``arduino_bridge``: the one owner of the serial link to the ARA firmware.

Publishes ``magnet_state`` (ara_msgs/MagnetState, one per foot per telemetry frame), ``imu``
(sensor_msgs/Imu), ``wheel_joint_states`` (sensor_msgs/JointState), ``diagnostics``
(diagnostic_msgs/DiagnosticArray); subscribes ``cmd_vel`` (geometry_msgs/Twist); serves
``set_magnet_mode`` (ara_msgs/SetMagnetMode), answered only when the firmware reports the mode
reached, or with success=false and the reason.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, fields

from ara_common.params import Spec
from ara_common.ros_node import declare, on_set, run_node
from ara_msgs.msg import MagnetState
from ara_msgs.srv import SetMagnetMode
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState

from . import protocol as p
from .bridge import WHEEL_NAMES, BridgeError, FootView, Geometry, MagnetBridge, foot_view
from .link import ArduinoLink, LinkConfig, LinkError


@dataclass(frozen=True)
class BridgeParams:
    """Every parameter of the node (units and ranges in SPECS and config/arduino_bridge.yaml)."""

    port: str = "/tmp/ara_arduino"
    baud: int = 115200
    wheel_radius: float = 0.05
    track_width: float = 0.30
    max_wheel_speed: float = 10.0
    cmd_vel_timeout: float = 0.5
    wheel_refresh_period: float = 0.1
    magnet_timeout: float = 5.0
    telemetry_stale: float = 0.5
    reconnect_backoff_min: float = 0.1
    reconnect_backoff_max: float = 2.0
    link_liveness_periods: float = 125.0
    diagnostics_period: float = 1.0
    imu_frame_id: str = "base_link"
    magnet_kp: float = 40.0
    magnet_ki: float = 10.0
    magnet_kd: float = 0.0
    magnet_tilt_kp: float = 60.0


SPECS = {
    "port": Spec("serial device or symlink (e.g. the link of ara-fake-arduino)", read_only=True),
    "baud": Spec("serial baud rate", 1200, 2000000, read_only=True),
    "wheel_radius": Spec("[m] wheel radius", 0.005, 0.5),
    "track_width": Spec("[m] distance between the left and right wheels", 0.05, 2.0),
    "max_wheel_speed": Spec("[rad/s] wheel speed limit; twists are scaled to respect it", 0.1, 100.0),
    "cmd_vel_timeout": Spec("[s] a cmd_vel older than this stops the wheels", 0.05, 10.0),
    # must stay below the firmware watchdog (0.25 s)
    "wheel_refresh_period": Spec("[s] wheel command refresh (also the heartbeat)", 0.01, 0.2),
    "magnet_timeout": Spec("[s] default wait for a magnet mode to be reached", 0.1, 60.0),
    "telemetry_stale": Spec("[s] telemetry older than this: the host interlock refuses releases", 0.05, 10.0),
    "reconnect_backoff_min": Spec("[s] first reconnect delay", 0.01, 10.0, read_only=True),
    "reconnect_backoff_max": Spec("[s] longest reconnect delay (doubling backoff)", 0.01, 60.0, read_only=True),
    # x 16 ms: 0.08 .. 16 s of silence
    "link_liveness_periods": Spec(
        "[telemetry periods] no valid frame for this long -> link lost, reopened", 5.0, 1000.0
    ),
    "diagnostics_period": Spec("[s] diagnostics publication period", 0.1, 60.0),
    "imu_frame_id": Spec("frame of the imu message"),
    # the firmware accepts 0..1000
    "magnet_kp": Spec("[PWM/mm] array distance PID proportional gain (lab: 40)", 0.0, 1000.0),
    "magnet_ki": Spec("[PWM/(mm s)] integral gain (lab: 10)", 0.0, 1000.0),
    "magnet_kd": Spec("[PWM/(mm/s)] derivative gain, on the measurement (lab: 0)", 0.0, 1000.0),
    "magnet_tilt_kp": Spec("[PWM/mm] tilt correction from the two side sensors", 0.0, 1000.0),
}
# Node parameter -> firmware parameter id: pushed on every (re)connect and on change.
_FW_PARAMS = {
    "magnet_kp": p.PARAM_KP,
    "magnet_ki": p.PARAM_KI,
    "magnet_kd": p.PARAM_KD,
    "magnet_tilt_kp": p.PARAM_TILT_KP,
}


def check_combination(params: BridgeParams) -> None:
    """Raise ``ValueError`` for values that are fine alone but not together."""
    if params.reconnect_backoff_max < params.reconnect_backoff_min:
        raise ValueError("reconnect_backoff_max < reconnect_backoff_min")
    if not params.port:
        raise ValueError("port is empty")


class ArduinoBridgeNode(Node):
    """The rclpy wrapper around :class:`~ara_magnet.bridge.MagnetBridge`."""

    def __init__(self, **kwargs) -> None:
        super().__init__("arduino_bridge", **kwargs)
        self.params: BridgeParams = declare(self, BridgeParams, SPECS, check=check_combination)
        self.add_on_set_parameters_callback(on_set(self, BridgeParams, SPECS, self._apply))

        self.pub_magnet = self.create_publisher(MagnetState, "magnet_state", 20)
        self.pub_imu = self.create_publisher(Imu, "imu", 20)
        self.pub_wheels = self.create_publisher(JointState, "wheel_joint_states", 20)
        self.pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", 10)

        self.link = ArduinoLink(
            LinkConfig(
                port=self.params.port,
                baud=self.params.baud,
                backoff_min_s=self.params.reconnect_backoff_min,
                backoff_max_s=self.params.reconnect_backoff_max,
                heartbeat_period_s=self.params.wheel_refresh_period,
                liveness_periods=self.params.link_liveness_periods,
            ),
            on_telemetry=self._on_telemetry,
            on_state=self._on_link_state,
        )
        self.bridge = MagnetBridge(self.link, self._geometry(), stale_s=self.params.telemetry_stale)
        self._twist: tuple[float, float] = (0.0, 0.0)
        self._twist_time = 0.0
        self._link_event = ""
        self._lock = threading.Lock()
        self._gains_pending = True  # pushed from an executor thread, never the link's reader

        self.create_subscription(Twist, "cmd_vel", self._on_cmd_vel, 10)
        self.create_service(
            SetMagnetMode, "set_magnet_mode", self._on_set_magnet, callback_group=ReentrantCallbackGroup()
        )
        self._wheel_timer = self.create_timer(
            self.params.wheel_refresh_period, self._refresh_wheels, callback_group=MutuallyExclusiveCallbackGroup()
        )
        self._diag_timer = self.create_timer(self.params.diagnostics_period, self._publish_diagnostics)
        self.link.start()

    def _geometry(self) -> Geometry:
        return Geometry(self.params.wheel_radius, self.params.track_width, self.params.max_wheel_speed)

    # ---- parameters -------------------------------------------------------------------------
    def _apply(self, cand: BridgeParams) -> None:
        """Take an accepted update into the bridge, the link and the timers (ValueError refuses it)."""
        check_combination(cand)
        changed = {f.name for f in fields(BridgeParams) if getattr(cand, f.name) != getattr(self.params, f.name)}
        self.params = cand  # _geometry() reads it
        self.bridge.geom = self._geometry()
        self.bridge.stale_s = cand.telemetry_stale
        self.link.cfg.heartbeat_period_s = cand.wheel_refresh_period
        self.link.cfg.liveness_periods = cand.link_liveness_periods
        if changed & set(_FW_PARAMS):
            self._gains_pending = True
        self._wheel_timer.timer_period_ns = int(cand.wheel_refresh_period * 1e9)
        self._diag_timer.timer_period_ns = int(cand.diagnostics_period * 1e9)

    # ---- telemetry -> topics ---------------------------------------------------------------------
    def _on_link_state(self, up: bool, why: str) -> None:
        with self._lock:
            self._link_event = why
        if up:
            self._gains_pending = True  # a rebooted or replaced board has its own defaults
            st = self.link.stats
            if st.disconnects:
                self.get_logger().info(
                    f"link up: {why}; recovered after {st.last_outage_s:.2f} s down (lost: {st.last_loss})"
                )
            else:
                self.get_logger().info(f"link up: {why}")
        else:
            self.get_logger().warning(f"link down: {why} (reconnecting with backoff)")
            tel = self.bridge.telemetry
            if tel is not None:
                stamp = self.get_clock().now().to_msg()
                for k in range(2):
                    self.pub_magnet.publish(self._magnet_msg(self.bridge.view(k), stamp))
        self._publish_diagnostics()

    @staticmethod
    def _magnet_msg(v: FootView, stamp) -> MagnetState:
        m = MagnetState()
        m.header.stamp = stamp
        m.header.frame_id = "foot_front" if v.foot == p.FOOT_FRONT else "foot_rear"
        m.foot = v.foot
        m.mode = v.mode
        m.requested_mode = v.requested_mode
        m.distance_mm = [float(v.distance_mm[0]), float(v.distance_mm[1])]
        m.setpoint_mm = float(v.setpoint_mm)
        m.on_surface = bool(v.on_surface)
        m.fault = v.fault
        return m

    def _on_telemetry(self, tel: p.Telemetry) -> None:
        self.bridge.on_telemetry(tel)
        stamp = self.get_clock().now().to_msg()
        for k in range(2):
            self.pub_magnet.publish(self._magnet_msg(foot_view(k, tel.feet[k]), stamp))
        imu = Imu()
        imu.header.stamp = stamp
        imu.header.frame_id = self.params.imu_frame_id
        imu.orientation_covariance[0] = -1.0  # no orientation estimate (REP-145)
        imu.angular_velocity.z = tel.gyro_z_mrad_s / 1000.0
        imu.linear_acceleration.x = tel.accel_cm_s2[0] / 100.0
        imu.linear_acceleration.y = tel.accel_cm_s2[1] / 100.0
        imu.linear_acceleration.z = tel.accel_cm_s2[2] / 100.0
        if tel.faults & p.FAULT_IMU:
            imu.angular_velocity_covariance[0] = -1.0
        self.pub_imu.publish(imu)
        js = JointState()
        js.header.stamp = stamp
        js.name = list(WHEEL_NAMES)
        js.position = self.bridge.wheel_positions()
        js.velocity = [float(x) for x in self.bridge.wheel_velocity]
        self.pub_wheels.publish(js)

    # ---- cmd_vel ---------------------------------------------------------------------------------
    def _on_cmd_vel(self, msg: Twist) -> None:
        v, w = msg.linear.x, msg.angular.z
        if not (math.isfinite(v) and math.isfinite(w)):
            self.get_logger().warning(f"ignored non-finite cmd_vel v={v} w={w}; wheels stop")
            v, w = 0.0, 0.0
        with self._lock:
            self._twist = (v, w)
            self._twist_time = time.monotonic()
        self._send_wheels()

    def _refresh_wheels(self) -> None:
        if self._gains_pending and self.link.connected:
            self._push_gains()
        self._send_wheels()

    def _push_gains(self) -> None:
        """Send the magnet PID gains to the firmware and read them back."""
        self._gains_pending = False
        for name, pid in _FW_PARAMS.items():
            value = float(getattr(self.params, name))
            try:
                self.link.set_param(pid, value)
            except LinkError as exc:
                self.get_logger().warning(f"could not set firmware {name}={value}: {exc}; retrying")
                self._gains_pending = True
                return
        self.get_logger().info(
            "firmware gains set: " + ", ".join(f"{n}={getattr(self.params, n):g}" for n in _FW_PARAMS)
        )

    def _send_wheels(self) -> None:
        if not self.link.connected:
            return
        with self._lock:
            v, w = self._twist
            if time.monotonic() - self._twist_time > self.params.cmd_vel_timeout:
                v, w = 0.0, 0.0
        try:
            self.bridge.set_twist(v, w)
        except BridgeError as exc:
            self.get_logger().warning(f"cmd_vel refused: {exc}")
        except LinkError as exc:
            self.get_logger().debug(f"wheel command not sent: {exc}")

    # ---- set_magnet_mode -------------------------------------------------------------------------
    def _on_set_magnet(self, req: SetMagnetMode.Request, resp: SetMagnetMode.Response):
        timeout = req.timeout_s if req.timeout_s > 0 else self.params.magnet_timeout
        try:
            res = self.bridge.set_magnet(req.foot, req.mode, float(req.setpoint_mm), float(timeout))
        except BridgeError as exc:
            self.get_logger().warning(
                f"set_magnet_mode refused: {exc} (foot={req.foot} mode={req.mode} setpoint_mm={req.setpoint_mm})"
            )
            resp.success = False
            resp.message = f"bad request: {exc}"
            v = self.bridge.view(req.foot) if req.foot in (0, 1) else None
        else:
            resp.success = res.success
            resp.message = res.message
            v = res.state
            text = f"set_magnet_mode foot={req.foot} mode={req.mode}: {res.message}"
            if res.success:
                self.get_logger().info(text)
            else:
                self.get_logger().warning(text)
        if v is not None:
            resp.state = self._magnet_msg(v, self.get_clock().now().to_msg())
        return resp

    # ---- diagnostics ---------------------------------------------------------------------------
    def _publish_diagnostics(self) -> None:
        st = self.link.stats
        tel = self.bridge.telemetry
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        link = DiagnosticStatus(name="arduino_bridge: link", hardware_id=self.params.port)
        up = self.link.connected
        link.level = DiagnosticStatus.OK if up else DiagnosticStatus.ERROR
        with self._lock:
            event = self._link_event
        link.message = "connected" if up else f"disconnected: {event or st.last_error}"
        dec = self.link.decoder.stats
        vals = {
            "connected": up,
            "connects": st.connects,
            "disconnects": st.disconnects,
            "telemetry_frames": st.telemetry,
            "telemetry_seq_gaps": st.telemetry_seq_gaps,
            "host_crc_errors": dec.crc_errors,
            "host_dropped_bytes": dec.dropped_bytes,
            "last_error": st.last_error,
            "device": st.device,
            "last_loss": st.last_loss,
            "last_outage_s": f"{st.last_outage_s:.3f}",
            "liveness_limit_s": f"{self.link.silence_limit_s():.3f}",
        }
        if tel is not None:
            vals.update(
                {
                    "fw_crc_errors": tel.rx_crc_errors,
                    "fw_dropped_bytes": tel.rx_dropped_bytes,
                    "fw_frames": tel.rx_frames,
                    "fw_faults": f"{tel.faults:#06x}",
                    "watchdog_tripped": bool(tel.faults & p.FAULT_WATCHDOG),
                }
            )
            if tel.faults & p.FAULT_WATCHDOG and up:
                link.level = DiagnosticStatus.WARN
                link.message = "connected; firmware watchdog tripped (wheels stopped)"
        link.values = [KeyValue(key=k, value=str(v)) for k, v in vals.items()]
        arr.status.append(link)
        if tel is not None:
            for k, name in ((0, "front"), (1, "rear")):
                v = self.bridge.view(k)
                s = DiagnosticStatus(name=f"arduino_bridge: magnet {name}", hardware_id=self.params.port)
                s.level = DiagnosticStatus.ERROR if v.mode == p.MODE_FAULT else DiagnosticStatus.OK
                s.message = f"{p.MODE_NAMES.get(v.mode, v.mode)}" + (f" ({v.fault})" if v.fault else "")
                s.values = [
                    KeyValue(key="distance_mm", value=f"{v.distance_mm[0]:.3f} {v.distance_mm[1]:.3f}"),
                    KeyValue(key="setpoint_mm", value=f"{v.setpoint_mm:.3f}"),
                    KeyValue(key="on_surface", value=str(v.on_surface)),
                ]
                arr.status.append(s)
        self.pub_diag.publish(arr)

    def destroy_node(self) -> None:
        # The context may already be shut down (SIGINT/SIGTERM): no more publishing from the link.
        self.link.on_state = None
        self.link.on_telemetry = None
        self.link.stop()
        super().destroy_node()


def main(args=None) -> int:
    return run_node(ArduinoBridgeNode, args=args, name="arduino_bridge", num_threads=4)


if __name__ == "__main__":
    raise SystemExit(main())
