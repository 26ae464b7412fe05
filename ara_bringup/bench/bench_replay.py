"""Benchmark: ara-replay's per-message work on the shipped sample bag (35 clouds, ~29k points each).

- re-stamping: patching the 8 header.stamp bytes in the CDR buffer (what ara-replay does) vs the
  baseline of deserialising the PointCloud2, setting the stamp and serialising it again;
- reading: read_messages over the bag vs the baseline of reading the .mcap file's bytes.
Printed: milliseconds per message, ratios, and the cloud rate each could sustain.
"""

from __future__ import annotations

import time
from pathlib import Path

from ara_bringup.bag import read_messages, restamp, typestore

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "sample_bag"


def best(fn, reps=5) -> float:
    t = 1e9
    for _ in range(reps):
        s = time.perf_counter()
        fn()
        t = min(t, time.perf_counter() - s)
    return t


def main() -> None:
    msgs = list(read_messages(SAMPLE))
    n = len(msgs)
    size = sum(len(m.data) for m in msgs)
    ts = typestore()

    def patch():
        for m in msgs:
            restamp(m.data, 1_800_000_000_000_000_000)

    def roundtrip():
        for m in msgs:
            c = ts.deserialize_cdr(m.data, m.msgtype)
            c.header.stamp.sec = 1_800_000_000
            ts.serialize_cdr(c, m.msgtype)

    def read_bag():
        for _ in read_messages(SAMPLE):
            pass

    mcap = next(SAMPLE.glob("*.mcap"))

    def read_raw():
        mcap.read_bytes()

    t_patch, t_round = best(patch), best(roundtrip)
    t_bag, t_raw = best(read_bag), best(read_raw)
    print(f"sample bag: {n} clouds, {size / n / 1e3:.0f} kB each, best of 5")
    print(f"{'re-stamp':34s} {'ms/msg':>8s} {'ratio':>8s} {'max clouds/s':>13s}")
    print(f"{'baseline: deserialise+serialise':34s} {t_round / n * 1e3:8.3f} {1.0:8.2f} {n / t_round:13.0f}")
    print(f"{'byte patch (ara-replay)':34s} {t_patch / n * 1e3:8.3f} {t_patch / t_round:8.3f} {n / t_patch:13.0f}")
    print(f"{'read':34s} {'ms/msg':>8s} {'ratio':>8s} {'MB/s':>13s}")
    print(f"{'baseline: read the .mcap bytes':34s} {t_raw / n * 1e3:8.3f} {1.0:8.2f} {size / t_raw / 1e6:13.0f}")
    print(f"{'read_messages (rosbags)':34s} {t_bag / n * 1e3:8.3f} {t_bag / t_raw:8.2f} {size / t_bag / 1e6:13.0f}")


if __name__ == "__main__":
    main()
