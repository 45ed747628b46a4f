"""mmr.plan / GlobalPlan / PlanNode / Reference: shapes, feasibility, the CLI's plan.json,
and the no-path error."""

import json
import subprocess
from pathlib import Path
from typing import Any

import mmr
import numpy as np
import pytest
from conftest import REPO, cli_command


@pytest.fixture(scope="session")
def case1_plan(case1: mmr.Scenario, case1_regions: mmr.FreeRegions) -> mmr.GlobalPlan:
    return mmr.plan(case1, case1_regions)


@pytest.fixture(scope="session")
def cli_plan_json(tmp_path_factory: pytest.TempPathFactory, case1_path: Path) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("cli-plan")
    result = subprocess.run(
        [*cli_command(), "plan", str(case1_path), "--out", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    data: dict[str, Any] = json.loads((out / "plan.json").read_text())
    return data


def test_nodes_are_feasible_formations(case1_plan: mmr.GlobalPlan, model: mmr.FormationModel) -> None:
    assert len(case1_plan) == len(case1_plan.nodes) > 2
    for node in case1_plan.nodes:
        assert node.pose.shape == (3,) and node.states.shape == (5, 6)
        assert model.grasp_residual(node.pose, node.states) < 1e-6
        model.check_joint_limits(node.pose, node.states, 1e-9)
        assert 1 <= len(node.regions) <= 2 and set(node.regions) <= set(node.member_of)


def test_path_and_reference(case1_plan: mmr.GlobalPlan, case1: mmr.Scenario) -> None:
    path = case1_plan.path
    assert path[0] == 0 and path[-1] == 1 and len(case1_plan.path_regions) == len(path) - 1
    w = case1_plan.waypoints
    assert w.shape == (len(path), 2)
    np.testing.assert_allclose(w[0], case1.start[:2]) and np.testing.assert_allclose(w[-1], case1.goal[:2])
    assert case1_plan.path_length_m == pytest.approx(float(np.sum(np.linalg.norm(np.diff(w, axis=0), axis=1))))
    ref = case1_plan.reference
    t, p = ref.t, ref.positions
    assert t.shape == (len(ref),) and p.shape == (len(ref), 2) and ref.psi.shape == ref.c.shape == (len(ref),)
    assert np.all(np.diff(t) > 0) and ref.c[0] == 0.0 and ref.c[-1] == pytest.approx(1.0)
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert np.all(steps <= case1.operating_speed_mps * 0.25 + 1e-9)
    assert ref.duration_s == pytest.approx(ref.length_m / case1.operating_speed_mps)


def test_plan_equals_the_cli_json(case1_plan: mmr.GlobalPlan, cli_plan_json: dict[str, Any]) -> None:
    assert case1_plan.path == cli_plan_json["path"]
    assert case1_plan.path_length_m == pytest.approx(cli_plan_json["path_length_m"], abs=1e-9)
    assert len(case1_plan.nodes) == len(cli_plan_json["nodes"])
    for node, expected in zip(case1_plan.nodes, cli_plan_json["nodes"]):
        np.testing.assert_allclose(node.pose, expected["object"], atol=1e-9)
        np.testing.assert_allclose(node.states, expected["robots"], atol=1e-9)
    ref = np.asarray(cli_plan_json["reference"])
    np.testing.assert_allclose(case1_plan.reference.t, ref[:, 0], atol=1e-12)
    np.testing.assert_allclose(case1_plan.reference.positions, ref[:, 1:3], atol=1e-9)
    d = case1_plan.to_dict()
    assert d["path"] == cli_plan_json["path"]


def test_a_too_narrow_door_raises_planning_error(case1_path: Path) -> None:
    text = case1_path.read_text()
    text = text.replace(
        "[[0.0, 2.9], [2.25, 2.9], [2.25, 3.1], [0.0, 3.1]]", "[[0.0, 2.9], [2.4, 2.9], [2.4, 3.1], [0.0, 3.1]]"
    )
    text = text.replace(
        "[[3.75, 2.9], [8.0, 2.9], [8.0, 3.1], [3.75, 3.1]]", "[[3.6, 2.9], [8.0, 2.9], [8.0, 3.1], [3.6, 3.1]]"
    )
    scenario = mmr.Scenario.from_yaml(text, "narrow.yaml")
    with pytest.raises(mmr.PlanningError) as info:
        mmr.plan(scenario, mmr.decompose(scenario))
    assert info.value.kind == "no_path"
    assert info.value.reason is not None and "1.20 m wide" in info.value.reason
    assert isinstance(info.value, mmr.MmrError)
    # proven: every route passes within the bound of an obstacle, and the formation is wider
    certificate = info.value.certificate
    assert isinstance(certificate, mmr.NoPathCertificate)
    assert 0.0 < 2.0 * certificate.gap_half_width_upper_m < certificate.formation_width_m
    assert certificate.gap_half_width_upper_m < 0.65  # half the 1.2 m door plus the grid's slack
    assert certificate.at.shape == (2,) and 2.4 <= certificate.at[0] <= 3.6 and 2.8 <= certificate.at[1] <= 3.2
    assert "every route from the start to the goal passes within" in str(info.value)
    assert f"{certificate.gap_half_width_upper_m:.3f} m" in info.value.reason
