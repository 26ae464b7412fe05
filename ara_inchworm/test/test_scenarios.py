"""The benchmark's scenario draw: reachable targets, and a function of the seed alone."""

import random
import time

import numpy as np
import pytest

from ara_inchworm.robot_model import default_model
from ara_inchworm.scenarios import KINDS, CountingClock, draw_ik, random_scenario


@pytest.fixture(scope="module")
def model():
    return default_model()


def _draw(model, seed, n):
    rng = random.Random(seed)
    ik = draw_ik(model)
    return [random_scenario(model, rng, kind=KINDS[i % len(KINDS)], ik=ik) for i in range(n)]


def test_the_same_seed_draws_the_same_scenarios_whatever_the_load(model):
    a = _draw(model, 11, 5)
    # the second draw runs with the CPU busy in this process's other thread: with wall-clock IK
    # budgets fewer restarts fit and the random stream (and the set) changed
    stop = time.monotonic() + 60

    def burn():
        while time.monotonic() < stop and not done:
            sum(i * i for i in range(1000))

    import threading

    done = False
    t = threading.Thread(target=burn, daemon=True)
    t.start()
    try:
        b = _draw(model, 11, 5)
    finally:
        done = True
        t.join()
    assert [s.kind for s in a] == [s.kind for s in b]
    for sa, sb in zip(a, b):
        np.testing.assert_array_equal(sa.scene.target_foot_pose, sb.scene.target_foot_pose)
        assert [o.name for o in sa.scene.obstacles] == [o.name for o in sb.scene.obstacles]


def test_another_seed_draws_other_targets(model):
    a = _draw(model, 11, 3)
    b = _draw(model, 12, 3)
    assert any(not np.allclose(x.scene.target_foot_pose, y.scene.target_foot_pose) for x, y in zip(a, b))


def test_counting_clock_advances_per_reading_not_with_time():
    c = CountingClock(step=0.5)
    assert c() == 0.5
    time.sleep(0.01)
    assert c() == 1.0


def test_near_contact_starts_are_free_exactly_inside_the_padding_and_seeded(model):
    from ara_inchworm.collision import CollisionChecker
    from ara_inchworm.scenarios import START_KINDS, START_WINDOWS, near_contact_start

    sc = _draw(model, 5, 1)[0].scene
    exact, padded = CollisionChecker(model, sc), CollisionChecker(model, sc, padding=0.005)
    for kind in START_KINDS:
        q = near_contact_start(model, sc, random.Random(4), kind)
        assert q is not None
        np.testing.assert_array_equal(q, near_contact_start(model, sc, random.Random(4), kind))
        d, pair = exact.nearest(q)
        lo, hi = START_WINDOWS[kind]
        assert exact.is_valid(q) and not padded.is_valid(q) and lo <= d <= hi
        if kind == "folded":
            assert set(pair) == {"base_link", "end_effector"}
        else:
            assert pair[0] in ("end_effector", "link_06") and pair[1] != "base_link"
