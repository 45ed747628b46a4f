"""mmr.run / simulate / Simulation: a full case 1 run from Python equals the CLI's
run.json on the same scenario (the closed loop is deterministic: wall-clock solve times
are recorded, never used)."""

import json
import subprocess
import time
from pathlib import Path
from typing import Any

import mmr
import numpy as np
import pytest
from conftest import REPO, SCENARIOS, cli_command


@pytest.fixture(scope="session")
def case1_run(case1: mmr.Scenario) -> tuple[mmr.Simulation, float]:
    started = time.perf_counter()
    result = mmr.run(case1)
    return result, time.perf_counter() - started


@pytest.fixture(scope="session")
def cli_run_json(tmp_path_factory: pytest.TempPathFactory, case1_path: Path) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("cli-run")
    result = subprocess.run(
        [*cli_command(), "run", str(case1_path), "--out", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    data: dict[str, Any] = json.loads((out / "run.json").read_text())
    return data


def test_case1_log_shapes(case1_run: tuple[mmr.Simulation, float], case1: mmr.Scenario) -> None:
    sim, seconds = case1_run
    print(f"case1 from Python: {seconds:.1f} s, {len(sim)} steps")
    n, m, T = case1.n_robots, len(case1.dynamic_obstacles), len(sim)
    assert sim.outcome == "reached_goal" and sim.n_robots == n
    assert sim.t.shape == (T,) and sim.poses.shape == (T, 3) and sim.states.shape == (T, n, 6)
    assert sim.controls.shape == (T, n, 6) and sim.dynamic_obstacles.shape == (T, m, 3)
    assert sim.static_margins.shape == sim.dynamic_margins.shape == sim.grasp_residuals.shape == (T,)
    assert np.all(np.diff(sim.t) > 0) and np.all(sim.controls[-1] == 0.0)
    assert np.all(sim.static_margins > 0) and np.all(sim.dynamic_margins > 0)
    assert np.max(sim.grasp_residuals) < 1e-6
    assert np.linalg.norm(sim.poses[-1, :2] - case1.goal[:2]) <= case1.goal_tolerance_m
    summary = sim.summary
    assert summary["outcome"] == "reached_goal" and summary["horizons"] == len(sim.horizons)
    assert sum(summary["status_counts"]) == len(sim.horizons)
    assert {h["executed"] for h in sim.horizons} <= {"plan", "tail", "evade", "stop"}
    assert summary["replans"] == len(sim.replans) and sim.replans == sim.to_dict()["replans"]
    for r in sim.replans:
        assert set(r) == {"t", "reason", "path_length_m", "error"}
        assert r["reason"] in ("left_polygons", "failed_horizons", "stalled")
    assert {h["status"] for h in sim.horizons} <= {"converged", "feasible", "failed"}
    assert len(sim.to_dict()["steps"]) == T


def test_case1_equals_the_cli_run_json(case1_run: tuple[mmr.Simulation, float], cli_run_json: dict[str, Any]) -> None:
    sim, _ = case1_run
    steps = cli_run_json["steps"]
    assert sim.outcome == cli_run_json["outcome"]
    assert len(sim) == len(steps) and len(sim.horizons) == len(cli_run_json["horizons"])
    np.testing.assert_allclose(sim.poses[-1], steps[-1]["object"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(sim.states[-1], steps[-1]["robots"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(sim.poses, [s["object"] for s in steps], rtol=0, atol=1e-9)
    np.testing.assert_allclose(sim.t, [s["t"] for s in steps], rtol=0, atol=1e-12)
    assert [h["status"] for h in sim.horizons] == [h["status"] for h in cli_run_json["horizons"]]
    assert [h["executed"] for h in sim.horizons] == [h["executed"] for h in cli_run_json["horizons"]]
    assert sim.replans == cli_run_json["replans"] and sim.summary["replans"] == cli_run_json["summary"]["replans"]
    for key in ("method", "newton_iterations", "sqp_iterations", "qp_iterations", "factorisations", "solver_status"):
        assert [h[key] for h in sim.horizons] == [h[key] for h in cli_run_json["horizons"]]
    assert [h["sqp_fallback"] for h in sim.horizons] == [h["sqp_fallback"] for h in cli_run_json["horizons"]]
    assert [h["sqp_from_interior_point"] for h in sim.horizons] == [
        h["sqp_from_interior_point"] for h in cli_run_json["horizons"]
    ]
    assert [h["active_constraints"] for h in sim.horizons] == [
        h["active_constraints"] for h in cli_run_json["horizons"]
    ]
    assert [h["active_set_changes"] for h in sim.horizons] == [
        h["active_set_changes"] for h in cli_run_json["horizons"]
    ]


def test_simulate_from_stages() -> None:
    scenario = mmr.Scenario.from_file(SCENARIOS / "hardware_2mmr.yaml")
    regions = mmr.decompose(scenario)
    plan = mmr.plan(scenario, regions)
    a = mmr.simulate(scenario, regions, plan)
    b = mmr.Simulation.compute(scenario, regions, plan)
    assert a.outcome == b.outcome == "reached_goal"
    np.testing.assert_array_equal(a.states, b.states)
    assert a.dynamic_obstacles.shape == (len(a), 1, 3)
    np.testing.assert_allclose(a.dynamic_obstacles[0, 0, :2], scenario.dynamic_obstacles[0].position)


def test_to_dict_is_the_cli_run_json(case1_run: tuple[mmr.Simulation, float], cli_run_json: dict[str, Any]) -> None:
    d = case1_run[0].to_dict()
    assert sorted(d) == sorted(cli_run_json)
    # everything but the wall-clock solve times
    for key in ("format", "scenario", "static_obstacles", "hull_added_area_m2", "regions", "plan", "reference"):
        assert d[key] == cli_run_json[key], key
    for key in ("steps", "replans", "outcome"):
        assert d[key] == cli_run_json[key], key


def test_render_a_simulation_and_its_dict(case1_run: tuple[mmr.Simulation, float], tmp_path: Path) -> None:
    sim = case1_run[0]
    # what to_dict gives, written as JSON, is a run.json for `mmr render`
    as_json = tmp_path / "from_dict.json"
    as_json.write_text(json.dumps(sim.to_dict()))
    cli_out = tmp_path / "cli"
    result = subprocess.run(
        [*cli_command(), "render", str(as_json), "--out", str(cli_out), "--no-gif"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    files = mmr.render(sim, tmp_path / "py", gif=False)
    assert all(f.parent == tmp_path / "py" and f.stat().st_size > 0 for f in files)
    assert sorted(f.name for f in files) == sorted(p.name for p in cli_out.iterdir())
    assert {"viewer.html", "margins.svg", "margins.png"} <= {f.name for f in files}
    assert (tmp_path / "py" / "viewer.html").read_text() == (cli_out / "viewer.html").read_text()
    # save writes the same run.json; render reads it back (with the GIF by default)
    sim.save(tmp_path / "run.json")
    assert json.loads((tmp_path / "run.json").read_text()) == json.loads(as_json.read_text())
    again = mmr.render(str(tmp_path / "run.json"), tmp_path / "file")
    assert "run.gif" in {f.name for f in again}


def test_render_refuses_what_is_not_a_run(tmp_path: Path) -> None:
    with pytest.raises(mmr.InputError, match="missing.json") as e:
        mmr.render(tmp_path / "missing.json", tmp_path / "out")
    assert e.value.argument == "run"
    (tmp_path / "steps_only.json").write_text(json.dumps({"steps": []}))
    with pytest.raises(mmr.InputError, match="scenario"):
        mmr.render(tmp_path / "steps_only.json", tmp_path / "out")
    with pytest.raises(mmr.InputError, match="Simulation"):
        mmr.render(42, tmp_path / "out")  # type: ignore[arg-type]
