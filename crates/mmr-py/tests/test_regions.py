"""mmr.decompose / FreeRegions: shapes, the CLI's regions.json, containment, the GIL."""

import threading
import time
from typing import Any

import mmr
import numpy as np
import pytest


def test_shapes_and_types(case1_regions: mmr.FreeRegions) -> None:
    assert len(case1_regions) == len(case1_regions.regions) > 0
    for r in case1_regions.regions:
        m = r.A.shape[0]
        assert r.A.shape == (m, 2) and r.b.shape == (m,) and m >= 3
        assert r.vertices.ndim == 2 and r.vertices.shape[1] == 2
        assert r.seed.shape == (2,)
        assert all(a.dtype == np.float64 for a in (r.A, r.b, r.vertices, r.seed))
        assert r.kind in ("targeted", "endpoint", "random", "corridor")
        np.testing.assert_allclose(np.linalg.norm(r.A, axis=1), 1.0, atol=1e-12)  # unit rows
        assert np.all(r.A @ r.seed <= r.b + 1e-9)
        assert np.all(r.vertices @ r.A.T <= r.b + 1e-9)
        assert r.area_m2 > 0 and r.iterations >= 1
        assert r.contains(r.seed, 1e-9) and r.clearance(r.seed) >= -1e-9
        assert r.ellipse.C.shape == (2, 2) and r.ellipse.d.shape == (2,)
        assert 0 < r.ellipse.area_m2 <= r.area_m2 + 1e-9
    assert 0.0 < case1_regions.coverage <= 1.0
    assert case1_regions.elapsed_s >= 0.0
    assert case1_regions.random_seeds_drawn >= 0


def test_targeted_seeds(case1_regions: mmr.FreeRegions) -> None:
    seeds = case1_regions.targeted_seeds
    assert [s.rank for s in seeds] == list(range(1, len(seeds) + 1))
    for s in seeds:
        assert s.point.shape == (2,)
        assert (s.region is None) != (s.skipped is None)
        i, j = s.edge.obstacles
        assert i < j
        assert s.edge.points.shape == (2, 2) and s.edge.length_m >= 0.0
        np.testing.assert_allclose(s.edge.midpoint(), s.point, atol=1e-12)
        if s.region is not None:
            assert case1_regions.regions[s.region].kind == "targeted"


def test_regions_equal_the_cli_json(case1_regions: mmr.FreeRegions, cli_regions_json: dict[str, Any]) -> None:
    expected = cli_regions_json["regions"]
    assert len(case1_regions.regions) == len(expected)
    for got, want in zip(case1_regions.regions, expected):
        np.testing.assert_allclose(got.A, np.asarray(want["A"]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.b, np.asarray(want["b"]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.vertices, np.asarray(want["vertices"]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.seed, np.asarray(want["seed"]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.ellipse.C, np.asarray(want["ellipse"]["shape"]), rtol=0, atol=1e-12)
        assert got.kind == want["kind"]
        assert got.area_m2 == pytest.approx(want["area_m2"], abs=1e-12)
    assert case1_regions.coverage == cli_regions_json["coverage"]
    assert len(case1_regions.targeted_seeds) == len(cli_regions_json["targeted_seeds"])
    assert (
        mmr.Scenario.from_yaml(__import__("json").dumps(cli_regions_json["scenario"])).to_dict()
        == cli_regions_json["scenario"]
    )


def test_to_dict_matches_the_cli_layout(case1_regions: mmr.FreeRegions, cli_regions_json: dict[str, Any]) -> None:
    d = case1_regions.to_dict()
    assert set(d) | {"format", "world_key", "scenario"} == set(cli_regions_json)
    assert cli_regions_json["format"] == "mmr-regions/1"
    assert [r["A"] for r in d["regions"]] == [r["A"] for r in cli_regions_json["regions"]]


def test_compute_equals_decompose(case1: mmr.Scenario, case1_regions: mmr.FreeRegions) -> None:
    again = mmr.FreeRegions.compute(case1)
    assert again.regions == case1_regions.regions
    assert again.targeted_seeds == case1_regions.targeted_seeds


def test_containing(case1: mmr.Scenario, case1_regions: mmr.FreeRegions) -> None:
    inside = case1_regions.containing(case1.start[:2])
    assert inside and all(case1_regions[i].contains(case1.start[:2]) for i in inside)
    assert case1_regions.containing([1.0, 3.0]) == []  # inside wall A
    assert case1_regions.containing((1.0, 3.0), tolerance=0.5) != []
    assert case1_regions[-1] == case1_regions.regions[-1]
    with pytest.raises(IndexError):
        case1_regions[len(case1_regions)]


@pytest.mark.parametrize("bad", [[1.0], [1.0, 2.0, 3.0], [[1.0, 2.0]], "xy"])
def test_point_shape_is_checked(case1_regions: mmr.FreeRegions, bad: object) -> None:
    with pytest.raises(ValueError, match=r"argument `point`: expected a float64 array of shape \(2,\)"):
        case1_regions.containing(bad)  # type: ignore[arg-type]


def test_decompose_releases_the_gil(case1_path: Any) -> None:
    # A slow decomposition (many coverage samples); the main thread must keep running
    # while it is in Rust: no gap in its progress close to the length of the call.
    text = (
        case1_path.read_text()
        + "regions:\n  coverage_target: 1.0\n  coverage_samples: 200000\n  max_random_seeds: 100\n"
    )
    scenario = mmr.Scenario.from_yaml(text)
    window: dict[str, float] = {}

    def work() -> None:
        window["start"] = time.perf_counter()
        mmr.decompose(scenario)
        window["end"] = time.perf_counter()

    worker = threading.Thread(target=work)
    stamps = []
    worker.start()
    while worker.is_alive():
        stamps.append(time.perf_counter())
    worker.join()
    duration = window["end"] - window["start"]
    assert duration > 0.02, f"decomposition too fast ({duration:.4f} s) to test the GIL"
    inside = [window["start"], *[s for s in stamps if window["start"] < s < window["end"]], window["end"]]
    largest_gap = max(b - a for a, b in zip(inside, inside[1:]))
    assert largest_gap < 0.5 * duration, f"main thread stalled {largest_gap:.4f} s of a {duration:.4f} s call"


def test_route(case1_regions: mmr.FreeRegions, cli_regions_json: dict[str, Any]) -> None:
    route = case1_regions.route
    assert route.grid_m > 0 and route.formation_radius_m > 0
    assert route.required_clearance_m == pytest.approx(route.formation_radius_m + np.sqrt(2) * route.grid_m)
    assert 0 < route.bottleneck_lower_m <= route.bottleneck_upper_m
    assert route.bottleneck_point.shape == (2,) and route.points.ndim == 2 and route.points.shape[1] == 2
    assert len(route) == len(route.points)
    # case 1's doors are narrower than the formation's disc: no disc route, the bottleneck
    # at door A (1.5 m wide, 0.75 m half width)
    assert len(route) == 0 and route.bottleneck_upper_m < route.formation_radius_m
    assert route.bottleneck_lower_m <= 0.75 <= route.bottleneck_upper_m + 1e-9
    expected = cli_regions_json["route"]
    assert set(expected) == {
        "grid_m",
        "coarse_grid_m",
        "formation_radius_m",
        "required_clearance_m",
        "bottleneck_upper_m",
        "bottleneck_lower_m",
        "bottleneck_point",
        "points",
    }
    assert case1_regions.to_dict()["route"] == expected
    for field in ("grid_m", "formation_radius_m", "required_clearance_m", "bottleneck_upper_m", "bottleneck_lower_m"):
        assert getattr(route, field) == expected[field]
    assert (
        route.bottleneck_point.tolist() == expected["bottleneck_point"] and route.points.tolist() == expected["points"]
    )
    assert (
        route
        == mmr.FreeRegions.compute(mmr.Scenario.from_yaml(__import__("json").dumps(cli_regions_json["scenario"]))).route
    )


def test_an_open_floor_has_a_disc_route() -> None:
    text = """\
name: open
world:
  bounds: [0.0, 0.0, 8.0, 8.0]
  obstacles:
    - [[3.5, 3.5], [4.5, 3.5], [4.5, 4.5], [3.5, 4.5]]
task:
  start: [1.2, 1.2, 0.0]
  goal: [6.8, 6.8, 0.0]
"""
    route = mmr.decompose(mmr.Scenario.from_yaml(text)).route
    assert len(route) >= 2 and route.bottleneck_lower_m >= route.required_clearance_m
    np.testing.assert_allclose(route.points[0], [1.2, 1.2], atol=route.grid_m)
    np.testing.assert_allclose(route.points[-1], [6.8, 6.8], atol=route.grid_m)
    # the open middle runs on the coarse grid: steps up to its diagonal, and each point
    # clear of the single obstacle by the disc radius plus the step to the next point
    assert route.coarse_grid_m is not None and route.coarse_grid_m > route.grid_m
    steps = np.linalg.norm(np.diff(route.points, axis=0), axis=1)
    assert np.max(steps) <= np.sqrt(2) * route.coarse_grid_m + 1e-9
    box = np.clip(route.points[:-1], 3.5, 4.5)
    to_box = np.linalg.norm(route.points[:-1] - box, axis=1)
    to_walls = np.min(np.hstack([route.points[:-1], 8.0 - route.points[:-1]]), axis=1)
    clearance = np.minimum(to_box, to_walls)
    needed = np.maximum(route.formation_radius_m + steps, route.required_clearance_m)
    assert np.all(clearance >= needed - 1e-9)
