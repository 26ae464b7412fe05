"""The host end of the serial link: open, handshake, acknowledge, heartbeat, reconnect.

Plain Python (pyserial + threads), no rclpy. :class:`ArduinoLink` owns the port: a reader thread
decodes frames, hands telemetry to a callback, matches acknowledgements to the commands waiting
for them, and sends a heartbeat when nothing else was sent. When the port vanishes (unplugged,
the fake's pty closed) or telemetry stops, it closes the port and retries with exponential
backoff, reporting every transition through ``on_state``.

Link-level liveness (why, see the package README, "Reconnecting"): the link is declared lost,
closed and reopened (resolving ``port`` again, so a symlink that now names another pty is
followed) when

* the port hangs up (read/write EIO, or readable with no data: the pty master closed),
* ``port`` no longer names the device that was opened (checked every ``identity_check_s``): the
  link was removed, or replaced by a new device while the old one still answered (an orphaned
  simulator, a restart faster than the hang-up), or a stale link had been followed to a reused
  pty number of somebody else's device,
* no valid frame arrived for ``liveness_periods`` telemetry periods (as announced by the
  firmware's HELLO reply): a wedged device that keeps its port open.

The port is opened exclusively (``flock``): a bridge is the one owner of its device, and a second
opener (another bridge following a stale link) is refused instead of stealing half the bytes.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import serial

from . import protocol as p


class LinkError(RuntimeError):
    """Base of the link's errors."""


class LinkDown(LinkError):
    """The link is not connected (or dropped while waiting)."""


class AckTimeout(LinkError):
    """No acknowledgement arrived in time."""


class CommandRefused(LinkError):
    """The firmware acknowledged with a non-OK status."""

    def __init__(self, ack: p.Ack) -> None:
        super().__init__(f"firmware refused {ack.msg_type:#04x}: {ack.reason} (detail {ack.detail})")
        self.ack = ack


@dataclass
class LinkConfig:
    port: str
    baud: int = p.BAUD
    backoff_min_s: float = 0.1
    backoff_max_s: float = 2.0
    heartbeat_period_s: float = 0.1
    hello_timeout_s: float = 0.5
    # Liveness: no valid frame for this many telemetry periods (16 ms, from the HELLO reply)
    # while connected -> lost. 125 periods = 2 s. A real board never pauses that long; a fake or
    # simulator starved on this loaded machine did pause ~1 s (the old fixed 1.0 s limit dropped
    # the link mid-command in the node test). A vanished or replaced device is caught at once by
    # the hang-up and the identity check, so this rule only has to catch a wedged one.
    liveness_periods: float = 125.0
    stale_timeout_s: float = 0.0  # > 0: a fixed silence limit [s] instead of the rule above
    identity_check_s: float = 0.1  # how often ``port`` is re-resolved while connected
    exclusive: bool = True  # flock the port: one owner per device


@dataclass
class LinkStats:
    connects: int = 0
    disconnects: int = 0
    telemetry: int = 0
    telemetry_seq_gaps: int = 0
    acks: int = 0
    last_error: str = ""
    last_loss: str = ""  # why the link was last lost ('' = never)
    last_outage_s: float = 0.0  # how long the last loss lasted (until the next connect)
    device: str = ""  # the device the port resolved to at the last connect


class ArduinoLink:
    """Serial link to the ARA firmware (or the fake / simavr on a pty)."""

    def __init__(
        self,
        cfg: LinkConfig,
        on_telemetry: Callable[[p.Telemetry], None] | None = None,
        on_state: Callable[[bool, str], None] | None = None,
    ) -> None:
        self.cfg = cfg
        self.on_telemetry = on_telemetry
        self.on_state = on_state
        self.stats = LinkStats()
        self._seq = p.SeqCounter()
        self._ser: serial.Serial | None = None
        self._tx_lock = threading.Lock()
        self._cv = threading.Condition()
        self._acks: dict[int, p.Ack] = {}
        self._params: dict[int, float] = {}
        self._hello: p.HelloReply | None = None
        self._connected = False
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_tx = 0.0
        self._last_rx_tel = 0.0
        self._last_rx = 0.0  # last valid frame of any type (the liveness rule)
        self._last_identity = 0.0
        self._dev_id: tuple[str, int] | None = None
        self._down_since: float | None = None
        self._session = 0  # one per open attempt: tags the frames of one device
        self._last_tel_seq: int | None = None
        self.decoder = p.FrameDecoder()

    # ---- lifecycle ---------------------------------------------------------------------
    def start(self) -> ArduinoLink:
        self._thread = threading.Thread(target=self._run, name="arduino-link", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=3.0)
        self._close("stopped")

    @property
    def connected(self) -> bool:
        return self._connected

    @property
    def hello(self) -> p.HelloReply | None:
        return self._hello

    @property
    def session(self) -> int:
        """Counts the opens: frames of the same session come from the same open device."""
        return self._session

    def silence_limit_s(self) -> float:
        """Seconds without a valid frame after which a connected link is declared lost."""
        if self.cfg.stale_timeout_s > 0:
            return self.cfg.stale_timeout_s
        period_ms = (
            self._hello.telemetry_period_ms
            if self._hello and self._hello.telemetry_period_ms
            else p.TELEMETRY_PERIOD_MS
        )
        return self.cfg.liveness_periods * period_ms / 1000.0

    def wait_connected(self, timeout: float) -> bool:
        """Block until connected (handshake done) or ``timeout``; returns the state."""
        end = time.monotonic() + timeout
        with self._cv:
            while not self._connected:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cv.wait(left)
        return True

    # ---- commands ------------------------------------------------------------------------
    def send(self, msg_type: int, payload: bytes = b"") -> int:
        """Send one frame; returns its sequence number. Raises :class:`LinkDown`."""
        with self._tx_lock:
            ser = self._ser
            if ser is None or not self._connected and msg_type != p.MSG_HELLO:
                raise LinkDown("link down: serial link not connected")
            seq = self._seq.next()
            with self._cv:
                self._acks.pop(seq, None)
            try:
                ser.write(p.encode_frame(seq, msg_type, payload))
            except (serial.SerialException, OSError) as exc:
                raise LinkDown(f"write failed: {exc}") from exc
            self._last_tx = time.monotonic()
            return seq

    def command(self, msg_type: int, payload: bytes = b"", timeout: float = 0.5) -> p.Ack:
        """Send a command and wait for its ACK; raises :class:`CommandRefused` on a non-OK one."""
        seq = self.send(msg_type, payload)
        end = time.monotonic() + timeout
        with self._cv:
            while True:
                ack = self._acks.pop(seq, None)
                if ack is not None and ack.msg_type == msg_type:
                    break
                if not self._connected:
                    raise LinkDown("link down while waiting for the acknowledgement")
                left = end - time.monotonic()
                if left <= 0:
                    raise AckTimeout(f"no acknowledgement of {msg_type:#04x} seq {seq} in {timeout} s")
                self._cv.wait(left)
        if not ack.ok:
            raise CommandRefused(ack)
        return ack

    def get_param(self, pid: int, timeout: float = 0.5) -> float:
        """Read a firmware parameter (PARAM_GET -> PARAM_VALUE)."""
        with self._cv:
            self._params.pop(pid, None)
        self.send(p.MSG_PARAM_GET, p.encode_param_get(pid))
        end = time.monotonic() + timeout
        with self._cv:
            while pid not in self._params:
                left = end - time.monotonic()
                if left <= 0:
                    raise AckTimeout(f"no value for parameter {pid}")
                self._cv.wait(left)
            return self._params.pop(pid)

    def set_param(self, pid: int, value: float, timeout: float = 0.5) -> None:
        self.command(p.MSG_PARAM_SET, p.encode_param_set(pid, value), timeout)

    # ---- the reader thread ------------------------------------------------------------------
    def _set_connected(self, up: bool, why: str) -> None:
        with self._cv:
            changed = up != self._connected
            self._connected = up
            self._cv.notify_all()
        if changed:
            now = time.monotonic()
            if up:
                self.stats.connects += 1
                if self._down_since is not None:
                    self.stats.last_outage_s = now - self._down_since
            else:
                self.stats.disconnects += 1
                self.stats.last_error = why
                self.stats.last_loss = why
                self._down_since = now
            if self.on_state is not None:
                self.on_state(up, why)

    def _close(self, why: str) -> None:
        ser, self._ser = self._ser, None
        if ser is not None:
            try:
                ser.close()
            except (serial.SerialException, OSError):
                pass
        self._set_connected(False, why)

    def _identity(self) -> tuple[str, int]:
        """What ``port`` names now: (resolved path, device number); raises LinkDown if nothing."""
        port = self.cfg.port
        try:
            st = os.stat(port)  # follows the symlink: resolved afresh every time
        except OSError as exc:
            raise LinkDown(f"port {port} vanished ({exc.strerror})") from exc
        return os.path.realpath(port), st.st_rdev

    def _open(self) -> None:
        port = self.cfg.port
        if not os.path.exists(port):
            raise LinkDown(f"port {port} does not exist")
        self._dev_id = None
        self._session += 1
        try:
            ser = serial.Serial(port, self.cfg.baud, timeout=0.02, write_timeout=0.5, exclusive=self.cfg.exclusive)
        except serial.SerialException as exc:
            if "exclusively lock" in str(exc):
                raise LinkDown(f"port {port} is held by another process (exclusive lock)") from exc
            raise
        self._ser = ser
        # The device actually opened (the link may be replaced between resolving and opening:
        # the identity check after the handshake catches that).
        self._dev_id = (os.path.realpath(port), os.fstat(ser.fd).st_rdev)
        ser.reset_input_buffer()
        self.decoder = p.FrameDecoder()
        self._hello = None
        end = time.monotonic() + self.cfg.hello_timeout_s
        self.send(p.MSG_HELLO, p.encode_hello())
        while self._hello is None:
            if time.monotonic() > end:
                raise LinkDown(f"no handshake reply on {port} in {self.cfg.hello_timeout_s} s")
            self._read_once(ser)
        if self._hello.version != p.PROTO_VERSION:
            raise LinkDown(f"firmware protocol version {self._hello.version}, host {p.PROTO_VERSION}")
        self._check_identity()
        now = time.monotonic()
        self._last_rx_tel = self._last_rx = self._last_identity = now
        self.stats.device = self._dev_id[0]
        dev = self._dev_id[0]
        self._set_connected(True, f"connected to {port}" + (f" ({dev})" if dev != port else ""))

    def _check_identity(self) -> None:
        ident = self._identity()
        if self._dev_id is not None and ident[1] != self._dev_id[1]:
            raise LinkDown(
                f"port {self.cfg.port} now names another device ({self._dev_id[0]} -> "
                f"{ident[0]}): the link was replaced"
            )

    def _run(self) -> None:
        backoff = self.cfg.backoff_min_s
        while not self._stop.is_set():
            try:
                self._open()
                backoff = self.cfg.backoff_min_s
                self._serve()
            except (LinkError, serial.SerialException, OSError) as exc:
                self.stats.last_error = str(exc)
                self._close(str(exc))
                if self._stop.wait(backoff):
                    break
                backoff = min(backoff * 2.0, self.cfg.backoff_max_s)

    def _serve(self) -> None:
        ser = self._ser
        while not self._stop.is_set():
            assert ser is not None
            self._read_once(ser)
            now = time.monotonic()
            limit = self.silence_limit_s()
            if now - self._last_rx > limit:
                raise LinkDown(f"no valid frame for {now - self._last_rx:.2f} s (limit {limit:.2f} s)")
            if now - self._last_identity >= self.cfg.identity_check_s:
                self._last_identity = now
                self._check_identity()
            if now - self._last_tx >= self.cfg.heartbeat_period_s:
                self.send(p.MSG_HEARTBEAT)

    def _read_once(self, ser: serial.Serial) -> None:
        try:
            data = ser.read(max(1, ser.in_waiting))
        except (serial.SerialException, OSError) as exc:
            # EIO, or "readiness to read but returned no data": the other end hung up (the pty
            # master closed: the fake or simulator exited, the USB cable came out).
            raise LinkDown(f"port {self.cfg.port} hung up ({exc})") from exc
        if not data:
            return
        for fr in self.decoder.feed(data):
            self._dispatch(fr)

    def _dispatch(self, fr: p.Frame) -> None:
        self._last_rx = time.monotonic()
        try:
            if fr.type == p.MSG_TELEMETRY:
                tel = p.decode_telemetry(fr.payload)
                if self._last_tel_seq is not None and fr.seq != (self._last_tel_seq + 1) & 0xFF:
                    self.stats.telemetry_seq_gaps += 1
                self._last_tel_seq = fr.seq
                self._last_rx_tel = time.monotonic()
                self.stats.telemetry += 1
                if self.on_telemetry is not None:
                    self.on_telemetry(tel)
            elif fr.type == p.MSG_ACK:
                ack = p.decode_ack(fr.payload)
                self.stats.acks += 1
                with self._cv:
                    self._acks[ack.seq] = ack
                    # Fire-and-forget commands (wheels) are never collected: keep the table small.
                    while len(self._acks) > 64:
                        self._acks.pop(next(iter(self._acks)))
                    self._cv.notify_all()
            elif fr.type == p.MSG_HELLO_REPLY:
                self._hello = p.decode_hello_reply(fr.payload)
            elif fr.type == p.MSG_PARAM_VALUE:
                pid, value = p.decode_param(fr.payload)
                with self._cv:
                    self._params[pid] = value
                    self._cv.notify_all()
        except p.ProtocolError as exc:
            # A frame with a valid CRC but a malformed payload: count it, do not act on it.
            self.stats.last_error = f"malformed frame {fr.type:#04x}: {exc}"
        # The firmware's tx seq is shared by all frame types: re-anchor on every frame.
        if fr.type != p.MSG_TELEMETRY:
            self._last_tel_seq = fr.seq
