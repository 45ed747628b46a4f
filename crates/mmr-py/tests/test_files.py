"""mmr.load_regions and mmr.load_plan read back the CLI's regions.json and plan.json."""

import json
import subprocess
from pathlib import Path

import mmr
import pytest
from conftest import REPO, SCENARIOS, cli_command


def cli(*args: str) -> None:
    result = subprocess.run([*cli_command(), *args], cwd=REPO, capture_output=True, text=True, check=False)
    assert result.returncode == 0, f"mmr {args[0]} failed ({result.returncode}):\n{result.stderr}"


def test_loaded_files_give_the_computed_stages(tmp_path: Path) -> None:
    path = SCENARIOS / "hardware_2mmr.yaml"
    scenario = mmr.Scenario.from_file(path)
    cli("regions", str(path), "--out", str(tmp_path))
    cli("plan", str(path), "--regions", str(tmp_path / "regions.json"), "--out", str(tmp_path))
    regions = mmr.load_regions(scenario, tmp_path / "regions.json")
    computed = mmr.decompose(scenario)
    assert regions.regions == computed.regions
    loaded_regions, plan = mmr.load_plan(scenario, tmp_path / "plan.json")
    assert loaded_regions.regions == computed.regions
    fresh = mmr.plan(scenario, computed)
    assert plan.path == fresh.path
    assert (plan.reference.positions == fresh.reference.positions).all()
    # the loaded plan runs as the computed one does
    a = mmr.simulate(scenario, loaded_regions, plan)
    b = mmr.run(scenario)
    assert a.outcome == b.outcome and (a.poses == b.poses).all()


def test_files_of_another_scenario_or_format_are_refused(tmp_path: Path) -> None:
    path = SCENARIOS / "hardware_2mmr.yaml"
    cli("regions", str(path), "--out", str(tmp_path))
    other = mmr.Scenario.from_file(SCENARIOS / "case1.yaml")
    with pytest.raises(mmr.InputError, match="another scenario"):
        mmr.load_regions(other, tmp_path / "regions.json")
    data = json.loads((tmp_path / "regions.json").read_text())
    data["format"] = "mmr-regions/0"
    (tmp_path / "old.json").write_text(json.dumps(data))
    with pytest.raises(mmr.InputError, match="mmr-regions/0"):
        mmr.load_regions(mmr.Scenario.from_file(path), tmp_path / "old.json")
    with pytest.raises(mmr.InputError, match="argument `path`"):
        mmr.load_plan(other, tmp_path / "missing.json")
