"""Cross-check of mmr's NMPC horizon solutions against CasADi + IPOPT.

`mmr run scenarios/hardware_2mmr.yaml --export-horizons` writes the horizon problems mmr
solved and its answers (horizons.json); benches/casadi_compare.py re-evaluates mmr's
answers independently (numpy, from the formulas) and solves the same problems with IPOPT
from the same warm start. The test fails when mmr's exported objective is not the cost of
its exported states, when those states violate a constraint, or when IPOPT finds an
optimum that differs from a converged mmr answer (in particular a better one).

The mmr binary: $MMR_BIN (or $MMR_CLI, which scripts/test sets), default
target/release/mmr. Skips, with the reason, when the binary or casadi is missing
(pip install -r benches/requirements-casadi.txt). No timing assertions.
"""

from __future__ import annotations

import copy
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benches" / "casadi_compare.py"
SCENARIO = REPO / "scenarios" / "hardware_2mmr.yaml"
# The first horizons of the hardware run (each is a ~20-iteration IPOPT solve, 0.1-0.3 s).
HORIZONS = 8

pytest.importorskip("numpy", reason="numpy is not installed (pip install -r benches/requirements-casadi.txt)")


def _load_script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("casadi_compare", SCRIPT)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses resolve their module through sys.modules
    spec.loader.exec_module(mod)
    return mod


cc = _load_script()


def _mmr() -> str:
    cli = os.environ.get("MMR_BIN") or os.environ.get("MMR_CLI") or str(REPO / "target" / "release" / "mmr")
    if not Path(cli).is_file():
        pytest.skip(f"the mmr binary {cli} is missing (cargo build --release, or set MMR_BIN)")
    return cli


def _casadi() -> None:
    try:
        import casadi  # noqa: F401
    except ImportError as e:
        pytest.skip(f"casadi is not importable ({e}); pip install -r benches/requirements-casadi.txt")


@pytest.fixture(scope="module")
def export(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    cli = _mmr()
    out = tmp_path_factory.mktemp("hardware")
    run = subprocess.run(
        [cli, "run", str(SCENARIO), "--out", str(out), "--export-horizons"], capture_output=True, text=True
    )
    assert run.returncode == 0, f"mmr run failed ({run.returncode}):\n{run.stdout}\n{run.stderr}"
    return cc.load_export(out / "horizons.json")


@pytest.fixture(scope="module")
def comparison(export: dict[str, Any]) -> tuple[list[Any], dict[str, Any]]:
    _casadi()
    return cc.compare(export, HORIZONS)


def test_mmr_objective_and_feasibility_recomputed(export: dict[str, Any]) -> None:
    """(a) mmr's exported objective is the cost of its exported states, and those states
    satisfy every constraint of the horizon problem."""
    team = export["team"]
    horizons = export["horizons"][:HORIZONS]
    assert len(horizons) == HORIZONS
    converged = 0
    for j, h in enumerate(horizons):
        m = h["mmr"]
        assert m["status"] != "failed", f"horizon {j}: mmr failed on the hardware scenario"
        converged += m["status"] == "converged"
        assert m["states"][0] == h["x0"], f"horizon {j}: mmr's X^0 is not the exported x0"
        ev = cc.evaluate(team, h, m["states"])
        f = m["objective"]
        assert abs(ev.cost - f) <= 1e-8 * abs(f), f"horizon {j}: recomputed cost {ev.cost!r} != exported {f!r}"
        assert ev.max_violation <= 1e-6, f"horizon {j}: mmr's states violate the constraints: {ev}"
    assert converged >= HORIZONS // 2, "too few converged mmr horizons for a meaningful check"


def test_evaluate_detects_violations(export: dict[str, Any]) -> None:
    """The independent evaluation is not vacuous: perturbed states violate what they should."""
    team, h = export["team"], export["horizons"][0]
    base = cc.evaluate(team, h, h["mmr"]["states"])
    xs = copy.deepcopy(h["mmr"]["states"])
    xs[5][3] += 1e-3  # robot 1's x: grasp equality off by 1e-3
    assert cc.evaluate(team, h, xs).grasp == pytest.approx(1e-3, rel=1e-3)
    xs = copy.deepcopy(h["mmr"]["states"])
    xs[1][3 + 4] += 1.0  # robot 1's q2 way beyond the rate limit and its box
    ev = cc.evaluate(team, h, xs)
    assert ev.rate > 0.9 and ev.joint > 0.0
    xs = copy.deepcopy(h["mmr"]["states"])
    xs[-1][0] += 0.1  # the object centre: terminal cost grows
    assert cc.evaluate(team, h, xs).cost > base.cost + 0.5 * h["weights"]["terminal"] * 0.01


def test_ipopt_reaches_mmr_optimum(comparison: tuple[list[Any], dict[str, Any]]) -> None:
    """(b) IPOPT solves every horizon, its solution is feasible and its objective (the
    CasADi graph) equals the independent numpy cost; where mmr converged both reach the
    same optimum: |f_mmr - f_ipopt| / max(1, |f_ipopt|) < 1e-4. A better IPOPT optimum
    fails the test just as a worse one does."""
    records, summary = comparison
    assert len(records) == HORIZONS
    for r in records:
        assert r.ipopt_success, f"horizon {r.index}: IPOPT returned {r.ipopt_status}"
        assert r.ipopt_violation <= 1e-6, f"horizon {r.index}: IPOPT's solution violates: {r.ipopt_violation_by_group}"
        assert abs(r.ipopt_objective_recomputed - r.ipopt_objective) <= 1e-9 * max(1.0, abs(r.ipopt_objective))
    checked = [r for r in records if r.comparable]
    assert len(checked) >= HORIZONS // 2
    for r in checked:
        assert abs(r.cost_gap) < 1e-4, (
            f"horizon {r.index} (t={r.t}): mmr {r.mmr_objective!r} vs IPOPT {r.ipopt_objective!r}, gap {r.cost_gap:.2e} "
            f"({r.verdict}; IPOPT from mmr's solution: {r.from_mmr_objective})"
        )
    assert summary["ipopt_failed"] == 0


def test_cli_json_output(export: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The command line writes the per-horizon records and the summary."""
    _casadi()
    small = dict(export, horizons=export["horizons"][:2])
    src = tmp_path / "horizons.json"
    src.write_text(json.dumps(small))
    out = tmp_path / "out.json"
    assert cc.main([str(src), "--limit", "1", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert len(data["horizons"]) == 1 and data["summary"]["horizons"] == 1
    assert "ratio of medians" in capsys.readouterr().out


def _write(tmp_path: Path, data: Any) -> str:
    p = tmp_path / "h.json"
    p.write_text(json.dumps(data))
    return str(p)


def _tiny_export() -> dict[str, Any]:
    """A well-formed export of one robot and one 1-step horizon (D = 9)."""
    x = [0.0] * 9
    return {
        "format": "mmr-horizons/2",
        "team": {
            "n": 1,
            "grasps": [{"r": [0.5, 0.0], "gamma": 0.0}],
            "r_base": 0.2,
            "r_obj": 0.3,
            "r_arm": 0.01,
            "arm_shift": 0.9,
            "input_lower": [-0.3, -0.3, -0.6, -0.6, -0.1, -0.6],
            "input_upper": [0.3, 0.3, 0.6, 0.6, 0.1, 0.6],
            "joint_lower": [[-1.0, 0.1, -1.0]],
            "joint_upper": [[1.0, 0.5, 1.0]],
        },
        "horizons": [
            {
                "t": 0.0,
                "steps": 1,
                "tc": 0.25,
                "d_safe": 0.05,
                "d_safe_dyn": 0.1,
                "weights": {"input": [0.05, 0.05, 0.25, 2.5, 2.5, 2.5], "tracking": [0.01, 0.01], "terminal": 1e3},
                "x0": x,
                "reference": [[0.0, 0.0]],
                "faces": [[[1.0, 0.0, 5.0]]],
                "dynamic": [],
                "initial_guess": [x],
                "mmr": {
                    "states": [x, x],
                    "objective": 0.0,
                    "solve_s": 0.01,
                    "status": "converged",
                    "method": "sqp",
                    "newton_iterations": 0,
                    "sqp_iterations": 1,
                    "qp_iterations": 1,
                    "factorisations": 1,
                    "infeasibility": 0.0,
                },
            }
        ],
    }


def test_bad_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Another format, a missing field or a wrong dimension: exit code 2 and a message."""
    small = _tiny_export()
    cc.validate(small)  # the baseline is well-formed
    cases: list[tuple[Any, str]] = []
    cases.append((dict(small, format="mmr-run/1"), "format"))
    no_team_n = copy.deepcopy(small)
    del no_team_n["team"]["n"]
    cases.append((no_team_n, "'n'"))
    no_obj = copy.deepcopy(small)
    del no_obj["horizons"][0]["mmr"]["objective"]
    cases.append((no_obj, "horizons[0].mmr: missing field 'objective'"))
    short_x0 = copy.deepcopy(small)
    short_x0["horizons"][0]["x0"] = short_x0["horizons"][0]["x0"][:-1]
    cases.append((short_x0, "horizons[0].x0"))
    cases.append(([1, 2, 3], "expected an object"))
    for data, needle in cases:
        assert cc.main([_write(tmp_path, data)]) == 2
        err = capsys.readouterr().err
        assert needle in err, err
    (tmp_path / "bad.json").write_text("{not json")
    assert cc.main([str(tmp_path / "bad.json")]) == 2
    assert "not JSON" in capsys.readouterr().err


@pytest.fixture(scope="module")
def rti_export(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The hardware scenario in rti mode, whose horizons carry the clearance back-off."""
    cli = _mmr()
    out = tmp_path_factory.mktemp("hardware_rti")
    scenario = out / "hardware_rti.yaml"
    assert "\nnmpc:" not in SCENARIO.read_text()
    scenario.write_text(SCENARIO.read_text() + "\nnmpc:\n  mode: rti\n  time_limit_s: 4.0\n")
    run = subprocess.run(
        [cli, "run", str(scenario), "--out", str(out), "--export-horizons"], capture_output=True, text=True
    )
    assert run.returncode in (0, 5), f"mmr run failed ({run.returncode}):\n{run.stdout}\n{run.stderr}"
    return cc.load_export(out / "horizons.json")


def test_rti_backoff_is_exported_and_enforced(rti_export: dict[str, Any]) -> None:
    """rti horizons export their clearance back-off (half at step 1, full after); mmr's
    states meet the tightened rows, a larger back-off is reported as a violation, and
    IPOPT solves the first horizon (a converged one) to mmr's optimum under the same rows."""
    _casadi()
    team, h = rti_export["team"], rti_export["horizons"][0]
    bs, bd = h["backoff_static"], h["backoff_dynamic"]
    assert len(bs) == len(bd) == h["steps"]
    assert bd[0] == pytest.approx(0.5 * bd[1]) and bd[1] > 0.0 and all(v == bd[1] for v in bd[1:])
    assert all(v <= bd[1] for v in bs)
    assert cc.evaluate(team, h, h["mmr"]["states"]).max_violation <= 1e-6
    wide = copy.deepcopy(h)
    wide["backoff_static"] = [v + 0.5 for v in bs]
    wide["backoff_dynamic"] = [v + 5.0 for v in bd]
    ev = cc.evaluate(team, wide, h["mmr"]["states"])
    assert h["dynamic"], "the hardware obstacle should be sensed from the start"
    assert ev.static > 0.1 and ev.dynamic > 0.1, ev
    records, _ = cc.compare({**rti_export, "horizons": [h]}, 1)
    r = records[0]
    assert r.ipopt_success and r.ipopt_violation <= 1e-6, r.ipopt_violation_by_group
    assert h["mmr"]["status"] == "converged" and r.comparable
    assert abs(r.cost_gap) < 1e-4, f"mmr {r.mmr_objective!r} vs IPOPT {r.ipopt_objective!r}"
