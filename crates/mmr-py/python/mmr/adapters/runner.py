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

A tick sent late (by more than a tenth of the period, e.g. after a long solve) re-anchors
the schedule: the following ticks keep the full period, so the planner's time falls
behind the clock by the accumulated latency rather than the plan being compressed.

Measured angles (``phi``, ``q1``, ``q3``) are unwrapped next to the previous measurement,
since the planner's grasp constraints are not wrapped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from .. import Scenario
from .base import Adapter, Clock, FloatArray, MonotonicClock, object_pose_from_robots, world_to_body, wrap_pi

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
    def iterations(self) -> int:
        """SQP iterations."""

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

    def fallback_tail(self, previous: Any, t: float, pose: npt.ArrayLike, states: npt.ArrayLike, obstacles: Any = None, steps: int | None = None) -> tuple[FloatArray, FloatArray] | None:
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
    ``iterations``, ``solve_s``."""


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
        self._max_failed = int(c.max_failed_horizons if c.max_failed_horizons is not None else nmpc["max_failed_horizons"])
        self._te = float(nmpc["execution_s"])
        self._goal = np.asarray(scenario.goal, dtype=np.float64)
        self._tolerance = scenario.goal_tolerance_m if c.goal_tolerance_m is None else float(c.goal_tolerance_m)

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
        # the failure budget in horizons: `max_failed_horizons` periods Te in either mode
        failed_limit = self._max_failed * max(1, int(round(self._te / tc)) // max(ne, 1))
        log_t: list[float] = []
        log_pose: list[FloatArray] = []
        log_states: list[FloatArray] = []
        log_residual: list[float] = []
        log_twist: list[FloatArray] = []
        horizons: list[dict[str, Any]] = []
        reference = None if initial_states is None else np.asarray(initial_states, dtype=np.float64).reshape(n, 6)
        psi = float(self.scenario.start[2])
        start = self.clock.now()
        last_command: float | None = None
        failed = 0
        seq: FloatArray = np.zeros((ne + 1, n, 6))
        outcome, reason = "timeout", f"time limit {self._limit:.1f} s"
        k = 0
        try:
            while True:
                self.clock.sleep_until(start + k * self._dc)
                now = self.clock.now()
                t = k * self._dc
                m = self.adapter.read_state()
                if m is None or now - m.t > self.config.stale_after_s:
                    age = "none yet" if m is None else f"{now - m.t:.3f} s old"
                    outcome, reason = "stale_measurement", f"measurement {age} at t = {t:.2f} s"
                    break
                lost = [i for i in range(n) if now - float(m.stamps[i]) > self.config.stale_after_s]
                if lost:
                    outcome, reason = "robot_lost", f"no measurement of robot(s) {lost} for > {self.config.stale_after_s} s at t = {t:.2f} s"
                    break
                states = self._unwrap(m.states, reference)
                reference = states
                pose = object_pose_from_robots(self._grasps, states, psi)
                psi = float(pose[2])
                log_t.append(t)
                log_pose.append(pose)
                log_states.append(states)
                log_residual.append(self.planner.grasp_residual(pose, states))
                if math.hypot(pose[0] - self._goal[0], pose[1] - self._goal[1]) <= self._tolerance:
                    outcome, reason = "reached_goal", f"object centre within {self._tolerance} m of the goal at t = {t:.2f} s"
                    break
                if t >= self._limit - 1e-9:
                    break
                if k % per_horizon == 0:
                    obstacles = self.adapter.read_obstacles()
                    previous = self.planner.previous
                    h = self.planner.step(pose, states, obstacles, t)
                    if h.usable:
                        failed = 0
                        seq, executed = np.asarray(h.states)[: ne + 1], "plan"
                    else:
                        failed += 1
                        tail = None if previous is None else self.planner.fallback_tail(previous, t, pose, states, obstacles, ne)
                        if tail is not None:
                            seq, executed = np.asarray(tail[1]), "tail"
                        else:
                            seq, executed = np.broadcast_to(states, (ne + 1, n, 6)).copy(), "stop"
                            self.adapter.stop()
                    horizons.append({"t": t, "status": h.status, "executed": executed, "iterations": h.iterations, "solve_s": h.solve_s})
                    if failed >= failed_limit:
                        outcome, reason = "stopped", f"{failed} consecutive failed horizons at t = {t:.2f} s"
                        break
                now = self.clock.now()
                if last_command is not None and now - last_command > self.config.watchdog_s:
                    outcome, reason = "watchdog", f"{now - last_command:.3f} s without a command at t = {t:.2f} s (limit {self.config.watchdog_s} s)"
                    break
                late = now - (start + k * self._dc)
                if late > 0.1 * self._dc:
                    # A late tick (a long solve, a slow link): re-anchor the schedule here
                    # instead of catching up with compressed periods, which would make
                    # position-controlled arms outrun velocity-controlled bases.
                    start += late
                j, sub = divmod(k % per_horizon, self._per_tc)
                u = (seq[j + 1] - seq[j]) / tc
                twist = world_to_body(u[:, :3], states[:, 2], self._dc)
                target = seq[j][:, 3:] + (sub + 1) / self._per_tc * (seq[j + 1][:, 3:] - seq[j][:, 3:])
                self.adapter.send_base_twists(twist)
                self.adapter.send_arm_commands(target, u[:, 3:], self._dc)
                last_command = self.clock.now()
                log_twist.append(twist)
                k += 1
        finally:
            self.adapter.stop()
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
        )
