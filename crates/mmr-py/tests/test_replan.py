"""mmr.Nmpc.replan / evade / holds / forget_plan and mmr.Evasion on case 1: a new global
plan from a mid-run state, the evasive stop's rigid translation, and the errors."""

import mmr
import numpy as np
import numpy.typing as npt
import pytest

FloatArray = npt.NDArray[np.float64]


@pytest.fixture(scope="module")
def case1_plan(case1: mmr.Scenario, case1_regions: mmr.FreeRegions) -> mmr.GlobalPlan:
    return mmr.plan(case1, case1_regions)


@pytest.fixture(scope="module")
def mid_run(
    case1: mmr.Scenario, case1_regions: mmr.FreeRegions, case1_plan: mmr.GlobalPlan
) -> tuple[float, FloatArray, FloatArray]:
    """`(t, pose, states)` of the closed loop of case 1 at t = 30 s (between the doors, past the
    first door it passes at about 19 s)."""
    sim = mmr.simulate(case1, case1_regions, case1_plan)
    k = int(np.searchsorted(sim.t, 30.0))
    return float(sim.t[k]), sim.poses[k], sim.states[k]


def test_replan_from_a_mid_run_state(
    case1: mmr.Scenario,
    case1_regions: mmr.FreeRegions,
    case1_plan: mmr.GlobalPlan,
    mid_run: tuple[float, FloatArray, FloatArray],
) -> None:
    t, pose, states = mid_run
    nmpc = mmr.Nmpc(case1, case1_regions, case1_plan)
    assert nmpc.reference_offset_s == 0.0 and nmpc.recovering is False and nmpc.stalled_since is None
    assert nmpc.plan.path_length_m == case1_plan.path_length_m
    # the formation lies in the plan's polygons: node 0 of the new plan is that formation
    assert nmpc.holds(pose, states)
    new = nmpc.replan(pose, states, t)
    assert isinstance(new, mmr.GlobalPlan) and new.path[0] == 0 and new.path[-1] == 1
    start, goal = new.nodes[new.path[0]], new.nodes[new.path[-1]]
    np.testing.assert_allclose(start.pose, pose, rtol=0, atol=1e-12)
    np.testing.assert_allclose(start.states, states, rtol=0, atol=1e-12)
    np.testing.assert_allclose(goal.pose[:2], case1.goal[:2], rtol=0, atol=1e-6)
    np.testing.assert_allclose(goal.pose, case1_plan.nodes[1].pose, rtol=0, atol=1e-9)
    np.testing.assert_allclose(new.waypoints[0], pose[:2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(new.reference.positions[0], pose[:2], rtol=0, atol=1e-9)
    assert 0.0 < new.path_length_m < case1_plan.path_length_m
    # the planner follows the new plan, its reference starting at t
    assert nmpc.plan.path_length_m == new.path_length_m and nmpc.plan.path == new.path
    assert nmpc.reference_offset_s == t and nmpc.previous is None
    obstacles = [(o.position_at(t), o.velocity_at(t), o.radius) for o in case1.dynamic_obstacles]
    h = nmpc.step(pose, states, obstacles, t)
    assert h.usable and h.t0 == t
    np.testing.assert_allclose(h.poses[0], pose, rtol=0, atol=1e-12)
    assert max(h.regions) < len(new.path_regions)


def test_failed_replan_raises_and_keeps_the_planner(
    case1: mmr.Scenario, case1_regions: mmr.FreeRegions, case1_plan: mmr.GlobalPlan
) -> None:
    nmpc = mmr.Nmpc(case1, case1_regions, case1_plan)
    start = case1_plan.nodes[0]
    pose = start.pose.copy()
    pose[0] = np.nan
    with pytest.raises(mmr.FormationError) as info:
        nmpc.replan(pose, start.states, 1.0)
    assert (info.value.kind, info.value.field) == ("non_finite", "pose[0]") and "not finite" in str(info.value)
    states = start.states.copy()
    states[1, 3] = np.inf
    with pytest.raises(mmr.FormationError) as info:
        nmpc.replan(start.pose, states, 1.0)
    assert (info.value.kind, info.value.field) == ("non_finite", "states[1, 3]")
    with pytest.raises(ValueError, match="`t`"):
        nmpc.replan(start.pose, start.states, float("nan"))
    with pytest.raises(ValueError, match="states"):
        nmpc.replan(start.pose, start.states[:2], 1.0)
    # the formation moved onto a shelf: no start formation there
    shift = np.array([6.0, 1.5]) - start.pose[:2]
    pose, states = start.pose.copy(), start.states.copy()
    pose[:2] += shift
    states[:, :2] += shift
    assert not nmpc.holds(pose, states)
    with pytest.raises(mmr.PlanningError) as planning:
        nmpc.replan(pose, states, 1.0)
    assert planning.value.kind == "endpoint_infeasible" and planning.value.certificate is None
    # the planner is the one it was
    assert nmpc.plan.path_length_m == case1_plan.path_length_m and nmpc.reference_offset_s == 0.0
    assert nmpc.step(start.pose, start.states, [], 0.0).usable


def test_evade_an_obstacle_heading_at_the_formation(
    case1: mmr.Scenario, case1_regions: mmr.FreeRegions, case1_plan: mmr.GlobalPlan, model: mmr.FormationModel
) -> None:
    nmpc = mmr.Nmpc(case1, case1_regions, case1_plan)
    start = case1_plan.nodes[0]
    ne, tc = nmpc.execution_steps, nmpc.tc
    assert nmpc.step(start.pose, start.states, [], 0.0).usable and nmpc.previous is not None
    # 2 m to the right of the object centre, at 0.4 m/s straight at it
    position, velocity, radius = start.pose[:2] + [2.0, 0.0], np.array([-0.4, 0.0]), 0.25
    evasion = nmpc.evade(0.0, start.pose, start.states, [(position, velocity, radius)])
    assert isinstance(evasion, mmr.Evasion) and len(evasion) == ne and evasion.evading
    assert evasion.t0 == 0.0
    np.testing.assert_allclose(evasion.t, np.arange(ne + 1) * tc)
    n = case1.n_robots
    assert evasion.poses.shape == (ne + 1, 3) and evasion.states.shape == (ne + 1, n, 6)
    assert evasion.controls.shape == (ne, n, 6) and evasion.velocity.shape == (2,)
    v = evasion.velocity
    assert np.linalg.norm(v) > 0.0
    lower, upper = model.input_bounds[:2, 0], model.input_bounds[:2, 1]
    assert np.all(v >= lower - 1e-12) and np.all(v <= upper + 1e-12)
    np.testing.assert_allclose(
        evasion.controls, np.broadcast_to([v[0], v[1], 0.0, 0.0, 0.0, 0.0], (ne, n, 6)), rtol=0, atol=0
    )
    # a rigid translation at v: base-to-object offsets, headings and arms unchanged
    np.testing.assert_array_equal(evasion.poses[0], start.pose)
    np.testing.assert_array_equal(evasion.states[0], start.states)
    np.testing.assert_allclose(evasion.poses[:, :2], start.pose[:2] + np.outer(evasion.t, v), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(evasion.poses[:, 2], start.pose[2])
    offsets = evasion.states[:, :, :2] - evasion.poses[:, None, :2]
    np.testing.assert_allclose(offsets, np.broadcast_to(offsets[0], offsets.shape), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(evasion.states[:, :, 2:], np.broadcast_to(start.states[:, 2:], (ne + 1, n, 4)))
    assert max(model.grasp_residual(evasion.poses[k], evasion.states[k]) for k in range(ne + 1)) < 1e-9
    # holding still lets it come within d_safe,dyn; the evasion keeps it further away
    assert evasion.hold_slack_m < 0.0 and evasion.dynamic_slack_m > evasion.hold_slack_m
    # an escape under way that scores within a centimetre of the best is kept; one that
    # runs into the obstacle is not
    kept = nmpc.evade(0.0, start.pose, start.states, [(position, velocity, radius)], previous_velocity=(v[0], v[1]))
    np.testing.assert_array_equal(kept.velocity, v)
    towards = nmpc.evade(0.0, start.pose, start.states, [(position, velocity, radius)], previous_velocity=(0.3, 0.0))
    assert not np.array_equal(towards.velocity, [0.3, 0.0]) and towards.dynamic_slack_m >= kept.dynamic_slack_m - 1e-2
    with pytest.raises(mmr.InputError, match="previous_velocity"):
        nmpc.evade(0.0, start.pose, start.states, [(position, velocity, radius)], previous_velocity=(np.nan, 0.0))
    # the rest of an escape under way: executed for ne steps, its continuation is scored
    # too, and the executed states stop where it holds
    assert evasion.move_s >= ne * tc
    rest = nmpc.evade(
        0.0,
        start.pose,
        start.states,
        [(position, velocity, radius)],
        previous_velocity=(v[0], v[1]),
        previous_move_s=tc,
    )
    if rest.move_s < ne * tc:
        # the continuation won: it moves for tc and then holds
        np.testing.assert_array_equal(rest.velocity, v)
        assert rest.move_s == pytest.approx(tc)
        np.testing.assert_allclose(rest.poses[1:], np.broadcast_to(rest.poses[1], rest.poses[1:].shape), atol=1e-12)
    else:
        np.testing.assert_allclose(rest.poses[:, :2], start.pose[:2] + np.outer(rest.t, rest.velocity), atol=1e-12)
    for bad in (0.0, -1.0, np.inf, np.nan):
        with pytest.raises(mmr.InputError, match="previous_move_s"):
            nmpc.evade(
                0.0,
                start.pose,
                start.states,
                [(position, velocity, radius)],
                previous_velocity=(v[0], v[1]),
                previous_move_s=bad,
            )
    held_poses, held_states = nmpc.stop(start.pose, start.states)

    def closest(poses: FloatArray, states: FloatArray) -> float:
        """Smallest distance of the object and base centres to the predicted obstacle."""
        centres = np.concatenate([poses[:, None, :2], states[:, :, :2]], axis=1)
        predicted = position + np.outer(np.arange(len(poses)) * tc, velocity)
        return float(np.min(np.linalg.norm(centres - predicted[:, None, :], axis=2)))

    assert closest(evasion.poses, evasion.states) > closest(held_poses, held_states) + 0.1
    # executed: the shifted plan is no warm start any more
    nmpc.forget_plan()
    assert nmpc.previous is None


def test_evade_holds_still_when_nothing_approaches(
    case1_regions: mmr.FreeRegions, case1: mmr.Scenario, case1_plan: mmr.GlobalPlan
) -> None:
    nmpc = mmr.Nmpc(case1, case1_regions, case1_plan)
    start = case1_plan.nodes[0]
    far_away = [(start.pose[:2] + [4.0, 4.0], np.array([0.1, 0.1]), 0.25)]
    for obstacles in (None, [], far_away):
        evasion = nmpc.evade(3.0, start.pose, start.states, obstacles, steps=5)
        assert len(evasion) == 5 and not evasion.evading
        np.testing.assert_array_equal(evasion.velocity, [0.0, 0.0])
        np.testing.assert_array_equal(evasion.controls, np.zeros((5, case1.n_robots, 6)))
        np.testing.assert_array_equal(evasion.states, np.broadcast_to(start.states, evasion.states.shape))
        np.testing.assert_allclose(evasion.t, 3.0 + np.arange(6) * nmpc.tc)
        assert evasion.hold_slack_m >= 0.0 and evasion.dynamic_slack_m == evasion.hold_slack_m
    assert nmpc.evade(0.0, start.pose, start.states).hold_slack_m == np.inf


def test_evade_and_holds_reject_bad_input(
    case1: mmr.Scenario, case1_regions: mmr.FreeRegions, case1_plan: mmr.GlobalPlan
) -> None:
    nmpc = mmr.Nmpc(case1, case1_regions, case1_plan)
    start = case1_plan.nodes[0]
    states = start.states.copy()
    states[0, 0] = np.nan
    with pytest.raises(mmr.SolverError) as info:
        nmpc.evade(0.0, start.pose, states)
    assert info.value.kind == "non_finite_input"
    with pytest.raises(mmr.SolverError) as info:
        nmpc.evade(0.0, start.pose, start.states, [(start.pose[:2], [np.nan, 0.0], 0.2)])
    assert info.value.kind == "non_finite_input" and info.value.reason is not None and "obstacle" in info.value.reason
    with pytest.raises(ValueError, match="obstacles"):
        nmpc.evade(0.0, start.pose, start.states, [(1.0, 2.0)])
    with pytest.raises(ValueError, match="pose"):
        nmpc.evade(0.0, start.pose[:2], start.states)
    assert nmpc.holds(start.pose, start.states) and not nmpc.holds(start.pose, states)
