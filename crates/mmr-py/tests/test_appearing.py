"""Static obstacles that appear during a run: the simulation of scenarios/pallet_drop.yaml
(the pallet avoided, checked here on the real shapes by a distance code of its own) and
`Nmpc.add_static_obstacle` (the regions decomposed anew around it, the plan around it)."""

from typing import Any

import mmr
import numpy as np
import numpy.typing as npt
import pytest
from conftest import SCENARIOS

Points = npt.NDArray[np.float64]
STATIC_TOLERANCE_M = 5e-3


def point_segment(p: Points, a: Points, b: Points) -> float:
    e = b - a
    t = float(np.clip(np.dot(p - a, e) / max(float(np.dot(e, e)), 1e-300), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * e)))


def crosses(a: Points, b: Points, c: Points, d: Points) -> bool:
    def orient(p: Points, q: Points, r: Points) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    return orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0


def inside(polygon: Points, p: Points) -> bool:
    sides = [
        (polygon[(k + 1) % len(polygon)][0] - polygon[k][0]) * (p[1] - polygon[k][1])
        - (polygon[(k + 1) % len(polygon)][1] - polygon[k][1]) * (p[0] - polygon[k][0])
        for k in range(len(polygon))
    ]
    return all(s > 0 for s in sides) or all(s < 0 for s in sides)


def edges(chain: Points, closed: bool) -> list[tuple[Points, Points]]:
    k = len(chain)
    return [(chain[i], chain[(i + 1) % k]) for i in range(k if closed else k - 1)]


def distance(shape: Points, closed: bool, polygon: Points) -> float:
    """Distance between a polygon (`closed`) or a polyline and a convex polygon; 0 where
    they meet."""
    if any(inside(polygon, p) for p in shape) or (closed and any(inside(shape, p) for p in polygon)):
        return 0.0
    best = np.inf
    for a, b in edges(shape, closed):
        for c, d in edges(polygon, True):
            if crosses(a, b, c, d):
                return 0.0
            best = min(
                best, point_segment(a, c, d), point_segment(b, c, d), point_segment(c, a, b), point_segment(d, a, b)
            )
    return float(best)


@pytest.fixture(scope="module")
def pallet_drop() -> mmr.Scenario:
    return mmr.Scenario.from_file(SCENARIOS / "pallet_drop.yaml")


def pallet_of(scenario: mmr.Scenario) -> tuple[float, Points]:
    entry: dict[str, Any] = scenario.to_dict()["world"]["appearing_obstacles"][0]
    return float(entry["t"]), np.asarray(entry["vertices"], dtype=np.float64)


def test_the_simulation_avoids_the_pallet_and_reaches_the_goal(pallet_drop: mmr.Scenario) -> None:
    t_appear, pallet = pallet_of(pallet_drop)
    sim = mmr.run(pallet_drop)
    assert sim.outcome == "reached_goal"
    assert [(r["t"], r["reason"], r["error"]) for r in sim.replans] == [(t_appear, "obstacle_appeared", None)]
    model = mmr.FormationModel(pallet_drop)
    closest = np.inf
    for t, pose, states in zip(sim.t, sim.poses, sim.states, strict=True):
        if t < t_appear:
            continue
        closest = min(closest, distance(model.object_polygon_world(pose), True, pallet))
        for footprint in model.base_footprints(pose, states):
            closest = min(closest, distance(footprint, True, pallet))
        for segment in model.arm_segments(pose, states):
            closest = min(closest, distance(segment, False, pallet))
    assert closest >= pallet_drop.d_safe_m - STATIC_TOLERANCE_M, closest


def test_nmpc_plans_around_an_added_obstacle(pallet_drop: mmr.Scenario) -> None:
    _, pallet = pallet_of(pallet_drop)
    regions = mmr.decompose(pallet_drop)
    plan = mmr.plan(pallet_drop, regions)
    nmpc = mmr.Nmpc(pallet_drop, regions, plan)
    start = plan.nodes[0]
    # the offline path runs through the pallet
    assert distance(plan.waypoints, False, pallet) == 0.0
    obstacles_before = len(nmpc.scenario.obstacles)

    with pytest.raises(mmr.InputError) as info:
        nmpc.add_static_obstacle(
            [[4.0, 2.0], [6.0, 2.0], [6.0, 2.5], [4.5, 2.5], [4.5, 4.0]], start.pose, start.states, 0.0
        )
    assert info.value.argument == "vertices"
    with pytest.raises(mmr.InputError):
        nmpc.add_static_obstacle([[9.5, 2.6], [10.5, 2.6], [10.5, 3.4]], start.pose, start.states, 0.0)
    assert nmpc.plan.path_length_m == plan.path_length_m and len(nmpc.regions) == len(regions)

    new_plan = nmpc.add_static_obstacle(pallet, start.pose, start.states, 0.0)
    assert nmpc.plan.path_length_m == new_plan.path_length_m > plan.path_length_m
    assert distance(new_plan.waypoints, False, pallet) > 0.0
    assert len(nmpc.scenario.obstacles) == obstacles_before + 1
    # no new region overlaps the pallet (its vertices drawn 1 mm in, and its centre)
    centre = pallet.mean(axis=0)
    probes = [centre, *(centre + (v - centre) * (1 - 1e-3 / np.linalg.norm(v - centre)) for v in pallet)]
    for region in nmpc.regions.regions:
        assert not any(region.contains(p) for p in probes)
        assert not any(inside(pallet, v) for v in region.vertices)
    horizon = nmpc.step(start.pose, start.states, None, 0.0)
    assert horizon.usable
