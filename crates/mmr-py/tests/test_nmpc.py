"""mmr.Nmpc / Horizon / ArmModel: shapes, statuses, the fallback and the error mapping,
on the (fast) hardware_2mmr scenario."""

import mmr
import numpy as np
import pytest
from conftest import SCENARIOS


@pytest.fixture(scope="module")
def hw() -> tuple[mmr.Scenario, mmr.FreeRegions, mmr.GlobalPlan]:
    scenario = mmr.Scenario.from_file(SCENARIOS / "hardware_2mmr.yaml")
    regions = mmr.decompose(scenario)
    return scenario, regions, mmr.plan(scenario, regions)


def test_step_shapes_and_status(hw: tuple[mmr.Scenario, mmr.FreeRegions, mmr.GlobalPlan]) -> None:
    scenario, regions, plan = hw
    nmpc = mmr.Nmpc(scenario, regions, plan)
    n, nh = scenario.n_robots, nmpc.horizon_steps
    assert nmpc.n_robots == n and nh == round(nmpc.th / nmpc.tc) and nmpc.execution_steps == round(nmpc.te / nmpc.tc)
    assert nmpc.obstacle_slots == len(scenario.dynamic_obstacles) and nmpc.previous is None
    start = plan.nodes[0]
    h = nmpc.step(start.pose, start.states, scenario.dynamic_obstacles, 0.0)
    assert h.status in ("converged", "feasible") and h.usable and len(h) == nh
    assert h.t.shape == (nh + 1,) and h.poses.shape == (nh + 1, 3)
    assert h.states.shape == (nh + 1, n, 6) and h.controls.shape == (nh, n, 6)
    np.testing.assert_allclose(h.t, np.arange(nh + 1) * nmpc.tc)
    np.testing.assert_allclose(h.poses[0], start.pose) and np.testing.assert_allclose(h.states[0], start.states)
    # the plant model q_dot = u: the controls are the state differences
    np.testing.assert_allclose(h.controls, np.diff(h.states, axis=0) / nmpc.tc, atol=1e-9)
    assert len(h.regions) == nh and h.factorisations >= 1 and h.solve_s > 0 and h.infeasibility <= 1e-6
    # the default interior-point method solves the first hardware horizon itself
    assert h.sqp_fallback is False and h.sqp_from_interior_point is False
    assert isinstance(h.active_constraints, int) and h.active_constraints >= 0
    assert isinstance(h.active_set_changes, int) and h.active_set_changes >= 0
    assert np.isfinite(h.objective) and h.solver_status == "converged" or h.status == "feasible"
    for k in range(nh + 1):
        assert nmpc.grasp_residual(h.poses[k], h.states[k]) < 1e-6
    previous = nmpc.previous
    assert previous is not None and previous.t0 == h.t0
    # tuples as obstacle estimates, and a warm-started second horizon at Te
    ne = nmpc.execution_steps
    obstacles = [(o.position_at(nmpc.te), o.velocity_at(nmpc.te), o.radius) for o in scenario.dynamic_obstacles]
    h2 = nmpc.step(h.poses[ne], h.states[ne], obstacles, nmpc.te)
    assert h2.usable and h2.t0 == nmpc.te


def test_fallback_tail_and_stop(hw: tuple[mmr.Scenario, mmr.FreeRegions, mmr.GlobalPlan]) -> None:
    scenario, regions, plan = hw
    nmpc = mmr.Nmpc(scenario, regions, plan)
    start = plan.nodes[0]
    h = nmpc.step(start.pose, start.states, [], 0.0)
    ne, tc = nmpc.execution_steps, nmpc.tc
    tail = nmpc.fallback_tail(h, ne * tc, h.poses[ne], h.states[ne], [])
    assert tail is not None
    poses, states = tail
    assert poses.shape == (ne + 1, 3) and states.shape == (ne + 1, scenario.n_robots, 6)
    np.testing.assert_array_equal(states, h.states[ne : 2 * ne + 1])
    # off the plan's state, off its time grid, or too far ahead: no tail
    assert nmpc.fallback_tail(h, ne * tc, h.poses[ne], h.states[ne] + 0.01, []) is None
    assert nmpc.fallback_tail(h, ne * tc + 0.1, h.poses[ne], h.states[ne], []) is None
    assert nmpc.fallback_tail(h, len(h) * tc, h.poses[-1], h.states[-1], []) is None
    # an obstacle on the formation invalidates the tail
    on_top = [(h.poses[ne, :2], np.zeros(2), 0.3)]
    assert nmpc.fallback_tail(h, ne * tc, h.poses[ne], h.states[ne], on_top) is None
    poses, states = nmpc.stop(start.pose, start.states, steps=3)
    assert poses.shape == (4, 3) and states.shape == (4, scenario.n_robots, 6)
    np.testing.assert_array_equal(states, np.broadcast_to(start.states, states.shape))


def test_bad_inputs(hw: tuple[mmr.Scenario, mmr.FreeRegions, mmr.GlobalPlan]) -> None:
    scenario, regions, plan = hw
    nmpc = mmr.Nmpc(scenario, regions, plan)
    start = plan.nodes[0]
    with pytest.raises(ValueError, match="states"):
        nmpc.step(start.pose, start.states[:1], [], 0.0)
    with pytest.raises(ValueError, match="obstacles"):
        nmpc.step(start.pose, start.states, [(1.0, 2.0)], 0.0)
    with pytest.raises(ValueError, match="pose"):
        mmr.Nmpc(scenario, regions, plan, pose=start.pose)
    states = start.states.copy()
    states[0, 0] = np.nan
    with pytest.raises(mmr.SolverError) as info:
        nmpc.step(start.pose, states, [], 0.0)
    assert info.value.kind == "non_finite_input" and info.value.reason is not None
    assert isinstance(info.value, mmr.MmrError)


def test_objects_of_another_scenario_are_refused(
    hw: tuple[mmr.Scenario, mmr.FreeRegions, mmr.GlobalPlan], case1: mmr.Scenario, case1_regions: mmr.FreeRegions
) -> None:
    # case 1's plan runs through region indices that hardware_2mmr's decomposition lacks:
    # refused by the scenario identity the regions and the plan carry (it used to index
    # past the regions)
    case1_plan = mmr.plan(case1, case1_regions)
    scenario, regions, plan = hw
    assert max(case1_plan.path_regions) >= len(regions)
    for call in (
        lambda: mmr.Nmpc(case1, regions, case1_plan),
        lambda: mmr.simulate(case1, regions, case1_plan),
        lambda: mmr.plan(case1, regions),
    ):
        with pytest.raises(mmr.ScenarioError) as info:
            call()
        assert info.value.kind == "mismatch" and info.value.field == "regions", info.value
        assert "computed for another scenario" in str(info.value)
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.Nmpc(scenario, regions, case1_plan)
    assert info.value.kind == "mismatch" and info.value.field == "plan"
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.simulate(case1, case1_regions, plan)
    assert info.value.kind == "mismatch" and info.value.field == "plan"


def test_arm_model_round_trip() -> None:
    sim, hw = mmr.ArmModel.paper_sim(), mmr.ArmModel.hardware()
    assert sim.wrist_roll_fixed is None and hw.wrist_roll_fixed == 0.0 and sim == mmr.ArmModel()
    lo, hi = sim.reach_at_height()
    assert lo == pytest.approx(0.025) and hi == pytest.approx(0.225)
    qf = sim.from_rpr(0.4, 0.12, -0.3)
    assert qf.shape == (5,) and qf[2] <= 0.0
    np.testing.assert_allclose(sim.to_rpr(qf), [0.4, 0.12, -0.3, mmr.DEFAULT_EE_HEIGHT_M], atol=1e-12)
    t = sim.forward(qf)
    assert t.shape == (4, 4) and t[2, 2] == pytest.approx(-1.0)  # gripper points down
    np.testing.assert_allclose(hw.to_rpr(hw.from_rpr(-0.2, 0.1, 0.0))[:3], [-0.2, 0.1, 0.0], atol=1e-12)
    with pytest.raises(mmr.FormationError) as info:
        hw.from_rpr(0.0, 0.1, 0.5)
    assert info.value.kind == "yaw_not_reachable"
    with pytest.raises(mmr.FormationError) as info:
        sim.from_rpr(0.0, 0.5, 0.0)
    assert info.value.kind == "out_of_reach"
    with pytest.raises(ValueError, match="qf"):
        sim.to_rpr([0.0, 1.0])
