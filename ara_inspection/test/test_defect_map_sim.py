"""The shipped model's defect map on simulated worlds, scored against the painted rust (issue goals:
>= 90 % of the patches >= 3 cm in view detected, area error <= 20 %, centroid error <= 3 cm,
<= 1 false defect per m2 of inspected steel, none off the steel, no rust on the background)."""

import numpy as np
import pytest
import torch
from ara_sim.world import load_world, resolve_world

from ara_inspection.inspector import CorrosionInspector
from ara_inspection.sim_survey import drive_poses, survey


@pytest.fixture(scope="module")
def inspector():
    torch.set_num_threads(1)
    return CorrosionInspector()


# The drive each world's mission makes on its start surface (two_slabs: to the wall; step_down:
# to the step, where it holds).
@pytest.mark.parametrize("world,stop", [("two_slabs", 0.8), ("step_down", 0.5)])
def test_map_meets_the_goals_against_the_painted_rust(world, stop, inspector):
    w = load_world(resolve_world(world))
    r = survey(w, drive_poses(w, 0.0, stop, 0.1), inspector=inspector, seed=3)
    s = r.score
    detail = "\n".join(
        f"{p.name}: counts {p.counts} detected {p.detected} area {p.area_cm2:.1f}/{p.area_true_cm2:.1f}"
        f" err {p.area_error:.3f} centroid {p.centroid_error_cm:.2f} cm"
        for p in s.patches
    )
    assert r.refused == 0
    assert r.background_rust_px == 0
    assert sum(p.counts for p in s.patches) >= 4, detail
    assert s.detected_fraction >= 0.9, detail
    assert s.max_area_error <= 0.20, detail
    assert s.max_centroid_error_cm <= 3.0, detail
    assert s.false_per_m2 <= 1.0, (s.false_defects, detail)
    assert not s.off_steel
    assert s.meets()
    # one patch seen in many frames is one defect
    assert all(len(p.defects) == 1 for p in s.patches if p.counts)
    assert max(d.views for d in r.dmap.defects.values()) >= 4
    assert np.isfinite([d["mean_probability"] for d in r.dmap.summary()]).all()
