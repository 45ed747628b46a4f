"""MCAP logs (`mmr.write_mcap`, `mmr run --mcap`): read back with Foxglove's own reader, the
topics, schemas, message counts and times are the run's, and the decoded poses, obstacles
and margins equal run.json's."""

import json
import math
import subprocess
from pathlib import Path
from typing import Any

import mmr
import pytest
from conftest import REPO, cli_command
from mcap.reader import make_reader

TOPICS = {
    "/mmr/world": "foxglove.SceneUpdate",
    "/mmr/team": "foxglove.SceneUpdate",
    "/mmr/dynamic_obstacles": "foxglove.SceneUpdate",
    "/mmr/object_pose": "foxglove.PoseInFrame",
    "/mmr/base_poses": "foxglove.PosesInFrame",
    "/mmr/margins": "mmr.Margins",
    "/mmr/horizons": "mmr.Horizon",
}


def read(path: Path) -> dict[str, list[tuple[int, Any]]]:
    """Every message per topic, `(log_time_ns, decoded JSON)`, in file order; checks each
    channel's encodings and schema name on the way."""
    out: dict[str, list[tuple[int, Any]]] = {}
    with path.open("rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            assert channel.message_encoding == "json"
            assert schema is not None and schema.encoding == "jsonschema"
            assert schema.name == TOPICS[channel.topic], channel.topic
            assert json.loads(schema.data)["type"] == "object"
            out.setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))
    return out


def yaw(q: dict[str, float]) -> float:
    assert q["x"] == 0.0 and q["y"] == 0.0
    return 2.0 * math.atan2(q["z"], q["w"])


def angle_gap(a: float, b: float) -> float:
    return abs(math.remainder(a - b, math.tau))


@pytest.fixture(scope="module")
def case1_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """`mmr run --mcap` on case 1 (five robots, one moving obstacle, two doors)."""
    out = tmp_path_factory.mktemp("mcap-run")
    log = out / "run.mcap"
    result = subprocess.run(
        [*cli_command(), "run", "scenarios/case1.yaml", "--out", str(out), "--no-render", "--mcap", str(log)],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return log, json.loads((out / "run.json").read_text())


def test_the_cli_log_holds_every_step_and_solve_at_its_time(case1_run: tuple[Path, dict[str, Any]]) -> None:
    log, run = case1_run
    topics = read(log)
    assert set(topics) == set(TOPICS)
    steps, horizons = run["steps"], run["horizons"]
    step_ns = [round(s["t"] * 1e9) for s in steps]
    for topic in ("/mmr/team", "/mmr/dynamic_obstacles", "/mmr/object_pose", "/mmr/base_poses", "/mmr/margins"):
        assert [t for t, _ in topics[topic]] == step_ns, topic
    assert [t for t, _ in topics["/mmr/horizons"]] == [round(h["t"] * 1e9) for h in horizons]
    assert [m["status"] for _, m in topics["/mmr/horizons"]] == [h["status"] for h in horizons]
    assert len(topics["/mmr/world"]) == 1


def test_decoded_poses_and_obstacles_are_run_json_s(case1_run: tuple[Path, dict[str, Any]]) -> None:
    log, run = case1_run
    topics = read(log)
    for (_, pose), (_, bases), (_, moving), step in zip(
        topics["/mmr/object_pose"],
        topics["/mmr/base_poses"],
        topics["/mmr/dynamic_obstacles"],
        run["steps"],
        strict=True,
    ):
        assert pose["frame_id"] == "map"
        p = pose["pose"]["position"]
        assert (p["x"], p["y"]) == pytest.approx(step["object"][:2], abs=1e-12)
        assert angle_gap(yaw(pose["pose"]["orientation"]), step["object"][2]) < 1e-9
        assert len(bases["poses"]) == len(step["robots"])
        for b, r in zip(bases["poses"], step["robots"], strict=True):
            assert (b["position"]["x"], b["position"]["y"]) == pytest.approx(r[:2], abs=1e-12)
            assert angle_gap(yaw(b["orientation"]), r[2]) < 1e-9
        circles = {e["id"]: e for e in moving["entities"]}["dynamic_obstacles"]["cylinders"]
        assert len(circles) == len(step["dynamic_obstacles"])
        for c, o in zip(circles, step["dynamic_obstacles"], strict=True):
            assert (c["pose"]["position"]["x"], c["pose"]["position"]["y"]) == pytest.approx(o[:2], abs=1e-12)
            assert c["size"]["x"] == pytest.approx(2.0 * o[2])


def test_margins_are_the_run_s(case1_run: tuple[Path, dict[str, Any]]) -> None:
    log, run = case1_run
    margins = [m for _, m in read(log)["/mmr/margins"]]
    for m, step in zip(margins, run["steps"], strict=True):
        assert m["t_s"] == step["t"]
        assert m["static_margin_m"] == step["static_margin_m"]
        assert m["dynamic_margin_m"] == step["dynamic_margin_m"]
        assert m["grasp_residual"] == step["grasp_residual"]
    summary = run["summary"]
    assert min(m["static_margin_m"] for m in margins) == summary["min_static_margin_m"]
    assert min(m["dynamic_margin_m"] for m in margins) == summary["min_dynamic_margin_m"]
    # the end effectors' distance errors of the grasp-error figure: millimetres
    assert 0.0 <= max(m["grasp_error_m"] for m in margins) < 0.01


def test_a_simulation_and_its_dict_give_the_same_log(tmp_path: Path) -> None:
    sim = mmr.run(mmr.Scenario.from_file(REPO / "scenarios" / "hardware_2mmr.yaml"))
    mmr.write_mcap(sim, tmp_path / "sim.mcap")
    mmr.write_mcap(sim.to_dict(), tmp_path / "dict.mcap")
    a, b = read(tmp_path / "sim.mcap"), read(tmp_path / "dict.mcap")
    # one simulation, so every message is the same, its solve times included
    assert a == b
    world = {e["id"]: e for e in a["/mmr/world"][0][1]["entities"]}
    assert set(world) == {"static_obstacles", "free_regions", "global_plan", "reference"}
    assert len(world["free_regions"]["lines"]) == len(sim.to_dict()["regions"])


def test_write_mcap_refuses_what_is_not_a_run(tmp_path: Path) -> None:
    with pytest.raises(mmr.InputError, match="missing.json") as e:
        mmr.write_mcap(tmp_path / "missing.json", tmp_path / "out.mcap")
    assert e.value.argument == "run"
    with pytest.raises(mmr.InputError, match="scenario"):
        mmr.write_mcap({"steps": []}, tmp_path / "out.mcap")
    assert not (tmp_path / "out.mcap").exists()
