"""The NMPC modes of benches/summary.py: the settings it adds to a scenario file must
reach the loader as written (docs/design.md's methods table comes from these runs). No
binary needed; the script itself also checks every run's resolved settings."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import yaml

REPO = Path(__file__).resolve().parents[2]


def load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("summary", REPO / "benches" / "summary.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_modes_add_their_settings_to_every_scenario_file() -> None:
    summary = load()
    for name in summary.SCENARIOS:
        text = (REPO / "scenarios" / name).read_text()
        original = yaml.safe_load(text)
        for mode, (settings, _) in summary.MODES.items():
            changed = yaml.safe_load(summary.with_nmpc(text, settings))
            assert changed.get("nmpc", {}) == {**original.get("nmpc", {}), **settings}, (name, mode)
            # nothing else moves
            assert {k: v for k, v in changed.items() if k != "nmpc"} == {
                k: v for k, v in original.items() if k != "nmpc"
            }, (name, mode)


def test_an_existing_nmpc_section_gets_the_setting_inside_it() -> None:
    summary = load()
    text = "name: x\nnmpc:\n  horizon_s: 4\nplanner:\n  step_s: 0.25\n"
    changed = yaml.safe_load(summary.with_nmpc(text, {"mode": "rti"}))
    assert changed["nmpc"] == {"mode": "rti", "horizon_s": 4}
    assert changed["planner"] == {"step_s": 0.25}
