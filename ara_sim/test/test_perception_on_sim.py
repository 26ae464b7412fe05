"""The sim's frames through ara_perception's surface assessment (the consumer of `points`):
the step_down world must read as the paper's height check (a plane 7 cm below: inch-worm)."""

from pathlib import Path

import numpy as np
import pytest

from ara_sim.camera import VirtualRgbdCamera
from ara_sim.geometry import make_transform
from ara_sim.sim_world_params import SimWorldParams
from ara_sim.world import load_world, resolve_world

assessment = pytest.importorskip("ara_perception.assessment", reason="ara_perception is not installed")
params = pytest.importorskip("ara_perception.params", reason="ara_perception is not installed")

PERCEPTION_CONFIG = Path(__file__).resolve().parents[2] / "ara_perception" / "config" / "surface_assessor.yaml"


def perception_params():
    p = SimWorldParams()
    base = params.load_yaml(PERCEPTION_CONFIG) if PERCEPTION_CONFIG.is_file() else None
    # The sim's camera mount, as ara_bringup/config/sim gives it to perception.
    # reach.method none: these tests read the geometry; the arm's reach on step_down is the reach
    # model's (ara_inchworm/test/test_reach.py) and the demo's (tests/test_demo_hold.py)
    return params.from_dict(
        {
            "camera_to_base.translation": list(p.camera_to_base__translation),
            "camera_to_base.rotation": list(p.camera_to_base__rotation),
            "reach.method": "none",
        },
        base,
    )


def test_step_down_reads_as_a_plane_7cm_below_with_room_for_a_foot():
    world = load_world(resolve_world("step_down"))
    cam = VirtualRgbdCamera(world)
    T_world_cam = make_transform(np.eye(3), [0.55, 0.0, 0.0]) @ world.T_world_start @ SimWorldParams().T_base_cam()
    frame = cam.render(T_world_cam, np.random.default_rng(0))
    a = assessment.assess(frame.xyz.reshape(-1, 3), perception_params())
    assert a.mode == assessment.INCHWORM, a.reason
    assert a.plane_available and a.area_available and not a.height_available
    # The foot goes on the lower slab (z = -0.07 in base_link), beyond the step at x = 0.90 - 0.55.
    assert a.foot_position[2] == pytest.approx(-0.07, abs=0.01)
    assert a.foot_position[0] > 0.35
