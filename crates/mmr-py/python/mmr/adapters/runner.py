"""The receding-horizon runner: the paper's online loop on a real (or simulated) team.

Every ``Te`` it reads the measured formation, derives the object pose through the grasp
(:func:`~mmr.adapters.object_pose_from_robots`), calls :meth:`mmr.Nmpc.step` and streams
the first ``Te`` of the plan to the adapter at the control period (``Tc`` or a divisor
of it): body twists (:func:`~mmr.adapters.world_to_body` of the planned world-frame
velocities at the measured heading) and RPR arm targets with their velocities.

Safety rules, each ending the run with all robots stopped:

* a non-usable horizon (``status == "failed"``) is replaced by the planner's fallback:
  the still-valid tail of the last usable plan, or a controlled stop (zero commands);
  after ``max_failed_horizons`` replanning periods ``Te`` of consecutive failures the run
  ends as ``stopped``;
* a measurement older than ``stale_after_s`` (or none at all) ends it as
  ``stale_measurement``; a robot whose own stamp is that old as ``robot_lost``;
* the watchdog: more than ``watchdog_s`` between two commands (a stalled loop, a long
  solve, a blocked link) ends it as ``watchdog``;
* ``time_limit_s`` ends it as ``timeout``; the object centre within the goal tolerance
  as ``reached_goal``.

With :attr:`RunnerConfig.solve_ahead_s` each horizon after the first is solved that long
before its replanning instant in a worker thread, from the state the executed plan
reaches at the instant, so the commands do not wait for the solve.

A tick sent late (by more than a tenth of the period, e.g. after a long solve) re-anchors
the schedule: the following ticks keep the full period, so the planner's time falls
behind the clock by the accumulated latency rather than the plan being compressed.

Measured angles (``phi``, ``q1``, ``q3``) are unwrapped next to the previous measurement,
since the planner's grasp constraints are not wrapped.

State estimation (on by default, :attr:`RunnerConfig.estimate`), with
:class:`mmr.FormationEstimator`:

* every measurement is fused by a Kalman filter of the robots' states whose process model
  is the commands sent (so measurement noise is averaged out instead of being executed);
* the command delay is measured: the filter runs one hypothesis per candidate delay
  (:attr:`RunnerConfig.delays_s`) and takes the one its measurements surprise least;
* delay compensation: the plan starts from the state predicted, with the commands already
  sent, at the time its first command takes effect (``now + delay``), projected onto the
  grasp constraints (the most likely grasp-consistent formation: the NMPC starts from a
  formation that holds the grasp exactly); obstacle estimates are advanced by the delay
  at their velocity;
* obstacle velocities from positions (:attr:`RunnerConfig.estimate_obstacle_velocity`,
  off by default): a constant-velocity Kalman filter of the positions, each radius widened
  by a multiple of the standard deviation of the centre predicted ``Te`` ahead;
* formation feedback: at every control period each robot's rates are the plan's plus a
  correction of its predicted state toward its target in the plan
  (:func:`mmr.feedback_rates`, time constant :attr:`RunnerConfig.feedback_tau_s`), within
  the rate limits of the team, leaving alone only the part of an error that more
  measurements would still resolve (:attr:`RunnerConfig.feedback_deadband`); the plan's
  targets hold the grasp, so each robot's own deviation from it (which the plan cannot
  see) is driven out between replans.

With an adapter that knows the truth (:meth:`~mmr.adapters.Adapter.truth`, e.g. a
:class:`~mmr.adapters.SimulatedAdapter` given its scenario) the log records the true grasp
error and the true clearances at every tick.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from .. import FormationEstimator, FormationModel, FreeRegions, GlobalPlan, ObstacleFilter, Scenario, feedback_rates
from .base import (
    Adapter,
    Clock,
    FloatArray,
    MonotonicClock,
    ObstacleEstimate,
    PlanView,
    TruthSample,
    object_pose_from_robots,
    world_to_body,
    wrap_pi,
)

_ANGLES = [2, 3, 5]


class HorizonLike(Protocol):
    """What the runner reads of a horizon (:class:`mmr.Horizon`)."""

    @property
    def status(self) -> str:
        """``converged``, ``feasible`` or ``failed``."""

    @property
    def usable(self) -> bool:
        """Whether it may be executed."""

    @property
    def states(self) -> FloatArray:
        """Planned robot states ``(N+1, n, 6)``."""

    @property
    def poses(self) -> FloatArray:
        """Planned object poses ``(N+1, 3)``."""

    @property
    def method(self) -> str:
        """``interior_point`` or ``sqp``: the method whose solve gave the plan."""

    @property
    def factorisations(self) -> int:
        """Factorisations of the horizon's solves (Newton plus QP iterations)."""

    @property
    def solve_s(self) -> float:
        """Solve wall time (s)."""


class PlannerLike(Protocol):
    """What the runner uses of the planner (:class:`mmr.Nmpc`; a test may wrap it)."""

    @property
    def tc(self) -> float:
        """``Tc`` (s)."""

    @property
    def execution_steps(self) -> int:
        """``Te / Tc``."""

    @property
    def previous(self) -> Any:
        """The last usable horizon or ``None``."""

    def step(self, pose: npt.ArrayLike, states: npt.ArrayLike, obstacles: Any = None, t: float = 0.0) -> Any:
        """Plans one horizon."""

    def fallback_tail(
        self,
        previous: Any,
        t: float,
        pose: npt.ArrayLike,
        states: npt.ArrayLike,
        obstacles: Any = None,
        steps: int | None = None,
    ) -> tuple[FloatArray, FloatArray] | None:
        """The previous plan's valid tail or ``None``."""

    def grasp_residual(self, pose: npt.ArrayLike, states: npt.ArrayLike) -> float:
        """Grasp residual of a formation."""


@dataclass
class RunnerConfig:
    """Runner settings (``None``: taken from the scenario / planner)."""

    control_period_s: float | None = None
    """Command period (s); ``Tc / control_period_s`` must be an integer. Default ``Tc``."""
    stale_after_s: float = 0.5
    """Maximum age of a measurement (and of each robot's stamp) (s)."""
    watchdog_s: float = 1.0
    """Maximum time between two commands (s)."""
    time_limit_s: float | None = None
    """Run time limit (s); default the scenario's ``nmpc.time_limit_s`` or ``2 x`` the
    reference duration plus 60 s."""
    max_failed_horizons: int | None = None
    """Consecutive failed horizons before stopping, counted in replanning periods ``Te``
    (``rti`` mode, which replans every ``Tc``: this many times ``round(Te / Tc)``
    horizons, the same time); default the scenario's."""
    goal_tolerance_m: float | None = None
    """Arrival tolerance of the object centre (m); default the scenario's."""
    estimate: bool = True
    """Plan from the fused, grasp-consistent estimate (see the module docs); ``False``:
    from the raw measurement, open loop between replans (no feedback, no delay
    compensation)."""
    measurement_std: Sequence[float] | None = None
    """Measurement standard deviations of a robot row ``[x, y, phi, q1, q2, q3]`` (m,
    rad); default the adapter's :attr:`~mmr.adapters.Adapter.measurement_std`, else
    ``DEFAULT_MEASUREMENT_STD``. Entries are raised to at least ``1e-4``."""
    process_std: Sequence[float] = (3e-4, 3e-4, 3e-4, 3e-4, 3e-4, 3e-4)
    """How far the robots may stray from their commands, per square-root second
    (m/sqrt(s), rad/sqrt(s))."""
    delays_s: Sequence[float] | None = None
    """Candidate command delays (s) the filter measures among; default 0 to 0.3 s in
    steps of 10 ms; one value fixes the delay."""
    compensate_delay: bool = True
    """Plan and correct from the state predicted at the time the commands take effect."""
    feedback_tau_s: float | None = 0.3
    """Time constant of the formation feedback (s, at least the control period);
    ``None``: no feedback."""
    settle_s: float = 1.0
    """With estimation: the team holds still this long before the first plan, so that the
    first estimate averages ``settle_s / control_period_s`` measurements (a single noisy
    measurement would otherwise be planned from and corrected toward). The planner's
    time starts at the end of it (the settling ticks are logged at negative times)."""
    estimate_obstacle_velocity: bool = False
    """For adapters that see obstacle positions only: the obstacles' velocities (and
    positions) come from a constant-velocity Kalman filter (:class:`mmr.ObstacleFilter`)
    of the positions read at every tick, and each radius is widened by
    ``obstacle_widening`` standard deviations of the centre predicted ``Te`` ahead
    (``sqrt(sigma_p^2 + (sigma_v Te)^2)``: until the next replan refreshes it)."""
    obstacle_position_std: float = 0.02
    """Position noise of the obstacle estimates (m), for that filter."""
    obstacle_widening: float = 2.0
    """Radius widening in standard deviations of the predicted obstacle centre."""
    solve_ahead_s: float | None = None
    """Solve each horizon ahead of time: this long (s; rounded up to control periods,
    within ``[1, Te / period - 1]`` of them) before its replanning instant, in a worker
    thread, from the state the executed plan reaches at that instant (its poses and states
    there) and the obstacles predicted to then; the commands go on meanwhile and the
    solved horizon is taken at the instant, waiting only for a solve longer than the lead.
    After a stop (no plan to predict from) the next horizon is solved at its instant.
    ``None``: every horizon is solved at its instant and the commands wait for it."""
    feedback_deadband: float = 2.0
    """The feedback leaves uncorrected the part of each error within this many times the
    part of the estimate's standard deviation that more measurements would still resolve,
    ``sqrt(var - steady)`` (:meth:`mmr.FormationEstimator.steady_state_variance` at the
    control period): wide while the estimate is young, zero once it has settled, so a
    robot drifting from its target is not held at the deadband's edge."""


DEFAULT_MEASUREMENT_STD = (5e-3, 5e-3, 5e-3, 5e-3, 5e-3, 5e-3)
"""Measurement standard deviations used when neither the config nor the adapter gives any."""


@dataclass
class RunLog:
    """What the runner did, one row per control tick (K rows)."""

    outcome: str
    """``reached_goal``, ``stopped``, ``stale_measurement``, ``robot_lost``, ``watchdog``
    or ``timeout``."""
    reason: str
    """A sentence on why it ended."""
    t: FloatArray
    """Planner times of the ticks (s), shape (K,)."""
    poses: FloatArray
    """Object poses derived from the measurements, shape (K, 3)."""
    states: FloatArray
    """Measured (unwrapped) robot states, shape (K, n, 6)."""
    grasp_residuals: FloatArray
    """Grasp residual of each measured formation, shape (K,)."""
    twists: FloatArray
    """Commanded body twists, shape (K, n, 3) (zero rows after the end)."""
    horizons: list[dict[str, Any]] = field(default_factory=list)
    """Per horizon: ``t``, ``status``, ``executed`` (``plan``/``tail``/``stop``),
    ``method``, ``factorisations``, ``solve_s``, and with estimation ``delay_s`` (the measured delay
    it compensated)."""
    estimated_poses: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    """Fused object poses at the ticks, shape (K, 3) (empty without estimation)."""
    estimated_states: FloatArray = field(default_factory=lambda: np.zeros((0, 0, 6)))
    """Fused grasp-consistent robot states at the ticks, shape (K, n, 6) (empty without
    estimation)."""
    delays: FloatArray = field(default_factory=lambda: np.zeros(0))
    """The measured command delay at the ticks (s), shape (K,) (empty without estimation)."""
    true_grasp_errors: FloatArray = field(default_factory=lambda: np.zeros(0))
    """The adapter's true grasp error at the ticks (max-norm, m / rad), shape (K,) (NaN
    where the adapter does not know the truth)."""
    true_margins: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    """The adapter's true clearances at the ticks ``[static_m, dynamic_m]`` (m), shape
    (K, 2) (NaN where unknown); ``<= 0`` is a collision."""

    truth: list[TruthSample | None] = field(default_factory=list)
    """The adapter's :class:`~mmr.adapters.TruthSample` at each tick (``None`` where it
    does not know the truth), K entries."""

    @property
    def collisions(self) -> int:
        """Ticks at which the true states touched an obstacle or the world bounds."""
        m = self.true_margins
        return int(np.sum(np.any(m <= 0.0, axis=1))) if len(m) else 0

    def to_run_dict(self, scenario: Scenario, regions: FreeRegions, plan: GlobalPlan) -> dict[str, Any]:
        """The run as run.json data (format ``mmr-run/1``, docs/reference.md), so
        :func:`mmr.render` draws it and ``mmr render`` reads it once written as JSON.
        ``scenario``, ``regions`` and ``plan`` are the ones the run's planner was built
        from. One step per tick: the true object pose, robot states and moving obstacles
        where the adapter knew them (a :class:`~mmr.adapters.SimulatedAdapter` given its
        scenario; the figures then show the true team, its true clearances and grasp
        error), else the measured ones with the scenario's obstacles at the tick's time.
        ``horizons`` are the runner's (``t``, ``status``, ``method``, ``factorisations``,
        ``solve_s``, ``executed``); ``outcome`` is the runner's outcome, and ``summary``
        holds its ``reason``, ``collisions``, the largest true grasp error and the
        smallest true clearances (``null`` where unknown)."""
        regions_data = regions.to_dict()
        plan_data = plan.to_dict()
        reference = plan.reference
        obstacles = scenario.dynamic_obstacles
        steps: list[dict[str, Any]] = []
        for k, t in enumerate(self.t):
            truth = self.truth[k] if k < len(self.truth) else None
            if truth is not None and truth.object_pose is not None and truth.dynamic_obstacles is not None:
                pose, states, moving = truth.object_pose, truth.states, truth.dynamic_obstacles
            else:
                pose, states = self.poses[k], self.states[k]
                moving = np.array([[*o.position_at(float(t)), o.radius] for o in obstacles]).reshape(-1, 3)
            steps.append(
                {
                    "t": float(t),
                    "object": [float(v) for v in pose],
                    "robots": np.asarray(states, dtype=np.float64).tolist(),
                    "dynamic_obstacles": np.asarray(moving, dtype=np.float64).tolist(),
                }
            )
        known = [e for e in self.true_grasp_errors if math.isfinite(e)]
        margins = [m for m in self.true_margins if np.all(np.isfinite(m))]

        def finite_or_none(v: float) -> float | None:
            return float(v) if math.isfinite(v) else None

        return {
            "format": "mmr-run/1",
            "scenario": scenario.to_dict(),
            "static_obstacles": regions_data["static_obstacles"],
            "hull_added_area_m2": regions_data["hull_added_area_m2"],
            "regions": regions_data["regions"],
            "plan": {
                "nodes": plan_data["nodes"],
                "path": plan_data["path"],
                "path_regions": plan_data["path_regions"],
                "path_length_m": plan_data["path_length_m"],
            },
            "reference": [
                [float(t), float(p[0]), float(p[1]), float(s)]
                for t, p, s in zip(reference.t, reference.positions, reference.psi, strict=True)
            ],
            "steps": steps,
            "horizons": [dict(h) for h in self.horizons],
            "replans": [],
            "outcome": self.outcome,
            "summary": {
                "reason": self.reason,
                "collisions": self.collisions,
                "max_true_grasp_error": float(max(known)) if known else None,
                "min_true_static_margin_m": finite_or_none(min((m[0] for m in margins), default=math.nan)),
                "min_true_dynamic_margin_m": finite_or_none(min((m[1] for m in margins), default=math.nan)),
            },
        }


class Runner:
    """Drives an :class:`~mmr.adapters.Adapter` with an :class:`mmr.Nmpc` (see the
    module docs)."""

    def __init__(
        self,
        scenario: Scenario,
        planner: PlannerLike,
        adapter: Adapter,
        clock: Clock | None = None,
        config: RunnerConfig | None = None,
        reference_duration_s: float | None = None,
    ) -> None:
        """A runner of ``scenario`` with ``planner`` (built on the same scenario) driving
        ``adapter`` on ``clock`` (default :class:`~mmr.adapters.MonotonicClock`; give
        the adapter the same clock). ``reference_duration_s`` (the plan's
        ``reference.duration_s``) sets the default time limit."""
        self.scenario = scenario
        self.planner = planner
        self.adapter = adapter
        self.clock = clock if clock is not None else MonotonicClock()
        self.config = config if config is not None else RunnerConfig()
        settings = scenario.to_dict()
        self._grasps: list[dict[str, Any]] = settings["team"]["object"]["grasps"]
        nmpc = settings["nmpc"]
        c = self.config
        tc = planner.tc
        self._dc = tc if c.control_period_s is None else float(c.control_period_s)
        ratio = tc / self._dc
        if self._dc <= 0 or abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(f"control_period_s must divide Tc = {tc} s, got {self._dc}")
        self._per_tc = int(round(ratio))
        if c.time_limit_s is not None:
            self._limit = float(c.time_limit_s)
        elif nmpc["time_limit_s"] is not None:
            self._limit = float(nmpc["time_limit_s"])
        else:
            self._limit = 2.0 * (reference_duration_s or 0.0) + 60.0
        self._max_failed = int(
            c.max_failed_horizons if c.max_failed_horizons is not None else nmpc["max_failed_horizons"]
        )
        self._te = float(nmpc["execution_s"])
        self._th = float(nmpc["horizon_s"])
        self._goal = np.asarray(scenario.goal, dtype=np.float64)
        self._tolerance = scenario.goal_tolerance_m if c.goal_tolerance_m is None else float(c.goal_tolerance_m)
        model = FormationModel(scenario)
        self._model = model
        bounds = model.input_bounds
        self._rate_lo, self._rate_hi = np.ascontiguousarray(bounds[:, 0]), np.ascontiguousarray(bounds[:, 1])
        # the arms' physical joint limits (q1, q2, q3): every arm target is kept within
        # them (a fixed joint, such as the hardware arm's wrist roll, at its one value;
        # an estimate carries noise of its own that must not reach the joints)
        joints = model.joint_limits
        self._joint_lo, self._joint_hi = np.ascontiguousarray(joints[:, 0]), np.ascontiguousarray(joints[:, 1])
        if c.feedback_tau_s is not None and not c.feedback_tau_s >= self._dc - 1e-12:
            raise ValueError(f"feedback_tau_s must be at least the control period {self._dc} s, got {c.feedback_tau_s}")
        if not (math.isfinite(c.settle_s) and c.settle_s >= 0.0):
            raise ValueError(f"settle_s must be finite and >= 0, got {c.settle_s}")
        if c.solve_ahead_s is not None and not (math.isfinite(c.solve_ahead_s) and c.solve_ahead_s > 0.0):
            raise ValueError(f"solve_ahead_s must be finite and > 0, got {c.solve_ahead_s}")

    def _estimator(self) -> FormationEstimator:
        """A fresh estimator with the configured (or the adapter's) noise model."""
        c = self.config
        std = c.measurement_std if c.measurement_std is not None else self.adapter.measurement_std
        sigma = np.maximum(
            np.broadcast_to(np.asarray(DEFAULT_MEASUREMENT_STD if std is None else std, dtype=np.float64), (6,)), 1e-4
        )
        delays = [0.01 * k for k in range(31)] if c.delays_s is None else [float(d) for d in c.delays_s]
        if not c.compensate_delay:
            delays = [0.0]
        return FormationEstimator(self.scenario, sigma, np.asarray(c.process_std, dtype=np.float64), delays)

    def _unwrap(self, states: FloatArray, reference: FloatArray | None) -> FloatArray:
        x = np.array(states, dtype=np.float64)
        if reference is not None:
            x[:, _ANGLES] = reference[:, _ANGLES] + wrap_pi(x[:, _ANGLES] - reference[:, _ANGLES])
        return x

    def run(self, initial_states: npt.ArrayLike | None = None) -> RunLog:
        """Runs until the goal, a safety stop or the time limit; all robots are stopped
        at the end whatever happened. ``initial_states (n, 6)`` (e.g. the plan's start
        node) only anchors the unwrapping of the first measurement."""
        n = self.adapter.n_robots
        ne = self.planner.execution_steps
        tc = self.planner.tc
        per_horizon = ne * self._per_tc
        use_estimate = self.config.estimate
        tau = self.config.feedback_tau_s if use_estimate else None
        estimator = self._estimator() if use_estimate else None
        # the failure budget in horizons: `max_failed_horizons` periods Te in either mode
        failed_limit = self._max_failed * max(1, int(round(self._te / tc)) // max(ne, 1))
        settle = round(self.config.settle_s / self._dc) if estimator is not None else 0
        obstacle_filter = (
            ObstacleFilter(self.config.obstacle_position_std) if self.config.estimate_obstacle_velocity else None
        )
        log_t: list[float] = []
        log_pose: list[FloatArray] = []
        log_states: list[FloatArray] = []
        log_residual: list[float] = []
        log_twist: list[FloatArray] = []
        log_est_pose: list[FloatArray] = []
        log_est_states: list[FloatArray] = []
        log_delay: list[float] = []
        log_true_error: list[float] = []
        log_margins: list[tuple[float, float]] = []
        log_truth: list[TruthSample | None] = []
        horizons: list[dict[str, Any]] = []
        reference = None if initial_states is None else np.asarray(initial_states, dtype=np.float64).reshape(n, 6)
        psi = float(self.scenario.start[2])
        start = self.clock.now()
        last_command: float | None = None
        failed = 0
        seq: FloatArray = np.zeros((ne + 1, n, 6))
        # the object poses of `seq` where it is a plan or a tail (None after a stop)
        seq_poses: FloatArray | None = None
        # solving ahead: the lead in control periods, the worker, and the solve under way
        # (its replanning time, the horizon, the planner's previous horizon before it)
        lead = 0
        if self.config.solve_ahead_s is not None and per_horizon > 1:
            lead = min(max(1, math.ceil(self.config.solve_ahead_s / self._dc - 1e-9)), per_horizon - 1)
        worker = ThreadPoolExecutor(1, thread_name_prefix="mmr-solve-ahead") if lead else None
        ahead: tuple[float, Future[Any], Any] | None = None
        outcome, reason = "timeout", f"time limit {self._limit:.1f} s"
        k = 0

        def obstacles_ahead(dt: float) -> list[Any]:
            """The obstacle estimates, advanced by ``dt`` (s) at their velocity."""
            obstacles = self.adapter.read_obstacles()
            if obstacle_filter is not None and obstacles:
                positions, velocities, sigma_p, sigma_v = obstacle_filter.estimates()
                # the deviation of the predicted centre over the executed part of
                # the plan (Te, until the next replan refreshes the estimate)
                sigma = np.sqrt(sigma_p**2 + (sigma_v * self._te) ** 2)
                widen = self.config.obstacle_widening
                obstacles = [
                    ObstacleEstimate(
                        position=positions[i], velocity=velocities[i], radius=o.radius + widen * float(sigma[i])
                    )
                    for i, o in enumerate(obstacles)
                ]
            if dt > 0.0:
                obstacles = [
                    ObstacleEstimate(
                        position=np.asarray(o.position) + dt * np.asarray(o.velocity),
                        velocity=o.velocity,
                        radius=o.radius,
                    )
                    for o in obstacles
                ]
            return list(obstacles)

        def stop() -> None:
            self.adapter.stop()
            if estimator is not None and estimator.initialised:
                estimator.command(max(self.clock.now(), estimator.time), np.zeros((n, 6)), True)

        try:
            while True:
                self.clock.sleep_until(start + k * self._dc)
                now = self.clock.now()
                t = (k - settle) * self._dc
                m = self.adapter.read_state()
                if m is None or now - m.t > self.config.stale_after_s:
                    age = "none yet" if m is None else f"{now - m.t:.3f} s old"
                    outcome, reason = "stale_measurement", f"measurement {age} at t = {t:.2f} s"
                    break
                lost = [i for i in range(n) if now - float(m.stamps[i]) > self.config.stale_after_s]
                if lost:
                    outcome, reason = (
                        "robot_lost",
                        f"no measurement of robot(s) {lost} for > {self.config.stale_after_s} s at t = {t:.2f} s",
                    )
                    break
                states = self._unwrap(m.states, reference)
                reference = states
                pose = object_pose_from_robots(self._grasps, states, psi)
                psi = float(pose[2])
                log_t.append(t)
                log_pose.append(pose)
                log_states.append(states)
                # (the team's model, not the planner's: a solve ahead may hold the planner)
                log_residual.append(self._model.grasp_residual(pose, states))
                if obstacle_filter is not None:
                    seen = self.adapter.read_obstacles()
                    if seen:
                        obstacle_filter.measure(
                            now, np.array([o.position for o in seen], dtype=np.float64).reshape(-1, 2)
                        )
                truth = self.adapter.truth()
                log_true_error.append(math.nan if truth is None else truth.grasp_error)
                log_truth.append(truth)
                log_margins.append((math.nan, math.nan) if truth is None else truth.margins)
                # the formation the planner and the feedback start from: at the time the
                # next command takes effect (now + delay) with estimation, else measured
                delay = 0.0
                predicted = states
                resolvable_std = np.zeros((n, 6))
                plan_pose, plan_states = pose, states
                centre = pose
                if estimator is not None:
                    if not estimator.initialised or m.t > estimator.time:
                        estimator.measure(m.t, states)
                    delay = estimator.delay if self.config.compensate_delay else 0.0
                    # a measurement stamped after the clock was read (its source's clock
                    # runs ahead, or the read lagged under load) is the latest knowledge:
                    # the estimate is not taken before it
                    t_est = max(now, estimator.time)
                    est_pose, est_states, _ = estimator.estimate(t_est)
                    log_est_pose.append(est_pose)
                    log_est_states.append(est_states)
                    log_delay.append(delay)
                    centre = est_pose
                    mean, var = estimator.predict(t_est + delay)
                    predicted = mean
                    # the part of the deviation more measurements would still resolve:
                    # the feedback waits for it, not for what no wait improves
                    steady = estimator.steady_state_variance(self._dc, delay)
                    resolvable_std = np.sqrt(np.maximum(var - steady, 0.0))
                    plan_pose, plan_states, _ = estimator.project(mean, np.sqrt(var))
                if k < settle and estimator is not None:
                    # settling: hold still (zero rates, arms where they are)
                    self.adapter.send_base_twists(np.zeros((n, 3)))
                    self.adapter.send_arm_commands(
                        np.clip(predicted[:, 3:], self._joint_lo, self._joint_hi), np.zeros((n, 3)), self._dc
                    )
                    last_command = self.clock.now()
                    estimator.command(max(last_command, estimator.time), np.zeros((n, 6)))
                    log_twist.append(np.zeros((n, 3)))
                    k += 1
                    continue
                if math.hypot(centre[0] - self._goal[0], centre[1] - self._goal[1]) <= self._tolerance:
                    outcome, reason = (
                        "reached_goal",
                        f"object centre within {self._tolerance} m of the goal at t = {t:.2f} s",
                    )
                    break
                if t >= self._limit - 1e-9:
                    break
                phase = (k - settle) % per_horizon
                if worker is not None and seq_poses is not None and ahead is None and phase == per_horizon - lead:
                    # the next horizon, from where the executed plan reaches at its
                    # instant, solved while this one's last commands go out
                    t_next = t + lead * self._dc
                    obstacles = obstacles_ahead(delay + lead * self._dc)
                    previous = self.planner.previous
                    future = worker.submit(self.planner.step, seq_poses[ne], seq[ne], obstacles, t_next)
                    ahead = (t_next, future, previous)
                if phase == 0:
                    if ahead is not None and abs(ahead[0] - t) < 1e-6:
                        _, future, previous = ahead
                        ahead = None
                        h = future.result()
                    else:
                        if ahead is not None:  # (a solve for another instant: not used)
                            ahead[1].result()
                            ahead = None
                        obstacles = obstacles_ahead(delay)
                        previous = self.planner.previous
                        h = self.planner.step(plan_pose, plan_states, obstacles, t)
                    if h.usable:
                        failed = 0
                        seq, executed = np.asarray(h.states)[: ne + 1], "plan"
                        seq_poses = np.asarray(h.poses)[: ne + 1]
                    else:
                        failed += 1
                        tail = (
                            None
                            if previous is None
                            else self.planner.fallback_tail(previous, t, plan_pose, plan_states, obstacles, ne)
                        )
                        if tail is not None:
                            seq, executed = np.asarray(tail[1]), "tail"
                            seq_poses = np.asarray(tail[0])
                        else:
                            seq, executed = np.broadcast_to(plan_states, (ne + 1, n, 6)).copy(), "stop"
                            seq_poses = None
                            stop()
                    # what the team follows: the whole solved horizon, the fallback tail,
                    # or the stop where it stands
                    if executed == "plan":
                        view_states, view_poses = np.asarray(h.states), np.asarray(h.poses)
                    elif seq_poses is not None:
                        view_states, view_poses = np.asarray(seq), np.asarray(seq_poses)
                    else:
                        view_states = np.asarray(seq)
                        view_poses = np.broadcast_to(np.asarray(plan_pose, dtype=np.float64), (len(seq), 3))
                    self.adapter.show(
                        PlanView(
                            t=t,
                            poses=view_poses,
                            states=view_states,
                            obstacles=list(obstacles),
                            horizon_s=self._th,
                            executed=executed,
                        )
                    )
                    record = {
                        "t": t,
                        "status": h.status,
                        "executed": executed,
                        "method": h.method,
                        "factorisations": h.factorisations,
                        "solve_s": h.solve_s,
                    }
                    if estimator is not None:
                        record["delay_s"] = delay
                    horizons.append(record)
                    if failed >= failed_limit:
                        outcome, reason = "stopped", f"{failed} consecutive failed horizons at t = {t:.2f} s"
                        break
                now = self.clock.now()
                if last_command is not None and now - last_command > self.config.watchdog_s:
                    outcome, reason = (
                        "watchdog",
                        f"{now - last_command:.3f} s without a command at t = {t:.2f} s (limit {self.config.watchdog_s} s)",
                    )
                    break
                late = now - (start + k * self._dc)
                if late > 0.1 * self._dc:
                    # A late tick (a long solve, a slow link): re-anchor the schedule here
                    # instead of catching up with compressed periods, which would make
                    # position-controlled arms outrun velocity-controlled bases.
                    start += late
                j, sub = divmod((k - settle) % per_horizon, self._per_tc)
                u = (seq[j + 1] - seq[j]) / tc
                if tau is not None:
                    # the plan's state when this command takes effect, corrected toward
                    target = seq[j] + sub / self._per_tc * (seq[j + 1] - seq[j])
                    u = feedback_rates(
                        u,
                        target,
                        predicted,
                        self.config.feedback_deadband * resolvable_std,
                        tau,
                        self._rate_lo,
                        self._rate_hi,
                    )
                twist = world_to_body(u[:, :3], predicted[:, 2], self._dc)
                if tau is not None:
                    arm_target = predicted[:, 3:] + u[:, 3:] * self._dc
                else:
                    arm_target = seq[j][:, 3:] + (sub + 1) / self._per_tc * (seq[j + 1][:, 3:] - seq[j][:, 3:])
                self.adapter.send_base_twists(twist)
                self.adapter.send_arm_commands(np.clip(arm_target, self._joint_lo, self._joint_hi), u[:, 3:], self._dc)
                last_command = self.clock.now()
                if estimator is not None:
                    estimator.command(max(last_command, estimator.time), u)
                log_twist.append(twist)
                k += 1
        finally:
            stop()
            if worker is not None:
                worker.shutdown(wait=True)
        while len(log_twist) < len(log_t):
            log_twist.append(np.zeros((n, 3)))
        return RunLog(
            outcome=outcome,
            reason=reason,
            t=np.asarray(log_t, dtype=np.float64),
            poses=np.asarray(log_pose, dtype=np.float64).reshape(-1, 3),
            states=np.asarray(log_states, dtype=np.float64).reshape(-1, n, 6),
            grasp_residuals=np.asarray(log_residual, dtype=np.float64),
            twists=np.asarray(log_twist[: len(log_t)], dtype=np.float64).reshape(-1, n, 3),
            horizons=horizons,
            estimated_poses=np.asarray(log_est_pose, dtype=np.float64).reshape(-1, 3),
            estimated_states=np.asarray(log_est_states, dtype=np.float64).reshape(-1, n, 6),
            delays=np.asarray(log_delay, dtype=np.float64),
            true_grasp_errors=np.asarray(log_true_error, dtype=np.float64),
            true_margins=np.asarray(log_margins, dtype=np.float64).reshape(-1, 2),
            truth=log_truth,
        )
