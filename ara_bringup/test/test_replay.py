"""Replay timing (a fake clock: no sleeps), remaps, loop and re-stamping."""

from __future__ import annotations

import pytest

from ara_bringup.bag import BagMessage, header_stamp_ns, typestore
from ara_bringup.replay import ReplayError, map_topic, parse_remaps, play


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def monotonic(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        assert dt > 0
        self.t += dt

    def now_ns(self) -> int:
        return int(self.t * 1e9)


def _msgs():
    ts = typestore()
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    RM = ts.types["ara_msgs/msg/RobotMode"]
    V = ts.types["geometry_msgs/msg/Vector3"]
    out = []
    for i in range(4):
        t = 5 * 10**9 + i * 500_000_000  # every 0.5 s
        m = RM(
            header=Header(stamp=Time(sec=1, nanosec=0), frame_id=""),
            state=1,
            previous_state=0,
            state_name="MOBILE",
            event="e",
            reason="r",
        )
        out.append(BagMessage("/robot_mode", "ara_msgs/msg/RobotMode", t, bytes(ts.serialize_cdr(m, m.__msgtype__))))
    v = V(x=1.0, y=2.0, z=3.0)
    out.append(
        BagMessage(
            "/v",
            "geometry_msgs/msg/Vector3",
            5 * 10**9 + 2 * 10**9,
            bytes(ts.serialize_cdr(v, "geometry_msgs/msg/Vector3")),
        )
    )
    return out


@pytest.mark.parametrize("rate", [1.0, 2.0, 0.5])
def test_messages_go_out_on_the_recorded_schedule_scaled_by_rate(rate):
    clock = FakeClock()
    sent = []
    msgs = _msgs()
    stats = play(
        lambda: iter(msgs),
        lambda t, m, d: sent.append((clock.t, t, d)),
        rate=rate,
        now_ns=clock.now_ns,
        monotonic=clock.monotonic,
        sleep=clock.sleep,
    )
    assert stats.published == 5 and stats.per_topic == {"/robot_mode": 4, "/v": 1}
    times = [s[0] - 100.0 for s in sent]
    assert times == pytest.approx([0.0, 0.5 / rate, 1.0 / rate, 1.5 / rate, 2.0 / rate], abs=1e-6)


def test_restamp_sets_header_stamps_to_publish_time_and_leaves_headerless_types():
    clock = FakeClock()
    sent = []
    msgs = _msgs()
    play(
        lambda: iter(msgs),
        lambda t, m, d: sent.append((clock.t, m, d)),
        now_ns=clock.now_ns,
        monotonic=clock.monotonic,
        sleep=clock.sleep,
    )
    for t, _m, d in sent[:4]:
        assert header_stamp_ns(d) == pytest.approx(t * 1e9, abs=1e3)
    assert sent[4][2] == msgs[4].data  # Vector3 has no header: untouched
    sent.clear()
    play(
        lambda: iter(msgs),
        lambda t, m, d: sent.append(d),
        restamp_headers=False,
        now_ns=clock.now_ns,
        monotonic=clock.monotonic,
        sleep=clock.sleep,
    )
    assert sent == [m.data for m in msgs]


def test_loop_replays_until_stopped():
    clock = FakeClock()
    count = []
    msgs = _msgs()
    stats = play(
        lambda: iter(msgs),
        lambda t, m, d: count.append(1),
        loop=True,
        now_ns=clock.now_ns,
        monotonic=clock.monotonic,
        sleep=clock.sleep,
        should_stop=lambda: len(count) >= 12,
    )
    assert stats.loops == 2 and stats.published == 12


def test_progress_is_reported():
    clock = FakeClock()
    lines = []
    msgs = _msgs()
    play(
        lambda: iter(msgs),
        lambda t, m, d: None,
        now_ns=clock.now_ns,
        monotonic=clock.monotonic,
        sleep=clock.sleep,
        progress=lambda s, t: lines.append((s.published, t)),
        progress_period_s=0.9,
    )
    assert lines and lines[-1][1] == pytest.approx(2.0)


def test_remaps():
    r = parse_remaps(["/camera/depth_registered/points:=points", "odom:=/ara1/odom"])
    assert map_topic("/camera/depth_registered/points", r) == "points"
    assert map_topic("/odom", r) == "/ara1/odom"  # matched without the leading '/'
    assert map_topic("/image", r) == "/image"
    for bad in ["points", ":=x", "x:="]:
        with pytest.raises(ReplayError):
            parse_remaps([bad])


def test_bad_rate_is_refused():
    with pytest.raises(ReplayError):
        play(lambda: iter([]), lambda t, m, d: None, rate=0.0)
    with pytest.raises(ReplayError):
        play(lambda: iter([]), lambda t, m, d: None, rate=float("nan"))
