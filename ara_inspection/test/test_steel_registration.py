import numpy as np
import pytest

from ara_inspection.steel_registration import (
    CameraModel,
    RegistrationError,
    RegistrationParams,
    pixels_on_plane,
    register_frame,
)

CAM = CameraModel(160, 120, 140.0, 140.0, 79.5, 59.5)


def plane_cloud(n, d, cam=CAM):
    """Organized cloud of the plane n.p + d = 0 seen by ``cam`` (NaN where the ray misses it)."""
    v, u = np.mgrid[0 : cam.height, 0 : cam.width]
    pts = pixels_on_plane(np.stack([u.ravel(), v.ravel()], axis=1), np.asarray(n, float), d, cam)
    return pts.reshape(cam.height, cam.width, 3).astype(np.float32)


def tilted(deg):
    a = np.radians(deg)
    return np.array([0.0, -np.sin(a), -np.cos(a)])  # normal towards the camera


def test_background_hole_and_objects_off_the_plane_are_not_steel():
    rng = np.random.default_rng(1)
    xyz = plane_cloud(tilted(35), 0.7)
    xyz += rng.normal(0, 0.001, xyz.shape).astype(np.float32)  # depth noise
    xyz[:20] = np.nan  # sky / the void beyond the slab's edge
    v, u = np.mgrid[0:120, 0:160]
    hole = (u - 110) ** 2 + (v - 80) ** 2 < 12**2  # a cut-out: no return through it
    xyz[hole] = np.nan
    box = (u > 20) & (u < 50) & (v > 60) & (v < 90)  # a bolt head / tool 5 cm proud of the plate
    xyz[box] *= 0.93
    drops = (rng.random((120, 160)) < 0.01) & ~hole & ~box
    drops[:22] = False
    xyz[drops] = np.nan  # random single-pixel dropouts inside the steel
    f = register_frame(xyz, RegistrationParams(min_plane_fraction=0.05))
    assert len(f.planes) == 1
    assert abs(abs(f.planes[0].normal @ tilted(35)) - 1) < 1e-3
    assert not f.steel[:20].any()
    assert not f.steel[hole].any()
    assert not f.steel[box].any()
    assert f.steel[drops].mean() > 0.95  # dropouts are given to the surrounding plane
    rest = ~hole & ~box
    rest[:20] = False
    assert f.steel[rest].mean() > 0.99


def test_two_parallel_surfaces_a_few_cm_apart_are_two_planes():
    # A deck and a flange 5 cm below it, seen obliquely: an oblique plane through both can hold
    # more points in the tolerance band than either; each surface must still be its own plane.
    upper = plane_cloud(tilted(40), 0.60)
    lower = plane_cloud(tilted(40), 0.65)
    xyz = upper.copy()
    xyz[60:] = lower[60:]
    xyz += np.random.default_rng(2).normal(0, 0.0008, xyz.shape).astype(np.float32)
    f = register_frame(xyz, RegistrationParams())
    assert len(f.planes) == 2
    ds = sorted(p.d for p in f.planes)
    assert ds == pytest.approx([0.60, 0.65], abs=0.004)
    for p in f.planes:
        assert abs(p.normal @ tilted(40)) > np.cos(np.radians(1.0))
    assert (f.labels[10:58] == f.labels[10, 80]).mean() > 0.98  # (rows above 10 lie beyond max_depth)
    assert (f.labels[62:] == f.labels[110, 80]).mean() > 0.98
    assert f.labels[10, 80] != f.labels[110, 80]


def test_far_pixels_are_not_inspected():
    xyz = plane_cloud(tilted(60), 0.5)  # steep: the top of the image is far away
    f = register_frame(xyz, RegistrationParams(max_depth=1.2))
    z = xyz[..., 2]
    assert not f.steel[np.nan_to_num(z, nan=9) > 1.2].any()
    assert f.steel[z < 1.1].all()


def test_frames_that_cannot_be_registered_are_refused():
    with pytest.raises(RegistrationError, match="depth within"):
        register_frame(np.full((120, 160, 3), np.nan, np.float32), RegistrationParams())
    with pytest.raises(RegistrationError, match="organized"):
        register_frame(np.zeros((100, 3), np.float32), RegistrationParams())
    with pytest.raises(RegistrationError, match="not registered"):
        register_frame(plane_cloud(tilted(30), 0.7), RegistrationParams(), image_shape=(240, 320))
    # scattered points on no plane: nothing large enough
    rng = np.random.default_rng(0)
    junk = rng.uniform([-0.5, -0.5, 0.4], [0.5, 0.5, 1.1], (120, 160, 3)).astype(np.float32)
    with pytest.raises(RegistrationError, match="no plane"):
        register_frame(junk, RegistrationParams())


@pytest.mark.parametrize(
    "kw",
    [dict(tolerance=0.0), dict(max_depth=0.01), dict(fit_tolerance=0.05), dict(max_planes=0), dict(core_fraction=1.5)],
)
def test_bad_params_are_refused(kw):
    with pytest.raises(RegistrationError):
        RegistrationParams(**kw).validate()
