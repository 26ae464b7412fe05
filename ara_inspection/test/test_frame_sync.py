import math

import pytest

from ara_inspection.frame_sync import ApproximateTimeSync, FrameSyncError


def test_pairs_nearest_within_slop_in_either_order():
    s = ApproximateTimeSync(slop_s=0.02)
    assert s.add("a", 1.000, "img1") is None
    assert s.add("b", 1.012, "d1") == (1.000, "img1", "d1")
    # depth first this time
    assert s.add("b", 1.200, "d2") is None
    assert s.add("a", 1.205, "img2") == (1.205, "img2", "d2")
    assert s.counts.pairs == 2 and s.counts.unmatched == {"a": 0, "b": 0}


def test_images_without_depth_are_counted_not_paired():
    s = ApproximateTimeSync(slop_s=0.01, queue_size=3)
    for i in range(10):
        assert s.add("a", i * 0.2, f"img{i}") is None
    assert s.pending("a") == 3
    assert s.counts.unmatched["a"] == 7
    # a depth far from every image: no pair
    assert s.add("b", 5.0, "d") is None
    assert s.counts.pairs == 0


def test_the_nearest_partner_wins_and_older_ones_are_dropped():
    s = ApproximateTimeSync(slop_s=0.05)
    s.add("b", 0.96, "d_old")
    s.add("b", 0.99, "d_near")
    s.add("b", 1.04, "d_late")
    assert s.add("a", 1.0, "img") == (1.0, "img", "d_near")
    assert s.counts.unmatched["b"] == 1  # d_old can no longer be paired
    assert s.pending("b") == 1  # d_late waits for the next image


def test_out_of_order_items_are_kept_sorted():
    s = ApproximateTimeSync(slop_s=0.001)
    s.add("a", 2.0, "img2")
    s.add("a", 1.0, "img1")
    assert s.add("b", 1.0, "d1") == (1.0, "img1", "d1")
    assert s.pending("a") == 1


@pytest.mark.parametrize("kw", [dict(slop_s=-1.0), dict(slop_s=math.nan), dict(queue_size=0)])
def test_bad_settings_are_refused(kw):
    with pytest.raises(FrameSyncError):
        ApproximateTimeSync(**kw)


def test_bad_stream_or_stamp_is_refused():
    s = ApproximateTimeSync()
    with pytest.raises(FrameSyncError, match="stream"):
        s.add("c", 1.0, None)
    with pytest.raises(FrameSyncError, match="non-finite"):
        s.add("a", math.inf, None)
