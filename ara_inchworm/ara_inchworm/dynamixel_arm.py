"""``DynamixelArm``: the ``ArmBackend`` of the real arm, on ROBOTIS's ``dynamixel_sdk`` (Protocol 2.0).

Per joint a servo id, a direction (+1/-1) and a zero offset [rad]; one servo model's control table for
the bus (``config/dynamixel_<model>.yaml``). ``q = direction * ticks / ticks_per_rad + zero_offset``.

Bus cycle (``step``, at the driver's fixed rate): the goal positions by one ``GroupSyncWrite``, then
one ``GroupSyncRead`` of the block from Hardware Error Status to Present Position (error, current,
velocity, position of every servo in one transaction).

Start (``connect``): open the port, ping every servo, read the present positions, write them as the
goals, and only then torque on: nothing jumps. Profile velocity / acceleration come from the
trajectory limits (``set_profile``).

Safety: a servo that does not answer, a Hardware Error Status bit (overload, overheating, input
voltage, ...), a position outside the URDF limits (plus ``limit_margin``), or no good read for
``comm_timeout`` latch a fault (``fault`` says why): the arm holds where it is (goals = present
positions; a servo in shutdown has its torque off already) and commands are ignored. Only
``rearm()``, called for a new goal, clears it, and only once the cause is gone. A lost port is
reopened every ``reconnect_interval``; after it comes back the arm holds, still faulted, until a new
goal.
"""

from __future__ import annotations

import math
import termios
import time
from dataclasses import dataclass

import numpy as np
import serial
from dynamixel_sdk import COMM_SUCCESS, GroupSyncRead, GroupSyncWrite, PacketHandler, PortHandler

from .arm_backend import ArmBackend
from .dynamixel_protocol import HW_BITS, ServoModel, le_bytes, to_signed

_IO_ERRORS = (OSError, serial.SerialException, termios.error)
READ_FIELDS = ("hardware_error_status", "present_current", "present_velocity", "present_position")


class QuietPortHandler(PortHandler):
    """ROBOTIS's ``PortHandler`` with a 2 ms serial read timeout instead of 0.

    The SDK polls the port while it waits for a status packet; with ``timeout=0`` that poll spins a
    core, and on a busy machine (the NUC runs the whole suite) it starved the servo side of the link
    into timeouts (7 % of the transactions against the fake bus at load 30; 0 % with this, at a
    twentieth of the CPU). The packet timeouts of the SDK are unchanged.
    """

    def setupPort(self, cflag_baud):  # noqa: N802 - the SDK's name
        ok = super().setupPort(cflag_baud)
        self.ser.timeout = 0.002
        return ok


class ServoFault(RuntimeError):
    """The servo bus cannot (or must not) move the arm; the message says why."""


@dataclass
class ServoJoint:
    """One joint's servo: ``q = direction * ticks / ticks_per_rad + zero_offset``."""

    name: str
    dxl_id: int
    direction: int = 1
    zero_offset: float = 0.0  # [rad]


def hardware_error_names(bits: int) -> list[str]:
    return [n for n, b in HW_BITS.items() if bits & b] or [f"0x{bits:02x}"]


class DynamixelArm(ArmBackend):
    """The arm on a Dynamixel bus (see the module docstring)."""

    def __init__(
        self,
        joints: list[ServoJoint],
        model: ServoModel,
        port: str,
        baud: int,
        lower,
        upper,
        max_velocity,
        max_acceleration: float = 1.0,
        comm_timeout: float = 0.5,
        limit_margin: float = 0.02,
        reconnect_interval: float = 0.5,
        clock=time.monotonic,
        port_factory=QuietPortHandler,
    ):
        if len({j.dxl_id for j in joints}) != len(joints):
            raise ValueError(f"servo ids must be distinct, got {[j.dxl_id for j in joints]}")
        self.joints = list(joints)
        self.joint_names = [j.name for j in joints]
        self.model = model
        self.port_name = port
        self.baud = int(baud)
        self.lower = np.asarray(lower, float)
        self.upper = np.asarray(upper, float)
        self.vmax = np.broadcast_to(np.asarray(max_velocity, float), (len(joints),)).copy()
        self.amax = float(max_acceleration)
        self.comm_timeout = float(comm_timeout)
        self.limit_margin = float(limit_margin)
        self.reconnect_interval = float(reconnect_interval)
        self.clock = clock
        self.port_factory = port_factory
        self.ph = PacketHandler(2.0)
        self.port = None
        self.connected = False
        self.fault: str | None = None
        n = len(joints)
        self.q = np.zeros(n)
        self.velocity = np.zeros(n)
        self.current = np.zeros(n)
        self.hardware_error = np.zeros(n, dtype=int)
        self._goal: np.ndarray | None = None
        self._last_good = -math.inf
        self._last_try = -math.inf
        self.reads = 0
        self.failed_reads = 0
        self.reconnects = 0
        self._dir = np.array([float(j.direction) for j in joints])
        self._off = np.array([float(j.zero_offset) for j in joints])

    # ---- conversions ---------------------------------------------------------------------------------------
    def to_ticks(self, q) -> list[int]:
        t = (np.asarray(q, float) - self._off) * self._dir * self.model.position_ticks_per_rad
        return [int(v) for v in np.rint(t)]

    def from_ticks(self, ticks) -> np.ndarray:
        return self._dir * np.asarray(ticks, float) / self.model.position_ticks_per_rad + self._off

    # ---- ArmBackend ----------------------------------------------------------------------------------------
    def read(self) -> np.ndarray:
        return self.q.copy()

    def command(self, positions) -> None:
        """New goal positions, sent at the next ``step``; ignored while faulted (the arm holds)."""
        if self.fault is None and self.connected:
            self._goal = np.clip(np.asarray(positions, float), self.lower, self.upper)

    def step(self, dt: float) -> None:
        """One bus cycle: goals out (sync write), state in (sync read), safety checks; reconnects."""
        now = self.clock()
        if not self.connected:
            if now - self._last_try >= self.reconnect_interval:
                self._last_try = now
                try:
                    self.connect()
                    self.reconnects += 1
                except ServoFault:
                    pass
            return
        try:
            if self._goal is not None and self.fault is None:
                self._sync_write("goal_position", self.to_ticks(self._goal))
            ok = self._sync_read()
        except _IO_ERRORS as exc:
            self._lose_port(f"port {self.port_name} lost: {exc}")
            return
        if ok:
            self._last_good = now
            self._check()
        elif now - self._last_good > self.comm_timeout:
            missing = self._missing()
            if missing is None:
                return  # the port itself failed (handled) during the diagnosis
            if missing and len(missing) < len(self.joints):
                self._trip("servo " + ", ".join(f"id {j.dxl_id} ({j.name})" for j in missing) + " not answering")
            else:
                self._trip(
                    f"communication lost: no valid status from the servos for "
                    f"{now - self._last_good:.2f} s (> comm_timeout {self.comm_timeout:.2f} s)"
                )

    # ---- connection ----------------------------------------------------------------------------------------
    def connect(self) -> None:
        """Open the port, ping every servo, read the present positions, hold them, torque on.

        Raises ServoFault (and stays disconnected) when the port cannot be opened or a servo is missing.
        """
        self.close()
        try:
            port = self.port_factory(self.port_name)
            if not port.openPort() or not port.setBaudRate(self.baud):
                raise ServoFault(f"cannot open {self.port_name} at {self.baud} baud")
        except _IO_ERRORS as exc:
            raise ServoFault(f"cannot open {self.port_name}: {exc}") from exc
        self.port = port
        try:
            missing = []
            for j in self.joints:
                number, res, _err = self.ph.ping(port, j.dxl_id)
                if res != COMM_SUCCESS:
                    missing.append(j)
                elif number != self.model.model_number:
                    self.close()
                    raise ServoFault(
                        f"servo id {j.dxl_id} ({j.name}) is model {number}, configured "
                        f"{self.model.name} ({self.model.model_number})"
                    )
            if missing:
                self.close()
                raise ServoFault(
                    "servo "
                    + ", ".join(f"id {j.dxl_id} ({j.name})" for j in missing)
                    + f" not answering on {self.port_name}"
                )
            if not self._sync_read():
                self.close()
                raise ServoFault(f"no valid sync read from the servos on {self.port_name}")
            # hold what is there, then torque on: nothing jumps
            self._goal = self.q.copy()
            self._sync_write("goal_position", self.to_ticks(self.q))
            self.set_profile(self.vmax, self.amax)
            self._torque_on()
        except _IO_ERRORS as exc:
            self.close()
            raise ServoFault(f"port {self.port_name} lost while connecting: {exc}") from exc
        self.connected = True
        self._last_good = self.clock()
        self._check()

    def close(self) -> None:
        if self.port is not None:
            try:
                self.port.closePort()
            except _IO_ERRORS + (AttributeError,):
                pass
        self.port = None
        self.connected = False

    def set_profile(self, velocity, acceleration: float) -> None:
        """Profile velocity [rad/s] (per joint or one value) and acceleration [rad/s^2] into the servos."""
        m = self.model
        v = np.broadcast_to(np.asarray(velocity, float), (len(self.joints),))
        vu = [max(1, min(m.max_velocity, int(math.ceil(x / m.velocity_unit)))) for x in v]
        au = max(1, int(math.ceil(float(acceleration) / m.acceleration_unit)))
        if self.port is None:
            return
        self._sync_write("profile_velocity", vu)
        self._sync_write("profile_acceleration", [au] * len(self.joints))

    # ---- faults --------------------------------------------------------------------------------------------
    def rearm(self) -> None:
        """Clear a latched fault for a new goal, if its cause is gone; else raise ServoFault with the cause.

        The present positions become the goals before any torque goes on again.
        """
        if not self.connected:
            raise ServoFault(self.fault or f"not connected to {self.port_name}")
        if self.fault is None:
            return
        try:
            if not self._sync_read():
                missing = self._missing()
                raise ServoFault(
                    "servo " + ", ".join(f"id {j.dxl_id} ({j.name})" for j in missing or []) + " not answering"
                    if missing
                    else f"no valid status on {self.port_name}"
                )
            bad = [(j, int(e)) for j, e in zip(self.joints, self.hardware_error) if e]
            if bad:
                raise ServoFault(
                    "; ".join(
                        f"servo id {j.dxl_id} ({j.name}) hardware error "
                        f"{'+'.join(hardware_error_names(e))} (reboot the servo)"
                        for j, e in bad
                    )
                )
            out = self._outside_limits()
            if out:
                raise ServoFault(out)
            self._goal = self.q.copy()
            self._sync_write("goal_position", self.to_ticks(self.q))
            self._torque_on()
        except _IO_ERRORS as exc:
            self._lose_port(f"port {self.port_name} lost: {exc}")
            raise ServoFault(self.fault) from exc
        self.fault = None
        self._last_good = self.clock()

    def _trip(self, reason: str) -> None:
        """Latch a fault and hold: the goals become the present positions (where the bus still works)."""
        if self.fault is None:
            self.fault = reason
        self._goal = None
        if self.connected:
            try:
                self._sync_write("goal_position", self.to_ticks(self.q))
            except _IO_ERRORS as exc:
                self._lose_port(f"port {self.port_name} lost: {exc}")

    def _lose_port(self, reason: str) -> None:
        # The servos keep their last goal (a point of the trajectory at most one cycle ahead): they stop there.
        if self.fault is None:
            self.fault = reason
        self._goal = None
        self.close()
        self._last_try = self.clock()

    def _check(self) -> None:
        bad = [(j, int(e)) for j, e in zip(self.joints, self.hardware_error) if e]
        if bad:
            self._trip(
                "; ".join(
                    f"servo id {j.dxl_id} ({j.name}) hardware error {'+'.join(hardware_error_names(e))}" for j, e in bad
                )
            )
            return
        out = self._outside_limits()
        if out:
            self._trip(out)

    def _outside_limits(self) -> str | None:
        lo, hi = self.lower - self.limit_margin, self.upper + self.limit_margin
        for k, j in enumerate(self.joints):
            if not (lo[k] <= self.q[k] <= hi[k]):
                return (
                    f"joint {j.name} (servo id {j.dxl_id}) at {self.q[k]:.4f} rad, outside its limits "
                    f"[{self.lower[k]:.4f}, {self.upper[k]:.4f}]"
                )
        return None

    def _missing(self):
        """The joints whose servo does not answer a ping (None if the port failed meanwhile)."""
        out = []
        try:
            for j in self.joints:
                _n, res, _e = self.ph.ping(self.port, j.dxl_id)
                if res != COMM_SUCCESS:
                    out.append(j)
        except _IO_ERRORS as exc:
            self._lose_port(f"port {self.port_name} lost: {exc}")
            return None
        return out

    # ---- bus transactions ----------------------------------------------------------------------------------
    def _torque_on(self) -> None:
        m = self.model
        for j in self.joints:
            res, err = self.ph.write1ByteTxRx(self.port, j.dxl_id, m.addr("torque_enable"), 1)
            if res != COMM_SUCCESS or (err & 0x7F):
                # a servo in shutdown refuses: its hardware error is read and reported by the next check
                self._sync_read()
                if not any(self.hardware_error):
                    raise ServoFault(
                        f"servo id {j.dxl_id} ({j.name}) refused torque on "
                        f"({self.ph.getTxRxResult(res)}, error 0x{err:02x})"
                    )
                return

    def _sync_write(self, name: str, values) -> None:
        m = self.model
        size = m.size(name)
        gw = GroupSyncWrite(self.port, self.ph, m.addr(name), size)
        for j, v in zip(self.joints, values):
            gw.addParam(j.dxl_id, list(le_bytes(int(v), size)))
        gw.txPacket()

    def _sync_read(self) -> bool:
        m = self.model
        start, length = m.span(READ_FIELDS)
        gr = GroupSyncRead(self.port, self.ph, start, length)
        for j in self.joints:
            gr.addParam(j.dxl_id)
        self.reads += 1
        if gr.txRxPacket() != COMM_SUCCESS:
            self.failed_reads += 1
            return False
        ticks, vel, cur, err = [], [], [], []
        for j in self.joints:

            def get(name, jid=j.dxl_id):
                size = m.size(name)
                return to_signed(gr.getData(jid, m.addr(name), size), size)

            ticks.append(get("present_position"))
            vel.append(get("present_velocity"))
            cur.append(get("present_current"))
            err.append(gr.getData(j.dxl_id, m.addr("hardware_error_status"), 1))
        self.q = self.from_ticks(ticks)
        self.velocity = self._dir * np.asarray(vel, float) * m.velocity_unit
        self.current = np.asarray(cur, float) * m.current_unit
        self.hardware_error = np.asarray(err, dtype=int)
        return True
