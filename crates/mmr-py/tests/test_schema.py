"""The scenario JSON Schema: every example file and every resolved scenario satisfies it."""

import json
from typing import Any

import jsonschema  # type: ignore[import-untyped]
import mmr
import pytest
import yaml  # type: ignore[import-untyped]
from conftest import SCENARIOS

FILES = sorted(SCENARIOS.rglob("*.yaml"))


@pytest.fixture(scope="module")
def validator() -> Any:
    schema = mmr.Scenario.json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def test_the_committed_and_the_shipped_schema_are_the_generated_one() -> None:
    committed = json.loads((SCENARIOS / "scenario.schema.json").read_text())
    assert mmr.Scenario.json_schema() == committed
    shipped = mmr.scenarios.path("case1").parent / "scenario.schema.json"
    assert json.loads(shipped.read_text()) == committed


@pytest.mark.parametrize("path", FILES, ids=[p.relative_to(SCENARIOS).as_posix() for p in FILES])
def test_every_scenario_file_satisfies_the_schema(validator: Any, path: Any) -> None:
    validator.validate(yaml.safe_load(path.read_text()))
    # and so does the resolved scenario (every default filled in) that output files embed
    validator.validate(mmr.Scenario.from_file(path).to_dict())
    first = path.read_text().splitlines()[0]
    assert first.startswith("# yaml-language-server: $schema=") and first.endswith("scenario.schema.json")


def test_the_schema_rejects_what_the_loader_rejects(validator: Any) -> None:
    base = yaml.safe_load((SCENARIOS / "case1.yaml").read_text())
    for bad in (
        {**base, "task": {**base["task"], "speed": 3}},  # unknown field
        {**base, "world": {**base["world"], "bounds": [0, 0, 8]}},  # wrong length
        {**base, "nmpc": {"mode": "fast"}},  # not an enum value
        {k: v for k, v in base.items() if k != "task"},  # a required field missing
    ):
        assert not validator.is_valid(bad)
        with pytest.raises(mmr.ScenarioError):
            mmr.Scenario.from_yaml(yaml.safe_dump(bad))
