"""mmr.FormationModel: construction, configurations, limits, geometry, shape checks."""

import math

import mmr
import numpy as np
import numpy.typing as npt
import pytest


def joints_mid(model: mmr.FormationModel) -> npt.NDArray[np.float64]:
    """Arm joints in the middle of every robot's admissible box, shape (n, 3)."""
    mid: npt.NDArray[np.float64] = model.admissible_boxes.mean(axis=2)
    return mid


def test_model_attributes(model: mmr.FormationModel, case1: mmr.Scenario) -> None:
    n = case1.n_robots
    assert model.n_robots == n
    assert model.admissible_boxes.shape == (n, 3, 2)
    assert np.all(model.admissible_boxes[:, :, 0] <= model.admissible_boxes[:, :, 1])
    limits = model.joint_limits
    assert limits.shape == (3, 2)
    # The admissible box lies inside the physical limits.
    assert np.all(model.admissible_boxes[:, :, 0] >= limits[None, :, 0] - 1e-12)
    assert np.all(model.admissible_boxes[:, :, 1] <= limits[None, :, 1] + 1e-12)
    assert model.input_bounds.shape == (6, 2)
    np.testing.assert_allclose(model.input_bounds[0], [-0.3, 0.3])
    assert model.footprint.shape == (4, 2)
    assert model.object_polygon.shape[1] == 2
    assert model.r_base == pytest.approx(math.hypot(0.15, 0.12))
    assert model.r_v == pytest.approx(model.r_base)
    assert model.r_obj == pytest.approx(0.35)
    assert model.r_arm >= 0.0 and 0.5 <= model.arm_shift <= 1.0
    assert model.team == case1.team
    assert "FormationModel(" in repr(model)


def test_from_object_pose_satisfies_the_grasps(model: mmr.FormationModel, case1: mmr.Scenario) -> None:
    n = model.n_robots
    pose, states = model.from_object_pose(case1.start, joints_mid(model))
    assert pose.shape == (3,) and states.shape == (n, 6)
    assert pose.dtype == np.float64 and states.dtype == np.float64
    np.testing.assert_array_equal(pose, case1.start)
    np.testing.assert_allclose(states[:, 3:], joints_mid(model))
    assert model.grasp_residual(pose, states) < 1e-12
    model.check_grasp(pose, states, 1e-9)
    model.check_joint_limits(pose, states)
    model.check_inputs(np.zeros((n, 6)))


def test_geometry(model: mmr.FormationModel, case1: mmr.Scenario) -> None:
    n = model.n_robots
    pose, states = model.from_object_pose(case1.start, joints_mid(model))
    ee = model.ee_positions(pose, states)
    assert ee.shape == (n, 2)
    # The EEs sit at the grasp points of the object, rotated by psi and shifted by p.
    grasps = np.array([g["point"] for g in model.team["object"]["grasps"]])
    c, s = math.cos(pose[2]), math.sin(pose[2])
    np.testing.assert_allclose(ee, pose[:2] + grasps @ np.array([[c, s], [-s, c]]), atol=1e-12)
    feet = model.base_footprints(pose, states)
    assert feet.shape == (n, 4, 2)
    segments = model.arm_segments(pose, states)
    assert segments.shape == (n, 2, 2)
    np.testing.assert_allclose(segments[:, 0], states[:, :2])
    np.testing.assert_allclose(segments[:, 1], ee, atol=1e-12)
    centres, r_base = model.base_circles(pose, states)
    assert centres.shape == (n, 2) and r_base == model.r_base
    np.testing.assert_allclose(centres, states[:, :2])
    arm_centres, r_arm = model.arm_circles(pose, states)
    assert arm_centres.shape == (n, 2) and r_arm == model.r_arm
    centre, r_obj = model.object_circle(pose)
    assert centre.shape == (2,) and r_obj == model.r_obj
    np.testing.assert_allclose(centre, pose[:2])
    world = model.object_polygon_world(pose)
    np.testing.assert_allclose(world, model.object_polygon + pose[:2], atol=1e-12)  # psi = 0


def test_inputs_are_checked(model: mmr.FormationModel) -> None:
    u = np.zeros((model.n_robots, 6))
    u[1, 0] = 1.0  # vx beyond 0.3 m/s
    with pytest.raises(mmr.FormationError) as info:
        model.check_inputs(u)
    assert (info.value.kind, info.value.robot, info.value.field) == ("joint_limit_violated", 1, "u.vx")
    model.check_inputs(u, tolerance=1.0)


def test_strided_arrays_are_read_in_logical_order(model: mmr.FormationModel, case1: mmr.Scenario) -> None:
    pose, states = model.from_object_pose(case1.start, joints_mid(model))
    fortran = np.asfortranarray(states)
    assert not fortran.flags.c_contiguous
    wide = np.zeros((model.n_robots, 12))
    wide[:, ::2] = states  # a strided view
    for variant in (fortran, wide[:, ::2], states[::-1][::-1]):
        np.testing.assert_array_equal(model.ee_positions(pose, variant), model.ee_positions(pose, states))
    pose_view = np.concatenate([pose, [0.0]])[:3]
    assert model.grasp_residual(pose_view, fortran) < 1e-12


def test_lists_and_integer_arrays_are_accepted(model: mmr.FormationModel) -> None:
    joints = joints_mid(model).tolist()
    pose, states = model.from_object_pose([1, 2, 0], joints)
    assert pose.dtype == np.float64
    pose2, states2 = model.from_object_pose(np.array([1, 2, 0]), np.asarray(joints, dtype=np.float32))
    np.testing.assert_allclose(states2, states, atol=1e-6)


@pytest.mark.parametrize(
    ("pose", "joints", "argument", "shape"),
    [
        ([0.0, 0.0], None, "pose", r"\(3,\)"),
        ([[0.0, 0.0, 0.0]], None, "pose", r"\(3,\)"),
        ([0.0, 0.0, 0.0], np.zeros((4, 3)), "joints", r"\(5, 3\)"),
        ([0.0, 0.0, 0.0], np.zeros((5, 2)), "joints", r"\(5, 3\)"),
        ([0.0, 0.0, 0.0], np.zeros(15), "joints", r"\(5, 3\)"),
        ("abc", None, "pose", r"\(3,\)"),
    ],
)
def test_shapes_are_checked(model: mmr.FormationModel, pose: object, joints: object, argument: str, shape: str) -> None:
    if joints is None:
        joints = joints_mid(model)
    with pytest.raises(ValueError, match=rf"argument `{argument}`: expected a float64 array of shape {shape}"):
        model.from_object_pose(pose, joints)  # type: ignore[arg-type]


def test_states_shape_is_checked(model: mmr.FormationModel) -> None:
    with pytest.raises(
        ValueError, match=r"argument `states`: expected a float64 array of shape \(5, 6\), got shape \(5, 5\)"
    ):
        model.grasp_residual(np.zeros(3), np.zeros((5, 5)))
    with pytest.raises(ValueError, match=r"argument `controls`: .* shape \(5, 6\)"):
        model.check_inputs(np.zeros((6, 5)))


def test_two_robot_team() -> None:
    from conftest import SCENARIOS

    scenario = mmr.Scenario.from_file(SCENARIOS / "hardware_2mmr.yaml")
    model = mmr.FormationModel(scenario)
    assert model.n_robots == scenario.n_robots == 2
    pose, states = model.from_object_pose(scenario.start, model.admissible_boxes.mean(axis=2))
    assert states.shape == (2, 6)
    assert model.grasp_residual(pose, states) < 1e-12
