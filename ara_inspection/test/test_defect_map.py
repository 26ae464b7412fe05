"""The defect map's geometry, fed the simulator's true rust masks (no network): exact areas and
centroids, one defect per patch over many views, growth, voting, merging, refusals."""

import numpy as np
import pytest
from ara_sim.camera import VirtualRgbdCamera
from ara_sim.geometry import extrinsic_transform
from ara_sim.world import load_world, resolve_world

from ara_inspection.defect_map import DefectMap, DefectMapError, DefectMapParams
from ara_inspection.defect_scoring import score_map
from ara_inspection.sim_survey import MISSION_CAMERA, drive_poses, on_steel_of, truth_patches
from ara_inspection.steel_registration import CameraModel, RegistrationParams, register_frame


@pytest.fixture(scope="module")
def two_slabs():
    w = load_world(resolve_world("two_slabs"))
    cam = VirtualRgbdCamera(w)
    k = cam.intrinsics
    return w, cam, CameraModel(k.width, k.height, k.fx, k.fy, k.cx, k.cy), extrinsic_transform(*MISSION_CAMERA)


def frames(setup, xs, seed=0):
    w, cam, model, T_bc = setup
    rng = np.random.default_rng(seed)
    for T in drive_poses(w, xs[0], xs[1], xs[2]):
        Tc = T @ T_bc
        f = cam.render(Tc, rng)
        yield f, register_frame(f.xyz, RegistrationParams(), image_shape=f.rgb.shape[:2]), Tc


def add(dmap, setup, f, reg, Tc, stamp, rust=None):
    rust = f.rust if rust is None else rust
    prob = rust.astype(np.float32)
    return dmap.add_frame(reg, f.xyz, rust & reg.steel, prob, setup[2], Tc, stamp)


def test_true_masks_give_one_defect_per_patch_with_exact_area_and_centroid(two_slabs):
    dmap = DefectMap()
    for i, (f, reg, Tc) in enumerate(frames(two_slabs, (0.0, 0.8, 0.2))):
        add(dmap, two_slabs, f, reg, Tc, float(i))
    s = score_map(dmap, truth_patches(two_slabs[0]), on_steel_of(two_slabs[0]))
    counted = [p for p in s.patches if p.counts]
    assert len(counted) == 4  # the floor's three and the wall's big one; the wall's circle is out of view
    assert s.detected_fraction == 1.0
    assert s.max_area_error < 0.03
    assert s.max_centroid_error_cm < 0.5
    assert not s.false_defects and not s.off_steel
    assert len(dmap.defects) == len([p for p in s.patches if p.detected])
    assert all(len(p.defects) == 1 for p in counted)  # one patch, one defect
    assert max(d.views for d in dmap.defects.values()) >= 3
    assert {sf.id for sf in dmap.surfaces} == {"surface_0", "surface_1"}
    floor, wall = dmap.surfaces
    assert floor.normal == pytest.approx([0, 0, 1], abs=0.01)
    assert wall.normal == pytest.approx([-1, 0, 0], abs=0.02)
    assert wall.v == pytest.approx([0, 0, 1], abs=0.03)  # walls unfold with v up


def near_circle(dmap, d):
    return np.linalg.norm(dmap.defect_centroid_map(d)[:2] - (0.35, 0.18)) < 0.06


def test_a_patch_cut_by_the_image_border_grows_with_later_views(two_slabs):
    w = two_slabs[0]
    dmap = DefectMap()
    areas = []
    # The floor's circle at x = 0.35 enters the view from the bottom as the robot drives back.
    for i, (f, reg, Tc) in enumerate(frames(two_slabs, (0.35, 0.0, -0.07))):
        add(dmap, two_slabs, f, reg, Tc, float(i))
        near = [d for d in dmap.defects.values() if near_circle(dmap, d)]
        areas.append(near[0].area_cm2 if near else 0.0)
    true = np.pi * 0.045**2 * 1e4
    assert areas[0] < 0.8 * true  # first seen cut by the border
    assert areas[-1] == pytest.approx(true, rel=0.05)
    ids = {d.id for d in dmap.defects.values() if near_circle(dmap, d)}
    assert len(ids) == 1
    assert w.surface("floor").rust[1].ring is not None


def test_one_false_view_is_outvoted(two_slabs):
    seq = list(frames(two_slabs, (0.2, 0.5, 0.1)))
    f1, reg1 = seq[1][0], seq[1][1]
    blob = np.zeros((480, 640), bool)
    for r0, c0 in [(r, c) for r in range(60, 400, 20) for c in range(40, 560, 20)]:
        # rust on clean steel (far from every patch) in one view only
        win = (slice(r0 - 30, r0 + 70), slice(c0 - 30, c0 + 90))
        if reg1.steel[win].all() and not f1.rust[win].any():
            blob[r0 : r0 + 40, c0 : c0 + 60] = True
            break
    assert blob.any()
    dmap = DefectMap()
    for i, (f, reg, Tc) in enumerate(seq):
        add(dmap, two_slabs, f, reg, Tc, float(i), rust=f.rust | blob if i == 1 else f.rust)
        if i == 1:
            s1 = score_map(dmap, truth_patches(two_slabs[0]), on_steel_of(two_slabs[0]))
            assert len(s1.false_defects) == 1  # seen once, called rust once: a defect for now
    s = score_map(dmap, truth_patches(two_slabs[0]), on_steel_of(two_slabs[0]))
    assert not s.false_defects  # the later views of clean steel outvote it
    assert s.detected_fraction == 1.0


def test_a_region_bridging_two_defects_joins_them_under_the_older_id(two_slabs):
    f, reg, Tc = next(frames(two_slabs, (0.6, 0.6, 0.1)))
    dmap = DefectMap(DefectMapParams(merge_distance=0.005))
    steel = reg.steel
    a = np.zeros_like(steel)
    a[300:330, 200:260] = True
    b = np.zeros_like(steel)
    b[300:330, 300:360] = True
    bridge = np.zeros_like(steel)
    bridge[305:325, 250:310] = True
    assert not f.rust[290:340, 190:370].any()  # clean steel there
    ids = add(dmap, two_slabs, f, reg, Tc, 0.0, rust=a).new
    ids += add(dmap, two_slabs, f, reg, Tc, 1.0, rust=a | b).new
    assert len(ids) == 2
    # The bridge becomes rust once half the views of it call it rust (two of four).
    add(dmap, two_slabs, f, reg, Tc, 2.0, rust=a | b | bridge)
    assert len([d for d in dmap.defects.values() if d.id in ids]) == 2
    area_ab = sum(dmap.defects[i].area_cm2 for i in ids)
    add(dmap, two_slabs, f, reg, Tc, 3.0, rust=a | b | bridge)
    joined = [d for d in dmap.defects.values() if d.id in ids]
    assert [d.id for d in joined] == [ids[0]]
    d = joined[0]
    assert d.area_cm2 > area_ab
    assert d.first_seen == 0.0 and d.last_seen == 3.0 and d.views == 4


def test_inconsistent_inputs_are_refused(two_slabs):
    f, reg, Tc = next(frames(two_slabs, (0.0, 0.0, 0.1)))
    dmap = DefectMap()
    with pytest.raises(DefectMapError, match="do not match"):
        dmap.add_frame(reg, f.xyz, f.rust[:-1], f.rust.astype(np.float32), two_slabs[2], Tc, 0.0)
    bad = Tc.copy()
    bad[0, 3] = np.nan
    with pytest.raises(DefectMapError, match="finite"):
        dmap.add_frame(reg, f.xyz, f.rust, f.rust.astype(np.float32), two_slabs[2], bad, 0.0)
    with pytest.raises(DefectMapError, match="merge_distance"):
        DefectMapParams(merge_distance=-1).validate()
    assert dmap.frames_used == 0
