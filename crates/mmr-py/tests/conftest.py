"""Shared fixtures: the repository's scenarios and the CLI's regions.json for case 1."""

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import mmr
import pytest

REPO = Path(__file__).resolve().parents[3]
SCENARIOS = REPO / "scenarios"


@pytest.fixture(scope="session")
def case1_path() -> Path:
    return SCENARIOS / "case1.yaml"


@pytest.fixture(scope="session")
def case1(case1_path: Path) -> mmr.Scenario:
    return mmr.Scenario.from_file(case1_path)


@pytest.fixture(scope="session")
def case1_regions(case1: mmr.Scenario) -> mmr.FreeRegions:
    return mmr.decompose(case1)


@pytest.fixture(scope="session")
def model(case1: mmr.Scenario) -> mmr.FormationModel:
    return mmr.FormationModel(case1)


def cli_command() -> list[str]:
    """The `mmr` binary: $MMR_CLI (scripts/test sets it), else `cargo run --release`."""
    binary = os.environ.get("MMR_CLI")
    if binary:
        return [binary]
    return ["cargo", "run", "--release", "--locked", "--quiet", "-p", "mmr-cli", "--"]


@pytest.fixture(scope="session")
def cli_regions_json(tmp_path_factory: pytest.TempPathFactory, case1_path: Path) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("cli-regions")
    result = subprocess.run(
        [*cli_command(), "regions", str(case1_path), "--out", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, f"mmr regions failed ({result.returncode}):\n{result.stderr}"
    data: dict[str, Any] = json.loads((out / "regions.json").read_text())
    return data
