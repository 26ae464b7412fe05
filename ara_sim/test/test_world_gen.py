"""Generated benchmark worlds: valid world files, in the documented ranges, deterministic."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ara_sim.robot import SimRobot
from ara_sim.world import parse_world
from ara_sim.world_gen import KINDS, MAX_HEADING_DEG, MAX_OFFSET, WorldGenError, draw, generate, world_doc


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_every_kind_parses_and_starts_with_all_wheels_on_steel(kind):
    for seed in range(6):
        spec = draw(kind, seed)
        world = parse_world(world_doc(spec), spec.name)
        SimRobot(world)  # raises when a wheel contact is off the steel at the start
        assert abs(spec.offset) <= MAX_OFFSET and abs(spec.heading_deg) <= MAX_HEADING_DEG
        heading = world.T_world_start[:3, 0]
        assert math.degrees(math.atan2(heading[1], heading[0])) == pytest.approx(spec.heading_deg, abs=1e-3)
        assert world.expect == ("hold" if KINDS[kind] == "hold" else "cross")


def test_ranges_of_the_issue():
    specs = [draw(k, s) for k in KINDS for s in range(40)]
    walls = [s.distance for s in specs if s.kind == "wall"]
    assert 0.9 <= min(walls) and max(walls) <= 1.8 and max(walls) - min(walls) > 0.6
    downs = [-s.height for s in specs if s.kind == "step_down"]
    assert 0.03 <= min(downs) and max(downs) <= 0.07
    ups = [s.height for s in specs if s.kind == "step_up"]
    assert 0.03 <= min(ups) and max(ups) <= 0.06
    assert all(s.height == pytest.approx(-0.20) for s in specs if s.kind == "deep_step")
    offs = np.array([s.offset for s in specs])
    assert offs.min() < -0.05 and offs.max() > 0.05


def test_deterministic_and_cycling():
    a, b = generate(10, seed=3), generate(10, seed=3)
    assert a == b and [s.kind for s in a[:5]] == list(KINDS)
    assert generate(10, seed=4) != a
    with pytest.raises(WorldGenError):
        draw("cliff", 0)
    with pytest.raises(WorldGenError):
        generate(0)
