"""The hardware adapter interface, its data types, the clocks and the frame helpers.

Conventions (shared by every adapter):

* A robot state row is ``[x, y, phi, q1, q2, q3]``: the base pose in the world frame
  (m, m, rad) and the arm's reduced RPR joints of the paper's Appendix (rad, m, rad).
  Adapters of real arms convert their own joint space (e.g. the 5 joints of Table 1)
  with :class:`mmr.ArmModel` (``to_rpr`` / ``from_rpr``).
* Base commands are **body-frame** twists ``[vx_b, vy_b, omega]`` (m/s, m/s, rad/s), what
  a mecanum base's velocity interface (ROS ``cmd_vel``) takes. The planner's controls are
  world-frame velocities; :func:`world_to_body` converts them so that a base holding the
  twist for the control period moves by exactly the planned displacement.
* Arm commands are RPR joint position targets (reached at the end of the control period)
  with the RPR joint velocities as feed-forward.
* Times are seconds of the adapter's clock (:class:`Clock`).
"""

from __future__ import annotations

import math
import threading
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


class Clock(ABC):
    """A time source (injectable so the runner can be tested with :class:`FakeClock`)."""

    @abstractmethod
    def now(self) -> float:
        """The current time (s)."""

    @abstractmethod
    def sleep_until(self, deadline: float) -> None:
        """Returns at ``deadline`` (s) or at once if it has passed."""


class MonotonicClock(Clock):
    """Wall time from :func:`time.monotonic`."""

    def now(self) -> float:
        """``time.monotonic()`` (s)."""
        return time.monotonic()

    def sleep_until(self, deadline: float) -> None:
        """Sleeps until ``deadline``."""
        delay = deadline - time.monotonic()
        if delay > 0:
            time.sleep(delay)


class FakeClock(Clock):
    """Simulated time: ``sleep_until`` jumps to the deadline at once (thread-safe)."""

    def __init__(self, start: float = 0.0) -> None:
        """A clock reading ``start`` (s)."""
        self._t = float(start)
        self._lock = threading.Lock()

    def now(self) -> float:
        """The simulated time (s)."""
        with self._lock:
            return self._t

    def sleep_until(self, deadline: float) -> None:
        """Advances the time to ``deadline`` if it is later."""
        with self._lock:
            self._t = max(self._t, float(deadline))

    def advance(self, seconds: float) -> None:
        """Advances the time by ``seconds`` (e.g. to model a stalled link in a test)."""
        with self._lock:
            self._t += float(seconds)


@dataclass(frozen=True)
class FormationMeasurement:
    """The measured team at time ``t``.

    ``states (n, 6)``: rows ``[x, y, phi, q1, q2, q3]`` (base pose from motion capture,
    RPR arm joints). ``stamps (n,)``: when each robot's data was last updated (s, the
    adapter's clock); a robot whose stamp is too old is *lost*."""

    t: float
    states: FloatArray
    stamps: FloatArray


@dataclass(frozen=True)
class ObstacleEstimate:
    """A dynamic obstacle estimate: ``position (2,)`` (m), ``velocity (2,)`` (m/s),
    ``radius`` (m), as :meth:`mmr.Nmpc.step` takes it."""

    position: FloatArray
    velocity: FloatArray
    radius: float


@dataclass(frozen=True)
class TruthSample:
    """What a simulated team knows and a real one does not: ``states (n, 6)`` the true
    robot states, ``grasp_error`` the max-norm grasp residual of the true states at the
    object pose fitted to them (m / rad, what the grippers feel), ``margins`` the true
    clearances ``(static_m, dynamic_m)`` of the real shapes to the static obstacles and
    world bounds and to the dynamic obstacles (m; ``<= 0`` is a collision), ``object_pose``
    the object pose ``[x, y, psi]`` fitted to the true states and ``dynamic_obstacles`` the
    scenario's moving obstacles ``[x, y, r]`` where they truly are, shape (m, 3) (each
    ``None`` where the adapter does not give it)."""

    t: float
    states: FloatArray
    grasp_error: float
    margins: tuple[float, float]
    object_pose: FloatArray | None = None
    dynamic_obstacles: FloatArray | None = None


@dataclass(frozen=True)
class PlanView:
    """What the runner planned at one replanning, for an adapter to show (RViz markers,
    a GUI): the horizon it will follow and the obstacle estimates it planned against."""

    t: float
    """Run time of the replanning (s)."""
    poses: FloatArray
    """Planned object poses ``(K, 3)`` over the horizon, ``[x, y, psi]`` (m, rad)."""
    states: FloatArray
    """Planned robot states ``(K, n, 6)``, rows ``[x, y, phi, q1, q2, q3]``."""
    obstacles: list[ObstacleEstimate]
    """The obstacle estimates of the solve (positions at ``t``, m/s velocities)."""
    horizon_s: float
    """The prediction horizon ``Th`` (s): the obstacles are predicted over it."""
    executed: str
    """What the team follows: ``"plan"`` (the solve), ``"tail"`` (the previous plan's
    fallback) or ``"stop"``."""


class Adapter(ABC):
    """The runner's view of a team of MMRs (real or simulated)."""

    @property
    def measurement_std(self) -> FloatArray | None:
        """Standard deviations ``(6,)`` of a measured robot row (m, rad) if the adapter
        knows them (the runner's estimator uses them), else ``None`` (the default)."""
        return None

    def truth(self) -> TruthSample | None:
        """The true team now, where the adapter knows it (a simulation); ``None`` (the
        default) on real robots."""
        return None

    @property
    @abstractmethod
    def n_robots(self) -> int:
        """Number of robots n."""

    @abstractmethod
    def read_state(self) -> FormationMeasurement | None:
        """The latest measured formation, or ``None`` before the first complete one."""

    @abstractmethod
    def read_obstacles(self) -> list[ObstacleEstimate]:
        """The latest dynamic obstacle estimates (slot order; possibly empty)."""

    @abstractmethod
    def send_base_twists(self, twists: FloatArray) -> None:
        """Commands every base with a body-frame twist; ``twists (n, 3)`` rows
        ``[vx_b, vy_b, omega]``, held until the next command."""

    @abstractmethod
    def send_arm_commands(self, positions: FloatArray, velocities: FloatArray, duration: float) -> None:
        """Commands every arm: RPR joint targets ``positions (n, 3)`` to reach in
        ``duration`` (s), with the RPR joint velocities ``velocities (n, 3)``."""

    @abstractmethod
    def stop(self) -> None:
        """Stops every robot at once (zero twists, arms hold their positions)."""

    def show(self, view: PlanView) -> None:  # noqa: B027 (optional to override: the default shows nothing)
        """Called by the runner after every replanning with what it planned, for the
        adapter to visualise (the ROS 2 adapter publishes RViz markers); the default
        shows nothing. Must return quickly: it runs between two commands."""

    def close(self) -> None:  # noqa: B027 (optional to override: the default releases nothing)
        """Releases the adapter's resources (default: nothing)."""


def wrap_pi(angle: Any) -> Any:
    """Wraps angles (float or array) to ``[-pi, pi)``."""
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def _sinc_half(omega: FloatArray, dt: float) -> FloatArray:
    """``sin(omega dt / 2) / (omega dt / 2)``, 1 at ``omega = 0``."""
    return np.sinc(omega * dt / (2.0 * math.pi))


def world_to_body(controls: npt.ArrayLike, phi: npt.ArrayLike, dt: float) -> FloatArray:
    """Body-frame twists ``(n, 3)`` that move bases at headings ``phi (n,)`` by the
    world-frame velocities ``controls (n, 3)`` ``[vx, vy, omega]`` held for ``dt``: a
    constant twist moves a base by ``dt sinc(omega dt / 2) R(phi + omega dt / 2) v_b``,
    so ``v_b = R(-(phi + omega dt / 2)) v / sinc(omega dt / 2)`` (exact)."""
    u = np.asarray(controls, dtype=np.float64).reshape(-1, 3)
    heading = np.asarray(phi, dtype=np.float64).reshape(-1) + 0.5 * u[:, 2] * dt
    c, s = np.cos(heading), np.sin(heading)
    k = 1.0 / _sinc_half(u[:, 2], dt)
    out = np.empty_like(u)
    out[:, 0] = k * (c * u[:, 0] + s * u[:, 1])
    out[:, 1] = k * (-s * u[:, 0] + c * u[:, 1])
    out[:, 2] = u[:, 2]
    return out


def integrate_twist(pose: npt.ArrayLike, twist: npt.ArrayLike, dt: float) -> FloatArray:
    """Exact motion of base poses ``(n, 3)`` ``[x, y, phi]`` under constant body twists
    ``(n, 3)`` for ``dt`` seconds (the inverse of :func:`world_to_body`)."""
    p = np.array(pose, dtype=np.float64).reshape(-1, 3)
    v = np.asarray(twist, dtype=np.float64).reshape(-1, 3)
    heading = p[:, 2] + 0.5 * v[:, 2] * dt
    c, s = np.cos(heading), np.sin(heading)
    k = dt * _sinc_half(v[:, 2], dt)
    p[:, 0] += k * (c * v[:, 0] - s * v[:, 1])
    p[:, 1] += k * (s * v[:, 0] + c * v[:, 1])
    p[:, 2] += v[:, 2] * dt
    return p


def object_pose_from_robots(grasps: list[dict[str, Any]], states: npt.ArrayLike, psi_hint: float = 0.0) -> FloatArray:
    """The object pose ``[x, y, psi]`` that best fits the robots' end effectors.

    ``grasps``: the scenario's ``team["object"]["grasps"]`` (``point``, ``angle`` per
    robot); ``states (n, 6)``. Each robot's EE gives ``psi_i = phi + q1 + q3 - gamma_i -
    pi`` (grasp orientation constraint) and ``p_i = ee_i - R(psi) r_i`` (grasp position
    constraint); the result is their mean (the least-squares fit, ``psi`` by a circular
    mean unwrapped next to ``psi_hint``). Exact when the grasp constraints hold."""
    x = np.asarray(states, dtype=np.float64).reshape(-1, 6)
    if len(grasps) != len(x):
        raise ValueError(f"{len(x)} robot states for {len(grasps)} grasps")
    gamma = np.array([g["angle"] for g in grasps], dtype=np.float64)
    r = np.array([g["point"] for g in grasps], dtype=np.float64)
    psi_i = x[:, 2] + x[:, 3] + x[:, 5] - gamma - math.pi
    psi = float(psi_hint + np.mean(wrap_pi(psi_i - psi_hint)))
    arm = x[:, 2] + x[:, 3]
    ee = x[:, :2] + x[:, 4:5] * np.stack([np.cos(arm), np.sin(arm)], axis=1)
    c, s = math.cos(psi), math.sin(psi)
    offsets = np.stack([c * r[:, 0] - s * r[:, 1], s * r[:, 0] + c * r[:, 1]], axis=1)
    centre = np.mean(ee - offsets, axis=0)
    return np.array([centre[0], centre[1], psi])


class ScaledClock(Clock):
    """Wall time running ``factor`` times faster (for real-time tests and dry runs that
    share one clock between the runner and a mock team)."""

    def __init__(self, factor: float = 1.0) -> None:
        """A clock starting at 0 that runs ``factor`` times faster than wall time."""
        self.factor = float(factor)
        self._origin = time.monotonic()

    def now(self) -> float:
        """Scaled seconds since construction."""
        return (time.monotonic() - self._origin) * self.factor

    def sleep_until(self, deadline: float) -> None:
        """Sleeps (in wall time) until the scaled ``deadline``."""
        delay = (deadline - self.now()) / self.factor
        if delay > 0:
            time.sleep(delay)
