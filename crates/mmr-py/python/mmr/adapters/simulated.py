"""An in-process plant: the team integrating ``q_dot = u`` per robot under the adapter
commands, with optional measurement noise, a command delay, a command timeout and fault
injection (stale measurements, a lost robot). It runs on the runner's clock (usually a
:class:`~mmr.adapters.FakeClock`) and integrates lazily up to ``clock.now()`` whenever
it is called, so it is deterministic."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from .. import DynamicObstacle, FormationModel, Scenario, collision_margins
from .base import (
    Adapter,
    Clock,
    FloatArray,
    FormationMeasurement,
    ObstacleEstimate,
    TruthSample,
    integrate_twist,
    object_pose_from_robots,
)


class SimulatedAdapter(Adapter):
    """A simulated team.

    * Bases: the body twist held since the last command moves each base exactly
      (:func:`~mmr.adapters.integrate_twist`); arms integrate the commanded RPR joint
      velocities (ideal local joint controllers).
    * ``delay_s``: commands take effect this long after they are sent.
    * ``noise_std``: standard deviations ``(6,)`` (or a scalar) of Gaussian noise added
      to each measured state row (``seed`` fixes the generator).
    * ``command_timeout_s``: a robot-side dead-man: without a new command for this long
      the bases stop (``None``: never).
    * ``obstacles``: dynamic obstacles moving by their true motion from ``t_origin``
      (reported at the current time with their true velocity).
    * ``obstacle_noise_std``: Gaussian noise (m) on the reported obstacle positions;
      ``obstacle_velocity=False``: positions only (velocities reported as NaN, for the
      runner's :attr:`~mmr.adapters.RunnerConfig.estimate_obstacle_velocity`).
    * ``scenario``: given, :meth:`truth` reports the true grasp error and the true
      clearances (:func:`mmr.collision_margins` of the real shapes against the static
      obstacles, the world bounds and the scenario's dynamic obstacles at the time since
      ``t_origin``).
    """

    def __init__(
        self,
        clock: Clock,
        initial_states: npt.ArrayLike,
        obstacles: Sequence[DynamicObstacle] = (),
        *,
        delay_s: float = 0.0,
        noise_std: float | npt.ArrayLike = 0.0,
        seed: int = 0,
        command_timeout_s: float | None = None,
        t_origin: float | None = None,
        scenario: Scenario | None = None,
        obstacle_noise_std: float = 0.0,
        obstacle_velocity: bool = True,
    ) -> None:
        """A team at ``initial_states (n, 6)`` on ``clock``."""
        self._clock = clock
        self._x = np.array(initial_states, dtype=np.float64).reshape(-1, 6)
        self._n = len(self._x)
        self._obstacles = list(obstacles)
        self._delay = float(delay_s)
        self._noise = np.broadcast_to(np.asarray(noise_std, dtype=np.float64), (6,)).copy()
        self._rng = np.random.default_rng(seed)
        self._timeout = command_timeout_s
        self._t = clock.now()
        self._t0 = self._t if t_origin is None else float(t_origin)
        self._scenario = scenario
        self._obstacle_noise = float(obstacle_noise_std)
        self._obstacle_velocity = bool(obstacle_velocity)
        self._grasps = None if scenario is None else scenario.to_dict()["team"]["object"]["grasps"]
        self._model = None if scenario is None else FormationModel(scenario)
        self._psi = 0.0 if scenario is None else float(scenario.start[2])
        self._twist = np.zeros((self._n, 3))
        self._joint_rate = np.zeros((self._n, 3))
        self._last_command = self._t
        # (activation time, twists or None, joint rates or None)
        self._pending: deque[tuple[float, FloatArray | None, FloatArray | None]] = deque()
        self._frozen_at: float | None = None
        self._frozen_state: FormationMeasurement | None = None
        self._lost: set[int] = set()
        self._lost_stamps = np.zeros(self._n)
        self.commands: list[tuple[float, FloatArray]] = []
        """Every base command received: ``(time, twists (n, 3))``."""
        self.stops = 0
        """Number of :meth:`stop` calls."""

    # -- the plant ----------------------------------------------------------------------
    def _integrate(self, t_end: float) -> None:
        """Advances the plant to ``t_end``, piecewise between command activations."""
        while True:
            while self._pending and self._pending[0][0] <= self._t:
                _, twist, rate = self._pending.popleft()
                if twist is not None:
                    self._twist = twist
                if rate is not None:
                    self._joint_rate = rate
            if self._timeout is not None and self._last_command + self._timeout <= self._t:
                self._twist = np.zeros((self._n, 3))
                self._joint_rate = np.zeros((self._n, 3))
            if self._t >= t_end:
                return
            t_next = t_end
            if self._pending:
                t_next = min(t_next, self._pending[0][0])
            if self._timeout is not None and self._last_command + self._timeout > self._t:
                t_next = min(t_next, self._last_command + self._timeout)
            dt = t_next - self._t
            self._x[:, :3] = integrate_twist(self._x[:, :3], self._twist, dt)
            self._x[:, 3:] += self._joint_rate * dt
            self._t = t_next

    def _sync(self) -> float:
        t = self._clock.now()
        self._integrate(t)
        return t

    @property
    def true_states(self) -> FloatArray:
        """The true robot states ``(n, 6)`` now (no noise)."""
        self._sync()
        return self._x.copy()

    @property
    def measurement_std(self) -> FloatArray:
        """The measurement noise ``noise_std`` ``(6,)`` (m, rad)."""
        return self._noise.copy()

    def truth(self) -> TruthSample | None:
        """The true team now (``None`` without ``scenario``)."""
        t = self._sync()
        if self._scenario is None or self._grasps is None or self._model is None:
            return None
        x = self._x.copy()
        pose = object_pose_from_robots(self._grasps, x, self._psi)
        self._psi = float(pose[2])
        error = self._model.grasp_residual(pose, x)
        margins = collision_margins(self._scenario, pose, x, t - self._t0)
        obstacles = np.array(
            [[*o.position_at(t - self._t0), o.radius] for o in self._scenario.dynamic_obstacles],
            dtype=np.float64,
        ).reshape(-1, 3)
        return TruthSample(
            t=t,
            states=x,
            grasp_error=error,
            margins=margins,
            object_pose=np.asarray(pose, dtype=np.float64),
            dynamic_obstacles=obstacles,
        )

    # -- fault injection ----------------------------------------------------------------
    def freeze_measurements(self) -> None:
        """From now on :meth:`read_state` returns the last measurement (stale stamps)."""
        self._frozen_at = self._sync()

    def lose_robot(self, robot: int) -> None:
        """Robot ``robot``'s measurement stops updating (e.g. it left the mocap volume)."""
        t = self._sync()
        self._lost.add(robot)
        self._lost_stamps[robot] = t

    # -- Adapter ------------------------------------------------------------------------
    @property
    def n_robots(self) -> int:
        """Number of robots n."""
        return self._n

    def read_state(self) -> FormationMeasurement:
        """The (noisy) measured states, stamped now (or frozen / lost, see above)."""
        t = self._sync()
        if self._frozen_at is not None and self._frozen_state is not None:
            return self._frozen_state
        states = self._x + self._rng.normal(0.0, 1.0, self._x.shape) * self._noise
        stamps = np.full(self._n, t)
        for i in self._lost:
            stamps[i] = self._lost_stamps[i]
        m = FormationMeasurement(t=t, states=states, stamps=stamps)
        if self._frozen_at is not None:
            self._frozen_state = m
        return m

    def read_obstacles(self) -> list[ObstacleEstimate]:
        """The obstacles at the current time: their true motion, with ``obstacle_noise_std``
        on the positions and NaN velocities when ``obstacle_velocity`` is off."""
        t = self._sync() - self._t0
        out = []
        for o in self._obstacles:
            position = np.asarray(o.position_at(t), dtype=np.float64)
            if self._obstacle_noise > 0.0:
                position = position + self._rng.normal(0.0, 1.0, 2) * self._obstacle_noise
            velocity = np.asarray(o.velocity_at(t), dtype=np.float64) if self._obstacle_velocity else np.full(2, np.nan)
            out.append(ObstacleEstimate(position=position, velocity=velocity, radius=o.radius))
        return out

    def send_base_twists(self, twists: FloatArray) -> None:
        """Queues body twists ``(n, 3)`` (effective after ``delay_s``)."""
        t = self._sync()
        v = np.array(twists, dtype=np.float64).reshape(self._n, 3)
        self.commands.append((t, v.copy()))
        self._last_command = t + self._delay
        self._pending.append((t + self._delay, v, None))
        self._integrate(t)

    def send_arm_commands(self, positions: FloatArray, velocities: FloatArray, duration: float) -> None:
        """Queues RPR joint velocities ``(n, 3)`` (the targets ``positions`` are where
        ideal joint controllers get in ``duration``)."""
        t = self._sync()
        rate = np.array(velocities, dtype=np.float64).reshape(self._n, 3)
        self._pending.append((t + self._delay, None, rate))
        self._integrate(t)

    def stop(self) -> None:
        """Stops bases and arms at once (no delay: a hardware stop)."""
        self._sync()
        self.stops += 1
        self._pending.clear()
        self._twist = np.zeros((self._n, 3))
        self._joint_rate = np.zeros((self._n, 3))
