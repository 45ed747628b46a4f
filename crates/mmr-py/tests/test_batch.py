"""mmr.generate_world and mmr.batch: random worlds equal the CLI's, a batch's records equal
`mmr campaign`'s runs of the same seeds, and the same batch gives the same records on a
Dask cluster, a process pool and a thread pool (wall-clock times aside)."""

import concurrent.futures
import json
import subprocess
from pathlib import Path
from typing import Any

import mmr
import mmr.batch
import pytest
from conftest import REPO, SCENARIOS, cli_command

SEEDS = range(20)


def without_timings(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k not in mmr.batch.TIMING_FIELDS} for r in records]


@pytest.fixture(scope="module")
def pool_records() -> list[dict[str, Any]]:
    return mmr.batch.run(SEEDS, max_workers=2)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> dict[int, dict[str, Any]]:
    out = tmp_path_factory.mktemp("campaign")
    result = subprocess.run(
        [*cli_command(), "campaign", "--seeds", f"{SEEDS.start}..{SEEDS.stop}", "--workers", "2", "--out", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    runs = json.loads((out / "campaign.json").read_text())["runs"]
    return {r["seed"]: r for r in runs}


def test_generated_world_equals_the_cli_world(tmp_path: Path) -> None:
    path = tmp_path / "world.yaml"
    result = subprocess.run(
        [*cli_command(), "world", "7", "--out", str(path)], cwd=REPO, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr
    world = mmr.generate_world(7)
    assert world.seed == 7
    assert world.scenario == mmr.Scenario.from_file(path)
    assert f"certificate {world.certificate_kind}" in path.read_text().splitlines()[0]
    assert world.certificate["kind"] == world.certificate_kind
    assert mmr.generate_world(7).scenario == world.scenario
    assert mmr.generate_world(8).scenario != world.scenario


def test_world_class_errors_name_the_field() -> None:
    with pytest.raises(mmr.InputError) as info:
        mmr.generate_world(1, {"door_width_m": [2.0, 1.0]})
    assert info.value.argument == "world_class.door_width_m"
    with pytest.raises(mmr.InputError) as info:
        mmr.world_class({"doors": 3})
    assert info.value.argument is not None and info.value.argument.startswith("world_class")
    assert "doors" in str(info.value)
    with pytest.raises(mmr.InputError) as info:
        mmr.generate_world(-1)
    assert info.value.argument == "seed"
    full = mmr.world_class({"walls": [1, 1]})
    assert full["walls"] == [1, 1] and full == {**mmr.world_class(), "walls": [1, 1]}


def test_records_equal_the_campaign(pool_records: list[dict[str, Any]], campaign: dict[int, dict[str, Any]]) -> None:
    assert [r["seed"] for r in pool_records] == list(SEEDS)
    assert [r["index"] for r in pool_records] == list(range(len(SEEDS)))
    assert all(list(r) == list(mmr.batch.FIELDS) for r in pool_records)
    reached = 0
    for r in pool_records:
        c = campaign[r["seed"]]
        assert r["robots"] == c["robots"] and r["certificate"] == c["certificate"]
        assert r["outcome"] == (c["outcome"] or "no_path"), (r, c)
        if r["outcome"] == "no_path":
            assert r["error"] and r["path_length_m"] is None and r["reached"] is False
            continue
        assert r["reached"] == (r["outcome"] == "reached_goal")
        assert r["time_to_goal_s"] == c["time_to_goal_s"]
        assert r["min_static_margin_m"] == c["mmr_min_static_margin_m"]
        assert r["min_dynamic_margin_m"] == c["mmr_min_dynamic_margin_m"]
        assert r["max_grasp_residual"] == c["max_grasp_error"]
        assert r["horizons"] == c["horizons"]
        assert r["path_length_m"] > 0 and r["solve_median_s"] > 0
        reached += r["reached"]
    assert reached >= len(SEEDS) // 2


def test_dask_local_cluster_equals_the_process_pool(pool_records: list[dict[str, Any]]) -> None:
    distributed = pytest.importorskip("dask.distributed")
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask_records = mmr.batch.run(SEEDS, client.get_executor())
    assert without_timings(dask_records) == without_timings(pool_records)


def test_thread_pool_and_files(tmp_path: Path, case1: mmr.Scenario) -> None:
    items: list[Any] = [3, case1, SCENARIOS / "l_shape.yaml"]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        records = mmr.batch.run(items, pool, out_dir=tmp_path)
    scenarios = [mmr.generate_world(3).scenario, case1, mmr.Scenario.from_file(SCENARIOS / "l_shape.yaml")]
    assert [r["seed"] for r in records] == [3, None, None]
    assert [r["scenario"] for r in records] == [s.name for s in scenarios]
    alone = mmr.batch.run([3], max_workers=1)
    assert without_timings(alone)[0] == {**without_timings(records)[0], "files": None}
    for r, scenario in zip(records, scenarios, strict=True):
        directory = tmp_path / r["files"]
        assert mmr.Scenario.from_file(directory / "scenario.yaml") == scenario
        run = json.loads((directory / "run.json").read_text())
        assert run["outcome"] == r["outcome"]
        for field in ("time_to_goal_s", "min_static_margin_m", "horizons", "solve_median_s"):
            assert run["summary"][field] == r[field]
        assert run["plan"]["path_length_m"] == r["path_length_m"]


def test_blocked_worlds_are_no_path_records() -> None:
    # one wall whose door no team fits through
    blocked = {"walls": [1, 1], "door_width_m": [0.3, 0.3], "dynamic_obstacles": [0, 0]}
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        records = mmr.batch.run(range(3), pool, world_class=blocked)
    for r in records:
        assert r["outcome"] == "no_path" and r["reached"] is False
        assert r["error"] and r["certificate"] == "blocked"
        assert r["horizons"] is None


def test_bad_jobs_raise_before_running(tmp_path: Path) -> None:
    with pytest.raises(mmr.InputError) as info:
        mmr.batch.run([1, 2.5])  # type: ignore[list-item]
    assert info.value.argument == "jobs[1]"
    with pytest.raises(mmr.InputError):
        mmr.batch.run([True])
    with pytest.raises(mmr.InputError) as info:
        mmr.batch.run([-4])
    assert info.value.argument == "jobs[0]"
    with pytest.raises(mmr.ScenarioError):
        mmr.batch.run([tmp_path / "missing.yaml"])
    with pytest.raises(mmr.InputError) as info:
        mmr.batch.run([1], world_class={"robots": [1, 12]})
    assert info.value.argument == "world_class.robots"
