"""The installed distribution: its name, the abi3 module, and the scenarios shipped with it."""

import subprocess
import sys
from importlib import metadata
from pathlib import Path

import mmr
import pytest
from conftest import SCENARIOS


def test_distribution_name_and_urls() -> None:
    # `mmr` on PyPI is another project: the distribution is `mmr-planner`, imported as `mmr`.
    meta = metadata.metadata("mmr-planner")
    assert meta["Name"] == "mmr-planner"
    assert meta["Version"] == mmr.__version__
    assert any(url.startswith("Repository, ") for url in meta.get_all("Project-URL") or [])


def test_the_native_module_uses_the_stable_abi() -> None:
    assert Path(mmr._mmr.__file__).name.endswith(".abi3.so")


def test_every_repository_scenario_is_shipped() -> None:
    expected = sorted(p.relative_to(SCENARIOS).with_suffix("").as_posix() for p in SCENARIOS.rglob("*.yaml"))
    assert mmr.scenarios.names() == expected
    for name in expected:
        assert mmr.scenarios.path(name).read_text() == (SCENARIOS / f"{name}.yaml").read_text()
    assert mmr.scenarios.path("case1.yaml") == mmr.scenarios.path("case1")


def test_an_unknown_scenario_is_an_input_error() -> None:
    with pytest.raises(mmr.InputError, match="case9") as e:
        mmr.scenarios.path("case9")
    assert e.value.argument == "name"


def test_the_readme_snippet_runs_from_another_directory(tmp_path: Path) -> None:
    # The installed package, not the source tree: a scratch working directory.
    snippet = (
        "import mmr\n"
        "scenario = mmr.Scenario.from_file(mmr.scenarios.path('case1'))\n"
        "regions = mmr.decompose(scenario)\n"
        "print(scenario.name, len(regions) > 0, mmr.__file__)\n"
    )
    result = subprocess.run([sys.executable, "-c", snippet], cwd=tmp_path, capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    name, has_regions, location = result.stdout.split()
    assert (name, has_regions) == ("case1", "True")
    assert "site-packages" in location
