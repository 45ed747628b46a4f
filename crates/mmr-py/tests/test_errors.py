"""The exception hierarchy and the mapping of the core's errors, variant by variant."""

from pathlib import Path

import mmr
import numpy as np
import pytest

MINIMAL = """\
name: minimal
world:
  bounds: [0.0, 0.0, 4.0, 4.0]
  obstacles:
    - [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]]
task:
  start: [0.5, 0.5, 0.0]
  goal: [3.5, 3.5, 0.0]
"""


def test_minimal_scenario_is_valid() -> None:
    assert mmr.Scenario.from_yaml(MINIMAL).name == "minimal"


def test_hierarchy() -> None:
    for cls in (mmr.ScenarioError, mmr.RegionError, mmr.FormationError, mmr.PlanningError, mmr.SolverError):
        assert issubclass(cls, mmr.MmrError)
        assert cls.__module__ == "mmr"
        assert cls.__doc__
    assert issubclass(mmr.MmrError, Exception)
    # Attributes exist (as None) on the classes, so every instance has them.
    assert mmr.MmrError.kind is None
    assert (mmr.ScenarioError.field, mmr.ScenarioError.line, mmr.ScenarioError.column, mmr.ScenarioError.origin) == (
        None,
    ) * 4
    assert (mmr.RegionError.point, mmr.RegionError.status) == (None, None)
    assert (mmr.FormationError.field, mmr.FormationError.robot) == (None, None)
    assert (mmr.PlanningError.reason, mmr.PlanningError.certificate) == (None, None)


def test_unknown_field_is_a_parse_error_with_field_and_line() -> None:
    text = MINIMAL.replace("  goal: [3.5, 3.5, 0.0]\n", "  goal: [3.5, 3.5, 0.0]\n  speed: 3\n")
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.Scenario.from_yaml(text, "bad.yaml")
    e = info.value
    assert e.kind == "parse"
    assert e.field == "task.speed"
    assert e.line == 9
    assert e.column is not None and e.column >= 1
    assert e.origin == "bad.yaml"
    assert "bad.yaml:9:" in str(e) and "speed" in str(e)


def test_wrong_type_names_the_nested_field() -> None:
    text = MINIMAL.replace("[0.5, 0.5, 0.0]", "[0.5, oops, 0.0]")
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.Scenario.from_yaml(text)
    assert info.value.kind == "parse"
    assert info.value.field == "task.start[1]"
    assert info.value.line == 7
    assert info.value.origin == "<string>"


def test_start_inside_an_obstacle_is_located() -> None:
    text = MINIMAL.replace("start: [0.5, 0.5, 0.0]", "start: [1.5, 1.5, 0.0]")
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.Scenario.from_yaml(text, "inside.yaml")
    e = info.value
    assert e.kind == "not_in_free_space"
    assert e.field == "task.start"
    assert (e.line, e.column, e.origin) == (7, 3, "inside.yaml")


def test_self_intersecting_obstacle() -> None:
    # a simple non-convex obstacle is split into convex pieces
    text = MINIMAL.replace(
        "[[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]]",
        "[[1.0, 1.0], [2.0, 1.0], [1.2, 1.2], [2.0, 2.0], [1.0, 2.0]]",
    )
    assert len(mmr.Scenario.from_yaml(text).static_obstacles) == 2
    # one whose edges cross is refused, naming the obstacle and the edges
    text = MINIMAL.replace(
        "[[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]]", "[[1.0, 1.0], [2.0, 2.0], [2.0, 1.0], [1.0, 2.0]]"
    )
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.Scenario.from_yaml(text)
    assert info.value.kind == "obstacle"
    assert info.value.field == "world.obstacles[0]"
    assert info.value.line == 5
    assert "edge 0 crosses edge 2" in str(info.value)


def test_invalid_value() -> None:
    text = MINIMAL + "planner:\n  d_safe_m: -1.0\n"
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.Scenario.from_yaml(text)
    assert info.value.kind == "invalid_value"
    assert info.value.field is not None and info.value.field.startswith("planner.d_safe_m")
    assert info.value.line == 10


def test_bad_team_chains_the_formation_error() -> None:
    text = MINIMAL + "team:\n  robot:\n    q2: {lower: 0.3, upper: 0.1}\n"
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.Scenario.from_yaml(text)
    e = info.value
    assert e.kind == "team"
    assert e.field == "team"
    cause = e.__cause__
    assert isinstance(cause, mmr.FormationError)
    assert cause.kind == "invalid_limits"
    assert cause.field == "robot.q2"


def test_missing_file_is_an_io_error(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.Scenario.from_file(path)
    e = info.value
    assert e.kind == "io"
    assert e.origin == str(path)
    assert (e.field, e.line, e.column) == (None, None, None)


def test_errors_are_catchable_as_mmr_error() -> None:
    with pytest.raises(mmr.MmrError):
        mmr.Scenario.from_yaml("name: [")


def test_formation_errors_name_robot_and_joint(model: mmr.FormationModel, case1: mmr.Scenario) -> None:
    joints = model.admissible_boxes.mean(axis=2)
    pose, states = model.from_object_pose(case1.start, joints)
    states[2, 4] = model.joint_limits[1, 1] + 1.0  # q2 of robot 2 beyond its upper limit
    with pytest.raises(mmr.FormationError) as info:
        model.check_joint_limits(pose, states)
    assert (info.value.kind, info.value.robot, info.value.field) == ("joint_limit_violated", 2, "q2")
    with pytest.raises(mmr.FormationError) as grasp:
        model.check_grasp(pose, states, 1e-9)
    assert (grasp.value.kind, grasp.value.robot) == ("grasp_violated", 2)
    with pytest.raises(mmr.FormationError) as nan:
        model.from_object_pose([np.nan, 0.0, 0.0], joints)
    assert (nan.value.kind, nan.value.field) == ("non_finite", "pose[0]")
