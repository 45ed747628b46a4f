"""State estimation on the hardware path: the grasp projection, the filter and its delay
measurement, the formation feedback, the true-state checks of the simulated adapter, and
the runner under noise and delay (properties, no timings)."""

import math

import mmr
import numpy as np
import pytest
from conftest import SCENARIOS
from mmr.adapters import FakeClock, RunLog, Runner, RunnerConfig, SimulatedAdapter

Setup = tuple[mmr.Scenario, mmr.FreeRegions, mmr.GlobalPlan]


@pytest.fixture(scope="module")
def hw() -> Setup:
    scenario = mmr.Scenario.from_file(SCENARIOS / "hardware_2mmr.yaml")
    regions = mmr.decompose(scenario)
    return scenario, regions, mmr.plan(scenario, regions)


@pytest.fixture(scope="module")
def case1() -> mmr.Scenario:
    return mmr.Scenario.from_file(SCENARIOS / "case1.yaml")


def test_projection_holds_the_grasp_and_beats_the_raw_measurement(case1: mmr.Scenario) -> None:
    model = mmr.FormationModel(case1)
    estimator = mmr.FormationEstimator(case1, [5e-3] * 6, [1e-3] * 6)
    n = case1.n_robots
    pose, truth = model.from_object_pose([2.0, 1.5, 0.4], np.tile([0.3, 0.15, 0.1], (n, 1)))
    rng = np.random.default_rng(5)
    raw, fused = 0.0, 0.0
    for _ in range(200):
        noisy = truth + rng.normal(0.0, 5e-3, truth.shape)
        p, states, cov = estimator.project(noisy, [5e-3] * 6)
        assert model.grasp_residual(p, states) < 1e-9
        assert cov.shape == (3 + 3 * n, 3 + 3 * n) and np.all(np.diag(cov) > 0) and np.allclose(cov, cov.T)
        raw += float(np.sum((noisy - truth) ** 2))
        fused += float(np.sum((states - truth) ** 2))
    assert fused < 0.8 * raw
    # a consistent formation projects onto itself
    p, states, _ = estimator.project(truth, [1e-3] * 6)
    np.testing.assert_allclose(states, truth, atol=1e-9)
    np.testing.assert_allclose(p, pose, atol=1e-9)


def test_filter_averages_the_noise_and_measures_the_delay(hw: Setup) -> None:
    scenario = hw[0]
    n = scenario.n_robots
    estimator = mmr.FormationEstimator(scenario, [1e-2] * 6, [1e-3] * 6, [0.01 * k for k in range(21)])
    rng = np.random.default_rng(2)
    dt, delay = 0.05, 0.1
    x = np.zeros((n, 6))
    sent: list[tuple[float, np.ndarray]] = []
    raw, fused = 0.0, 0.0
    for k in range(600):
        t = k * dt
        active = [r for s, r in sent if s + delay <= t - dt + 1e-12]
        if active:
            x = x + active[-1] * dt
        noisy = x + rng.normal(0.0, 1e-2, x.shape)
        estimator.measure(t, noisy)
        if k > 100:
            mean, var = estimator.predict(t)
            assert np.all(var > 0)
            raw += float(np.sum((noisy - x) ** 2))
            fused += float(np.sum((mean - x) ** 2))
        v = 0.1 if (k // 20) % 2 else -0.1
        rates = np.tile([v, -v, 0.5 * v, 0.1 * v, 0.05 * v, 0.0], (n, 1))
        estimator.command(t, rates)
        sent.append((t, rates))
    assert fused < 0.25 * raw
    assert abs(estimator.delay - delay) <= 0.0101


def test_estimator_errors_are_typed(hw: Setup) -> None:
    scenario = hw[0]
    estimator = mmr.FormationEstimator(scenario, [1e-2] * 6, [1e-3] * 6)
    with pytest.raises(mmr.SolverError):
        _ = estimator.delay
    with pytest.raises(mmr.InputError):
        estimator.measure(0.0, np.zeros((3, 6)))
    with pytest.raises(mmr.InputError):
        estimator.measure(math.nan, np.zeros((2, 6)))
    estimator.measure(1.0, np.zeros((2, 6)))
    with pytest.raises(mmr.InputError):
        estimator.measure(0.5, np.zeros((2, 6)))
    with pytest.raises(mmr.InputError):
        estimator.project(np.zeros((2, 6)), [0.0] * 6)
    with pytest.raises(mmr.InputError):
        mmr.FormationEstimator(scenario, [-1.0] * 6, [1e-3] * 6)
    with pytest.raises(mmr.InputError):
        mmr.FormationEstimator(scenario, [1e-2] * 6, [1e-3] * 6, [-0.1])


def test_feedback_is_within_limits_and_never_overshoots(hw: Setup) -> None:
    bounds = mmr.FormationModel(hw[0]).input_bounds
    lo, hi = bounds[:, 0], bounds[:, 1]
    rng = np.random.default_rng(8)
    dt, tau = 0.25, 0.5
    for _ in range(200):
        ff = rng.uniform(lo, hi, size=(2, 6))
        target = rng.normal(0.0, 0.3, size=(2, 6))
        predicted = rng.normal(0.0, 0.3, size=(2, 6))
        band = rng.uniform(0.0, 0.05, size=(2, 6))
        u = mmr.feedback_rates(ff, target, predicted, band, tau, lo, hi)
        assert np.all(u >= lo) and np.all(u <= hi)
        error = (target - predicted + np.pi) % (2 * np.pi) - np.pi
        error[:, [0, 1, 4]] = (target - predicted)[:, [0, 1, 4]]
        correction = (u - ff) * dt
        assert np.all(correction * error >= -1e-15) and np.all(np.abs(correction) <= np.abs(error) + 1e-15)
        # within the deadband: the feed-forward alone
        np.testing.assert_array_equal(mmr.feedback_rates(ff, predicted + 0.5 * band, predicted, band, tau, lo, hi), ff)
    with pytest.raises(mmr.InputError):
        mmr.feedback_rates(ff, target, predicted, band, math.nan, lo, hi)


def test_collision_margins_on_true_states(hw: Setup) -> None:
    scenario, _, plan = hw
    node = plan.nodes[0]
    static_m, dynamic_m = mmr.collision_margins(scenario, node.pose, node.states, 0.0)
    assert static_m > 0 and dynamic_m > 0
    # the formation moved into the first box (1.6..2.4 x 1.5..2.1) collides
    shift = np.array([2.0, 1.8]) - node.pose[:2]
    states = node.states.copy()
    states[:, :2] += shift
    pose = node.pose.copy()
    pose[:2] += shift
    assert mmr.collision_margins(scenario, pose, states, 0.0)[0] <= 0.0
    # an obstacle on the formation: a dynamic collision at the time it gets there
    start = np.asarray(scenario.dynamic_obstacles[0].position)
    velocity = np.asarray(scenario.dynamic_obstacles[0].velocity)
    t = 10.0
    shift = start + velocity * t - node.pose[:2]
    states = node.states.copy()
    states[:, :2] += shift
    pose = node.pose.copy()
    pose[:2] += shift
    assert mmr.collision_margins(scenario, pose, states, t)[1] <= 0.0


def drive(setup: Setup, noise: float, delay: float, seed: int, config: RunnerConfig) -> RunLog:
    scenario, regions, plan = setup
    clock = FakeClock()
    origin = config.settle_s if config.estimate else 0.0
    adapter = SimulatedAdapter(
        clock,
        plan.nodes[0].states,
        scenario.dynamic_obstacles,
        delay_s=delay,
        noise_std=noise,
        seed=seed,
        t_origin=origin,
        scenario=scenario,
    )
    runner = Runner(
        scenario,
        mmr.Nmpc(scenario, regions, plan),
        adapter,
        clock,
        config,
        reference_duration_s=plan.reference.duration_s,
    )
    return runner.run(plan.nodes[0].states)


def test_noisy_delayed_run_keeps_the_true_grasp(hw: Setup) -> None:
    for seed in range(3):
        log = drive(hw, 5e-3, 0.05, seed, RunnerConfig())
        assert log.outcome == "reached_goal", log.reason
        assert log.collisions == 0 and np.all(np.isfinite(log.true_grasp_errors))
        # the true grasp error stays below the measurement noise itself
        assert np.max(log.true_grasp_errors) < 5e-3
        # the measured delay
        assert abs(log.delays[-1] - 0.05) <= 0.0101
        # the plan starts from a grasp-consistent estimate
        model = mmr.FormationModel(hw[0])
        assert max(model.grasp_residual(p, x) for p, x in zip(log.estimated_poses, log.estimated_states)) < 1e-9
        assert {"delay_s"} <= set(log.horizons[0])
        baseline = drive(hw, 5e-3, 0.05, seed, RunnerConfig(estimate=False))
        # planning from the raw measurement open loop: the noise is executed
        assert np.max(baseline.true_grasp_errors) > 2.0 * np.max(log.true_grasp_errors)
        assert len(baseline.estimated_poses) == 0


def test_obstacle_velocity_from_noisy_positions(hw: Setup) -> None:
    scenario, _, plan = hw
    clock = FakeClock()
    adapter = SimulatedAdapter(
        clock,
        plan.nodes[0].states,
        scenario.dynamic_obstacles,
        seed=4,
        obstacle_noise_std=0.02,
        obstacle_velocity=False,
    )
    assert np.all(np.isnan(adapter.read_obstacles()[0].velocity))
    f = mmr.ObstacleFilter(0.02)
    truth = np.asarray(scenario.dynamic_obstacles[0].velocity)
    for k in range(200):
        clock.sleep_until(0.1 * k)
        f.measure(clock.now(), np.array([o.position for o in adapter.read_obstacles()]))
    _, velocities, position_std, velocity_std = f.estimates()
    assert np.all(np.abs(velocities[0] - truth) < 3.0 * velocity_std[0] + 1e-3)
    assert position_std[0] < 0.02 and velocity_std[0] < 0.05
    with pytest.raises(mmr.InputError):
        f.measure(0.0, np.zeros((1, 2)))
    with pytest.raises(mmr.InputError):
        mmr.ObstacleFilter(0.0)
    # the runner on positions only: the estimated velocities keep the team clear
    regions = hw[1]
    clock = FakeClock()
    config = RunnerConfig(estimate_obstacle_velocity=True)
    adapter = SimulatedAdapter(
        clock,
        plan.nodes[0].states,
        scenario.dynamic_obstacles,
        delay_s=0.05,
        noise_std=5e-3,
        seed=1,
        t_origin=config.settle_s,
        scenario=scenario,
        obstacle_noise_std=0.02,
        obstacle_velocity=False,
    )
    log = Runner(
        scenario,
        mmr.Nmpc(scenario, regions, plan),
        adapter,
        clock,
        config,
        reference_duration_s=plan.reference.duration_s,
    ).run(plan.nodes[0].states)
    assert log.outcome == "reached_goal", log.reason
    assert log.collisions == 0 and np.max(log.true_grasp_errors) < 5e-3
