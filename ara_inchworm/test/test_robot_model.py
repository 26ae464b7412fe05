"""The URDF model: parsing, forward kinematics, Jacobian, the symmetric base swap."""

import math

import numpy as np
import pytest

from ara_inchworm import robot_model as rm
from ara_inchworm.fast_kinematics import FastChain
from ara_inchworm.scene import foot_on_surface_pose

M = rm.default_model()
NAMES = [
    "base_link__link_01",
    "link_01__link_02",
    "link_02__link_03",
    "link_03__link_04",
    "link_04__link_05",
    "link_05__link_06",
]


def test_joint_table_matches_the_lab_xacro():
    assert M.joint_names == NAMES
    np.testing.assert_allclose(M.lower, [-1.4584, -2.8, -1.1858407346, -0.620354, -2.8, -1.05])
    np.testing.assert_allclose(M.upper, [0.6416, 2.8, 0.2641592654, 0.849646, 2.8, 1.05])
    np.testing.assert_allclose(M.velocity, 0.5)
    offsets = [np.linalg.norm(j.origin[:3, 3]) for j in M.joints]
    np.testing.assert_allclose(offsets, [0.163, 0.089, 0.085, 0.15212, 0.085, 0.089, 0.163])
    axes = ["".join("xyz"[i] for i in range(3) if abs(j.axis[i]) > 0.5) for j in M.active]
    assert axes == ["y", "z", "y", "y", "z", "y"]
    # The fixed pitch offsets live in the origins, not in the joint positions.
    np.testing.assert_allclose(rm._origin_pitches(M), [0.4084, 0, -0.314593, -0.879646, 0, 0], atol=1e-9)


def test_zero_configuration_is_bent_towards_minus_x():
    t = M.fk(np.zeros(6))
    np.testing.assert_allclose(t[:3, 3], [-0.155, 0.0, 0.712], atol=2e-3)
    tilt = math.degrees(math.acos(t[2, 2]))
    assert tilt == pytest.approx(45.0, abs=0.5)


def test_flat_foot_orientation_convention():
    q = rm.matrix_to_quat(foot_on_surface_pose([0, 0, 0], [0, 0, 1])[:3, :3])
    np.testing.assert_allclose(np.abs(q), [0, 1, 0, 0], atol=1e-12)


def test_fast_chain_equals_numpy_chain_and_jacobian_equals_finite_differences():
    fast = FastChain(M)
    rng = np.random.default_rng(3)
    for q in M.random_joints(rng, 20):
        t, jac = M.fk_jacobian(q)
        r9, p, jf = fast.fk_jacobian(q.tolist())
        np.testing.assert_allclose(np.array(r9).reshape(3, 3), t[:3, :3], atol=1e-12)
        np.testing.assert_allclose(p, t[:3, 3], atol=1e-12)
        np.testing.assert_allclose(np.array(jf).T, jac, atol=1e-12)
        h = 1e-6
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            t2 = M.fk(q + dq)
            np.testing.assert_allclose((t2[:3, 3] - t[:3, 3]) / h, jac[:3, i], atol=1e-5)
            w = (t2[:3, :3] - t[:3, :3]) / h @ t[:3, :3].T  # skew(omega)
            np.testing.assert_allclose([w[2, 1], w[0, 2], w[1, 0]], jac[3:, i], atol=1e-5)


def test_rank_five_when_j2_and_j5_are_zero():
    rng = np.random.default_rng(4)
    for q in M.random_joints(rng, 10):
        q[1] = q[4] = 0.0
        _, jac = M.fk_jacobian(q)
        assert np.linalg.matrix_rank(jac, tol=1e-9) == 5


def test_swap_base_describes_the_same_physical_pose():
    rng = np.random.default_rng(5)
    for q in M.random_joints(rng, 50):
        q2 = rm.swap_base(M, q)
        expected = rm.SOLE_FLIP @ np.linalg.inv(M.fk(q)) @ rm.SOLE_FLIP
        np.testing.assert_allclose(M.fk(q2), expected, atol=1e-12)
        np.testing.assert_allclose(rm.swap_base(M, q2), q, atol=1e-12)
        # The limits map onto each other within 0.025 rad (the lab's limits are nearly symmetric).
        assert np.all(q2 >= M.lower - 0.025) and np.all(q2 <= M.upper + 0.025)


def test_check_joints_rejects_bad_vectors():
    with pytest.raises(rm.JointLimitError, match="6 joint"):
        M.check_joints([0, 0, 0])
    with pytest.raises(rm.JointLimitError, match="not finite"):
        M.check_joints([0, float("nan"), 0, 0, 0, 0])
    with pytest.raises(rm.JointLimitError, match="link_05__link_06"):
        M.check_joints([0, 0, 0, 0, 0, 1.2])


def test_bad_urdf_raises_typed_error(tmp_path):
    with pytest.raises(rm.UrdfError):
        rm.ArmModel.from_urdf(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link name='base_link'/></robot>")
    with pytest.raises(rm.UrdfError, match="no joint chain"):
        rm.ArmModel.from_urdf(bad)
    bad.write_text("<robot><link")
    with pytest.raises(rm.UrdfError):
        rm.ArmModel.from_urdf(bad)


def test_collision_geometry_covers_the_envelope():
    for name in M.link_names:
        assert M.geometry[name], f"{name} has no collision shape"
    feet = [g for n in ("base_link", "end_effector") for g in M.geometry[n] if g.kind == "box"]
    for g in feet:
        assert g.dims == pytest.approx((0.19, 0.21, 0.112))
    tubes = [g for gs in M.geometry.values() for g in gs if g.kind == "cylinder"]
    assert tubes and all(0.025 <= g.dims[0] <= 0.03 for g in tubes)


def test_the_base_swapped_model_keeps_every_mapped_joint_within_the_physical_limits():
    model = rm.default_model()
    front = rm.base_swapped_model(model)
    rng = np.random.default_rng(5)
    q = rng.uniform(front.lower, front.upper, size=(3000, 6))
    phys = np.array([rm.swap_base(model, x) for x in q])
    assert np.all(phys >= model.lower - 1e-9) and np.all(phys <= model.upper + 1e-9)
    # the bounds themselves map onto the physical bounds, and the kinematics are the chain's own
    np.testing.assert_allclose(rm.swap_base(model, front.lower), model.lower, atol=1e-12)
    np.testing.assert_allclose(model.fk(q[0]), front.fk(q[0]))
    # the URDF's own limits are not symmetric: planning with them for the other base could leave
    # the physical limits (J4 up to 0.8496 rad maps to J3 = 0.2846 > 0.2642)
    q_urdf = rng.uniform(model.lower, model.upper, size=(3000, 6))
    phys_urdf = np.array([rm.swap_base(model, x) for x in q_urdf])
    assert np.any((phys_urdf < model.lower - 1e-6) | (phys_urdf > model.upper + 1e-6))
