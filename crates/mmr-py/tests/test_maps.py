"""Non-convex obstacles and occupancy grids through mmr.Scenario: from a file, from numpy
polygons and from a numpy grid; the errors name the obstacle or the argument."""

import mmr
import numpy as np
import pytest
from conftest import SCENARIOS

L_SHAPE = np.array([[2.5, 2.6], [5.6, 2.6], [5.6, 3.4], [3.3, 3.4], [3.3, 5.8], [2.5, 5.8]])


def polygon_area(v: np.ndarray) -> float:
    x, y = np.asarray(v)[:, 0], np.asarray(v)[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def test_file_split_and_hull() -> None:
    s = mmr.Scenario.from_file(SCENARIOS / "l_shape.yaml")
    pieces = s.static_obstacles
    assert len(pieces) == 2
    assert all(p["source"] == {"kind": "listed", "index": 0} and p["group"] == 0 for p in pieces)
    # the union of the pieces is the L: same area (the pieces do not overlap)
    assert sum(polygon_area(np.array(p["vertices"])) for p in pieces) == pytest.approx(polygon_area(L_SHAPE), abs=1e-9)
    assert s.hull_added_area_m2 == 0.0
    hull = s.with_world(non_convex="hull")
    assert len(hull.static_obstacles) == 1
    assert hull.hull_added_area_m2 == pytest.approx(2.76, abs=1e-9)
    assert hull.to_dict()["world"]["non_convex"] == "hull"


def test_numpy_polygons() -> None:
    base = mmr.Scenario.from_file(SCENARIOS / "l_shape.yaml")
    u = np.array([[2.4, 3.0], [5.6, 3.0], [5.6, 5.4], [4.9, 5.4], [4.9, 3.7], [3.1, 3.7], [3.1, 5.4], [2.4, 5.4]])
    s = base.with_world(obstacles=[u[::-1]])
    assert len(s.obstacles) == 1 and s.obstacles[0].shape == (8, 2)
    assert len(s.static_obstacles) == 3
    regions = mmr.decompose(s)
    assert len(regions.regions) > 0


def test_numpy_grid_plans() -> None:
    # an 8 m x 8 m room at 5 cm with a wall across y = 4 and a 2.5 m doorway, an unknown
    # block in a corner (occupied by default)
    grid = np.zeros((160, 160), dtype=np.int8)
    grid[78:82, :] = 100
    grid[78:82, 60:110] = 0
    grid[140:160, 0:20] = -1
    base = mmr.Scenario.from_file(SCENARIOS / "l_shape.yaml")
    s = base.with_world(obstacles=[], grid=grid, resolution_m=0.05, origin=[0.0, 0.0, 0.0])
    sources = {p["source"]["kind"] for p in s.static_obstacles}
    assert sources == {"map"}
    # both wall pieces and the unknown block are obstacles, each its own group
    assert len({p["group"] for p in s.static_obstacles}) == 3
    outline = s.to_dict()["world"]["map_outline"]
    assert outline["source"] == "<array>" and len(outline["components"]) == 3
    free = s.with_world(map_unknown="free", grid=grid)
    assert len({p["group"] for p in free.static_obstacles}) == 2
    sim = mmr.run(s)
    assert sim.outcome == "reached_goal"


def test_errors() -> None:
    base = mmr.Scenario.from_file(SCENARIOS / "l_shape.yaml")
    bowtie = np.array([[3.0, 3.0], [5.0, 5.0], [5.0, 3.0], [3.0, 5.0]])
    with pytest.raises(mmr.ScenarioError) as e:
        base.with_world(obstacles=[bowtie])
    assert e.value.field == "world.obstacles[0]" and "edge 0 crosses edge 2" in str(e.value)
    with pytest.raises(mmr.InputError, match="non_convex"):
        base.with_world(non_convex="convexify")
    with pytest.raises(mmr.InputError, match="grid"):
        base.with_world(grid=np.zeros(10))
    with pytest.raises(mmr.InputError, match="resolution"):
        base.with_world(grid=np.zeros((10, 10)), resolution_m=-1.0)
    with pytest.raises(mmr.ScenarioError, match="map"):
        # the start inside an occupied grid
        base.with_world(obstacles=[], grid=np.full((160, 160), 100))
