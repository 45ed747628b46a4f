"""mmr.Scenario and mmr.DynamicObstacle: attributes, shapes, round trips."""

from pathlib import Path

import mmr
import numpy as np
import pytest
from conftest import SCENARIOS


def test_case1_fields(case1: mmr.Scenario) -> None:
    assert case1.name == "case1"
    np.testing.assert_array_equal(case1.bounds, [0.0, 0.0, 8.0, 8.0])
    assert case1.bounds.dtype == np.float64 and case1.bounds.shape == (4,)
    assert len(case1.obstacles) == 7
    assert all(o.shape == (4, 2) and o.dtype == np.float64 for o in case1.obstacles)
    np.testing.assert_array_equal(case1.obstacles[0], [[0.0, 2.9], [2.25, 2.9], [2.25, 3.1], [0.0, 3.1]])
    np.testing.assert_array_equal(case1.start, [1.2, 1.2, 0.0])
    np.testing.assert_array_equal(case1.goal, [6.8, 6.8, 0.0])
    assert case1.start.shape == (3,) and case1.goal.shape == (3,)
    assert case1.goal_tolerance_m == 0.1
    assert case1.n_robots == 5
    assert case1.d_safe_m == 0.05
    assert case1.d_safe_dyn_m == 0.1
    assert case1.operating_speed_mps == 0.15
    assert case1.random_seed == 7


def test_dynamic_obstacles(case1: mmr.Scenario) -> None:
    (d,) = case1.dynamic_obstacles
    assert isinstance(d, mmr.DynamicObstacle)
    np.testing.assert_array_equal(d.position, [2.45, 2.65])
    np.testing.assert_array_equal(d.velocity, [0.045, 0.090])
    assert d.position.shape == (2,) and d.velocity.shape == (2,)
    assert d.radius == 0.25
    assert d == case1.dynamic_obstacles[0]
    np.testing.assert_allclose(d.position_at(2.0), d.position + 2.0 * d.velocity)
    np.testing.assert_array_equal(d.velocity_at(2.0), d.velocity)


def test_to_dict_is_the_resolved_scenario(case1: mmr.Scenario) -> None:
    d = case1.to_dict()
    assert d["name"] == "case1"
    assert d["world"]["bounds"] == [0.0, 0.0, 8.0, 8.0]
    assert d["planner"]["d_safe_m"] == 0.05  # a default, filled in
    assert len(d["team"]["object"]["grasps"]) == case1.n_robots
    assert d["team"] == case1.team
    assert d["regions"] == case1.region_settings
    assert set(d) == {"name", "world", "task", "dynamic_obstacles", "team", "regions", "planner", "nmpc", "random_seed"}


def test_yaml_round_trip(case1: mmr.Scenario) -> None:
    again = mmr.Scenario.from_yaml(case1.to_yaml())
    assert again == case1
    assert again.to_dict() == case1.to_dict()


def test_from_file_equals_from_yaml(case1: mmr.Scenario, case1_path: Path) -> None:
    assert mmr.Scenario.from_yaml(case1_path.read_text(), str(case1_path)) == case1
    assert mmr.Scenario.from_file(str(case1_path)) == case1  # str or PathLike


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_scenario_loads(path: Path) -> None:
    s = mmr.Scenario.from_file(path)
    assert s.n_robots >= 1
    assert "Scenario(" in repr(s)


def test_scenario_is_immutable(case1: mmr.Scenario) -> None:
    with pytest.raises(AttributeError):
        case1.name = "other"  # type: ignore[misc]
    case1.bounds[0] = 99.0  # a copy: the scenario is unchanged
    assert case1.bounds[0] == 0.0
