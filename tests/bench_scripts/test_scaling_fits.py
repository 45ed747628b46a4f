"""The fits benches/scaling.py reports for the team-size study.

The README's growth figures (the exponent p of `value ~ n^p`, and the straight line
`value ~ a + b n` with its R^2, deviation and increments per added robot) come from
`power_exponent` and `straight_line`. These tests check both on data with a known answer,
so a wrong fit cannot print plausible figures. No timing assertions.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from types import ModuleType

REPO = Path(__file__).resolve().parents[2]
TEAMS = [2, 3, 4, 5, 6, 8, 10]


def load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("scaling", REPO / "benches" / "scaling.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_power_exponent_recovers_the_exponent() -> None:
    scaling = load()
    for p in (0.5, 1.0, 1.57, 2.0):
        values = [3.0 * n**p for n in TEAMS]
        assert math.isclose(scaling.power_exponent(TEAMS, values), p, rel_tol=1e-12)


def test_straight_line_recovers_slope_and_offset() -> None:
    scaling = load()
    # an exact line with a negative offset: its power-law exponent is above 1
    values = [2.15 * n - 3.1 for n in TEAMS]
    line = scaling.straight_line(TEAMS, values)
    assert math.isclose(line["slope"], 2.15, rel_tol=1e-12)
    assert math.isclose(line["intercept"], -3.1, rel_tol=1e-12)
    assert math.isclose(line["r2"], 1.0, rel_tol=1e-12)
    assert line["deviation"] < 1e-12
    assert math.isclose(line["increment_min"], 2.15, rel_tol=1e-12)
    assert math.isclose(line["increment_max"], 2.15, rel_tol=1e-12)
    assert scaling.power_exponent(TEAMS, values) > 1.4


def test_straight_line_reports_curvature() -> None:
    scaling = load()
    # quadratic growth: rising increments, R^2 below 1, a visible deviation
    values = [0.5 * n * n for n in TEAMS]
    line = scaling.straight_line(TEAMS, values)
    assert line["r2"] < 0.99
    assert line["deviation"] > 0.1
    # increments of 0.5 n^2 between neighbours: 0.5 (n0 + n1), from 2.5 to 9
    assert math.isclose(line["increment_min"], 2.5, rel_tol=1e-12)
    assert math.isclose(line["increment_max"], 9.0, rel_tol=1e-12)
