"""mmr.adapters: the frame helpers, the simulated plant and the receding-horizon runner
on hardware_2mmr (goal with the grasp kept, fallback, stale measurement, lost robot,
watchdog)."""

import json
import subprocess
import threading
import time
from pathlib import Path
from typing import Any

import mmr
import numpy as np
import numpy.typing as npt
import pytest
from conftest import SCENARIOS, cli_command
from mmr.adapters import (
    FakeClock,
    FormationMeasurement,
    RunLog,
    Runner,
    RunnerConfig,
    SimulatedAdapter,
    integrate_twist,
    object_pose_from_robots,
    world_to_body,
)

Setup = tuple[mmr.Scenario, mmr.FreeRegions, mmr.GlobalPlan]


@pytest.fixture(scope="module")
def hw() -> Setup:
    scenario = mmr.Scenario.from_file(SCENARIOS / "hardware_2mmr.yaml")
    regions = mmr.decompose(scenario)
    return scenario, regions, mmr.plan(scenario, regions)


def drive(
    setup: Setup, planner: Any = None, config: RunnerConfig | None = None, **adapter_options: Any
) -> tuple[RunLog, SimulatedAdapter, FakeClock]:
    scenario, regions, plan = setup
    clock = FakeClock()
    adapter = SimulatedAdapter(clock, plan.nodes[0].states, scenario.dynamic_obstacles, **adapter_options)
    nmpc = planner if planner is not None else mmr.Nmpc(scenario, regions, plan)
    runner = Runner(scenario, nmpc, adapter, clock, config, reference_duration_s=plan.reference.duration_s)
    return runner.run(plan.nodes[0].states), adapter, clock


def test_twist_conversion_is_exact() -> None:
    rng = np.random.default_rng(1)
    u = rng.normal(size=(4, 3))
    phi = rng.uniform(-3, 3, size=4)
    dt = 0.25
    moved = integrate_twist(np.column_stack([np.zeros((4, 2)), phi]), world_to_body(u, phi, dt), dt)
    np.testing.assert_allclose(moved[:, :2], u[:, :2] * dt, atol=1e-14)
    np.testing.assert_allclose(moved[:, 2], phi + u[:, 2] * dt, atol=1e-14)
    # no rotation: a plain rotation into the body frame
    np.testing.assert_allclose(world_to_body([[1.0, 0.0, 0.0]], [np.pi / 2], dt), [[0.0, -1.0, 0.0]], atol=1e-15)


def test_object_pose_from_robots(hw: Setup) -> None:
    scenario, _, plan = hw
    grasps = scenario.to_dict()["team"]["object"]["grasps"]
    model = mmr.FormationModel(scenario)
    for node in plan.nodes:
        pose = object_pose_from_robots(grasps, node.states, float(node.pose[2]))
        # exact up to the nodes' own grasp residual
        np.testing.assert_allclose(pose, node.pose, atol=1e-8)
        assert model.grasp_residual(pose, node.states) < 1e-8
    with pytest.raises(ValueError):
        object_pose_from_robots(grasps, plan.nodes[0].states[:1])


def test_runner_reaches_the_goal_with_the_grasp_kept(hw: Setup) -> None:
    scenario, regions, plan = hw
    started = time.perf_counter()
    # no settling, so that the planner's time is the plant's from the first tick
    log, adapter, clock = drive(hw, config=RunnerConfig(settle_s=0.0))
    elapsed = time.perf_counter() - started
    print(f"hardware_2mmr via the runner: {elapsed:.2f} s wall, {log.t[-1]:.2f} s run, {len(log.horizons)} horizons")
    assert log.outcome == "reached_goal", log.reason
    assert np.linalg.norm(log.poses[-1, :2] - scenario.goal[:2]) <= scenario.goal_tolerance_m
    assert np.max(log.grasp_residuals) < 1e-3
    assert {h["executed"] for h in log.horizons} == {"plan"}
    n = scenario.n_robots
    assert log.states.shape == (len(log.t), n, 6) and log.twists.shape == (len(log.t), n, 3)
    # without noise or delay the runner reproduces the core's closed loop; not bit for
    # bit: the core's plant carries the planned object pose, the runner derives it from
    # the robots (differences of the grasp residual's size, ~1e-9, which the SQP's
    # tolerances turn into ~1e-7)
    sim = mmr.simulate(scenario, regions, plan)
    assert len(log.t) == len(sim)
    np.testing.assert_allclose(log.states, sim.states, atol=1e-5)
    assert adapter.stops >= 1 and not np.any(adapter.true_states - log.states[-1] > 1e-9)


def test_runner_with_noise_delay_and_a_faster_control_rate(hw: Setup) -> None:
    scenario, _, _ = hw
    config = RunnerConfig(control_period_s=0.125)
    log, adapter, _ = drive(hw, config=config, noise_std=[2e-4, 2e-4, 1e-3, 1e-3, 2e-4, 0.0], delay_s=0.05, seed=3)
    assert log.outcome == "reached_goal", log.reason
    assert np.median(np.diff(log.t)) == pytest.approx(0.125)
    # the noise enters the measured grasp residual; the true team stays in formation
    assert np.max(log.grasp_residuals) < 5e-3


def test_stale_measurement_stops(hw: Setup) -> None:
    scenario, regions, plan = hw
    clock = FakeClock()
    adapter = SimulatedAdapter(clock, plan.nodes[0].states, scenario.dynamic_obstacles)
    nmpc = mmr.Nmpc(scenario, regions, plan)

    original = adapter.read_state

    def read_state() -> FormationMeasurement:
        if clock.now() >= 3.0:
            adapter.freeze_measurements()
        return original()

    adapter.read_state = read_state  # type: ignore[method-assign]
    log = Runner(scenario, nmpc, adapter, clock, RunnerConfig(stale_after_s=0.4)).run()
    assert log.outcome == "stale_measurement", log.reason
    # planner time = clock time - settle_s
    assert 3.0 < log.t[-1] + RunnerConfig().settle_s + 0.25 <= 3.75
    # stopped: the bases do not move any more
    x = adapter.true_states
    clock.advance(5.0)
    np.testing.assert_array_equal(adapter.true_states, x)


def test_lost_robot_stops(hw: Setup) -> None:
    scenario, regions, plan = hw
    clock = FakeClock()
    adapter = SimulatedAdapter(clock, plan.nodes[0].states, scenario.dynamic_obstacles)
    nmpc = mmr.Nmpc(scenario, regions, plan)
    original = adapter.read_state

    def read_state() -> FormationMeasurement:
        if clock.now() >= 2.5 and 1 not in adapter._lost:
            adapter.lose_robot(1)
        return original()

    adapter.read_state = read_state  # type: ignore[method-assign]
    log = Runner(scenario, nmpc, adapter, clock, RunnerConfig(stale_after_s=0.3)).run()
    assert log.outcome == "robot_lost" and "[1]" in log.reason
    assert adapter.stops >= 1


class FailedHorizon:
    """A non-usable horizon, as the planner reports one."""

    status = "failed"
    usable = False
    method = "interior_point"
    factorisations = 15
    solve_s = 0.0

    def __init__(self, states: npt.NDArray[np.float64]) -> None:
        self.states = states


class FailingAt:
    """An Nmpc whose horizons at the given times fail (the rest is the real planner)."""

    def __init__(self, nmpc: mmr.Nmpc, times: set[float]) -> None:
        self.nmpc, self.times = nmpc, times
        self.tc, self.execution_steps = nmpc.tc, nmpc.execution_steps

    @property
    def previous(self) -> mmr.Horizon | None:
        return self.nmpc.previous

    def step(self, pose: Any, states: Any, obstacles: Any = None, t: float = 0.0) -> Any:
        if round(t, 6) in self.times:
            return FailedHorizon(np.full((self.nmpc.horizon_steps + 1, self.nmpc.n_robots, 6), np.nan))
        return self.nmpc.step(pose, states, obstacles, t)

    def fallback_tail(self, *args: Any, **kwargs: Any) -> Any:
        return self.nmpc.fallback_tail(*args, **kwargs)

    def grasp_residual(self, pose: Any, states: Any) -> float:
        return self.nmpc.grasp_residual(pose, states)


def test_failed_horizons_follow_the_fallback(hw: Setup) -> None:
    scenario, regions, plan = hw
    planner = FailingAt(mmr.Nmpc(scenario, regions, plan), {2.0, 4.0, 6.0})
    log, _, _ = drive(hw, planner=planner)
    executed = [(h["t"], h["status"], h["executed"]) for h in log.horizons[:5]]
    # the first horizon (t = 0, 24 steps) still covers 2..4 s and 4..6 s, not 6..8 s
    assert executed == [
        (0.0, "converged", "plan"),
        (2.0, "failed", "tail"),
        (4.0, "failed", "tail"),
        (6.0, "failed", "stop"),
        (8.0, "converged", "plan"),
    ]
    # the stop held the team still for Te; the tails moved it along the first plan
    k6, k8 = (int(np.searchsorted(log.t, t)) for t in (6.0, 8.0))
    np.testing.assert_allclose(
        log.states[k6 : k8 + 1], np.broadcast_to(log.states[k6], log.states[k6 : k8 + 1].shape), atol=1e-12
    )
    assert np.all(log.twists[k6:k8] == 0.0) and np.any(log.twists[:k6] != 0.0)
    assert log.outcome == "reached_goal", log.reason
    assert np.max(log.grasp_residuals) < 1e-3


def test_too_many_failed_horizons_stop(hw: Setup) -> None:
    scenario, regions, plan = hw
    planner = FailingAt(mmr.Nmpc(scenario, regions, plan), {2.0 * i for i in range(1, 10)})
    log, adapter, _ = drive(hw, planner=planner, config=RunnerConfig(max_failed_horizons=3))
    assert log.outcome == "stopped" and [h["executed"] for h in log.horizons] == ["plan", "tail", "tail", "stop"]
    assert adapter.stops >= 1


def test_watchdog_stops_a_stalled_loop(hw: Setup) -> None:
    scenario, regions, plan = hw
    clock = FakeClock()
    adapter = SimulatedAdapter(clock, plan.nodes[0].states, scenario.dynamic_obstacles, command_timeout_s=0.5)
    original = adapter.read_obstacles
    stalled: list[float] = []

    def read_obstacles() -> Any:
        if clock.now() >= 4.0 and not stalled:
            stalled.append(clock.now())
            clock.advance(1.5)  # the obstacle tracker blocks for 1.5 s
        return original()

    adapter.read_obstacles = read_obstacles  # type: ignore[method-assign]
    log = Runner(
        scenario, mmr.Nmpc(scenario, regions, plan), adapter, clock, RunnerConfig(watchdog_s=1.0, stale_after_s=2.0)
    ).run()
    assert log.outcome == "watchdog" and log.t[-1] == pytest.approx(4.0)
    # the robot-side timeout stopped the bases during the stall already
    assert adapter.stops >= 1


def test_bad_control_period(hw: Setup) -> None:
    scenario, regions, plan = hw
    with pytest.raises(ValueError, match="divide"):
        Runner(
            scenario,
            mmr.Nmpc(scenario, regions, plan),
            SimulatedAdapter(FakeClock(), plan.nodes[0].states),
            FakeClock(),
            RunnerConfig(control_period_s=0.1),
        )


def test_a_noisy_simulated_adapter_run_renders_the_true_team(hw: Setup, tmp_path: Path) -> None:
    scenario, regions, plan = hw
    log, _, _ = drive(hw, noise_std=5e-3, delay_s=0.05, seed=11, scenario=scenario)
    assert log.outcome == "reached_goal", log.reason
    data = log.to_run_dict(scenario, regions, plan)
    assert data["format"] == "mmr-run/1" and data["outcome"] == "reached_goal"
    assert len(data["steps"]) == len(log.t) == len(log.truth)
    # every step is the adapter's truth, not the noisy measurement
    truth = np.array([s.states for s in log.truth if s is not None])
    drawn = np.array([s["robots"] for s in data["steps"]])
    np.testing.assert_array_equal(drawn, truth)
    assert np.max(np.abs(drawn[:, :, :2] - log.states[:, :, :2])) > 2e-3
    poses = np.array([s["object"] for s in data["steps"]])
    np.testing.assert_array_equal(poses, np.array([s.object_pose for s in log.truth if s is not None]))
    assert data["summary"]["max_true_grasp_error"] == pytest.approx(float(np.max(log.true_grasp_errors)))
    assert data["summary"]["collisions"] == 0
    files = mmr.render(data, tmp_path / "py", gif=False)
    names = {f.name for f in files}
    assert {"grasp_error.svg", "margins.svg", "viewer.html"} <= names
    # the grasp error of the true team under noise and delay is millimetres, and its
    # figure says so (not round-off, not metres)
    assert 1e-4 < data["summary"]["max_true_grasp_error"] < 2e-2
    svg = (tmp_path / "py" / "grasp_error.svg").read_text()
    assert "error (mm)" in svg and "round-off" not in svg
    # written as JSON it is a run.json for `mmr render`
    (tmp_path / "run.json").write_text(json.dumps(data))
    done = subprocess.run(
        [*cli_command(), "render", str(tmp_path / "run.json"), "--out", str(tmp_path / "cli"), "--no-gif"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    # an outcome no run can have is refused, naming the field
    with pytest.raises(mmr.InputError, match="outcome"):
        mmr.render({**data, "outcome": "exploded"}, tmp_path / "bad", gif=False)


class CommandsDuringSolve:
    """An Nmpc whose solves in a worker thread end only once every command before their
    replanning instant has been sent (`settle` ticks, then one per control period `dc`): a
    solve that held those commands back would never end (it gives up after `patience_s`
    and says so). Solves in the runner's own thread run at once."""

    def __init__(
        self, nmpc: mmr.Nmpc, adapter: SimulatedAdapter, settle: int, dc: float, patience_s: float = 20.0
    ) -> None:
        self.nmpc, self.settle, self.dc, self.patience_s = nmpc, settle, dc, patience_s
        self.tc, self.execution_steps = nmpc.tc, nmpc.execution_steps
        self.sent = 0
        self.changed = threading.Condition()
        self.solves: list[tuple[float, str, bool]] = []  # (t, thread, the commands before t went out during it)
        original = adapter.send_base_twists

        def send_base_twists(twists: Any) -> None:
            original(twists)
            with self.changed:
                self.sent += 1
                self.changed.notify_all()

        adapter.send_base_twists = send_base_twists  # type: ignore[method-assign]

    @property
    def previous(self) -> mmr.Horizon | None:
        return self.nmpc.previous

    def step(self, pose: Any, states: Any, obstacles: Any = None, t: float = 0.0) -> Any:
        if threading.current_thread() is threading.main_thread():
            self.solves.append((round(t, 6), "runner", False))
            return self.nmpc.step(pose, states, obstacles, t)
        before = self.settle + round(t / self.dc)  # the commands of the ticks before t
        with self.changed:
            went_out = self.changed.wait_for(lambda: self.sent >= before, timeout=self.patience_s)
        self.solves.append((round(t, 6), "worker", went_out))
        return self.nmpc.step(pose, states, obstacles, t)

    def fallback_tail(self, *args: Any, **kwargs: Any) -> Any:
        return self.nmpc.fallback_tail(*args, **kwargs)

    def grasp_residual(self, pose: Any, states: Any) -> float:
        return self.nmpc.grasp_residual(pose, states)


def test_solving_ahead_keeps_the_commands_going(hw: Setup) -> None:
    scenario, regions, plan = hw
    clock = FakeClock()
    adapter = SimulatedAdapter(clock, plan.nodes[0].states, scenario.dynamic_obstacles)
    # Tc = 0.25 s: a lead of two control periods, after the default settling second
    config = RunnerConfig(solve_ahead_s=0.5)
    planner = CommandsDuringSolve(mmr.Nmpc(scenario, regions, plan), adapter, settle=4, dc=0.25)
    log = Runner(scenario, planner, adapter, clock, config, reference_duration_s=plan.reference.duration_s).run(
        plan.nodes[0].states
    )
    assert log.outcome == "reached_goal", log.reason
    assert len(planner.solves) == len(log.horizons) >= 5
    # the first horizon is solved at its instant (no plan to predict from yet), every later
    # one in the worker while the commands before its instant went out
    assert planner.solves[0] == (0.0, "runner", False)
    assert all(thread == "worker" and went_out for _, thread, went_out in planner.solves[1:]), planner.solves
    # each taken at its own replanning instant, every Te = 2 s
    assert [h["t"] for h in log.horizons] == pytest.approx([2.0 * i for i in range(len(log.horizons))])
    assert [s[0] for s in planner.solves] == pytest.approx([h["t"] for h in log.horizons])
    assert all(h["executed"] == "plan" for h in log.horizons)
    assert np.max(log.grasp_residuals) < 1e-3
    # without the worker the same planner's solves all run in the runner's thread
    synchronous = CommandsDuringSolve(mmr.Nmpc(scenario, regions, plan), adapter, settle=4, dc=0.25)
    drive(hw, planner=synchronous)
    assert {thread for _, thread, _ in synchronous.solves} == {"runner"}


def test_bad_solve_ahead(hw: Setup) -> None:
    scenario, regions, plan = hw
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="solve_ahead_s"):
            Runner(
                scenario,
                mmr.Nmpc(scenario, regions, plan),
                SimulatedAdapter(FakeClock(), plan.nodes[0].states),
                FakeClock(),
                RunnerConfig(solve_ahead_s=bad),
            )
