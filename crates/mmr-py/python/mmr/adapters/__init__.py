"""Hardware adapters and the receding-horizon runner.

* :class:`Adapter`: the interface of a team (measured formation and obstacle estimates
  in; body-frame base twists, RPR arm commands and stop out), see :mod:`.base` for the
  conventions.
* :class:`Runner`: the online loop (plan every ``Te``, stream at the control period,
  fallback, stale-measurement / lost-robot / watchdog stops), planning from a fused,
  delay-compensated estimate with formation feedback between replans.
* :class:`SimulatedAdapter`: an in-process plant for tests and dry runs (given its
  scenario, it reports the truth: :class:`TruthSample`).
* :mod:`mmr.adapters.ros2` (optional extra ``mmr[ros2]``): the ROS 2 adapter; import it
  explicitly, it needs ``rclpy``.
"""

from .base import (
    Adapter,
    Clock,
    FakeClock,
    FormationMeasurement,
    MonotonicClock,
    ObstacleEstimate,
    PlanView,
    ScaledClock,
    TruthSample,
    integrate_twist,
    object_pose_from_robots,
    world_to_body,
    wrap_pi,
)
from .runner import DEFAULT_MEASUREMENT_STD, PlannerLike, RunLog, Runner, RunnerConfig
from .simulated import SimulatedAdapter

__all__ = [
    "DEFAULT_MEASUREMENT_STD",
    "Adapter",
    "Clock",
    "FakeClock",
    "FormationMeasurement",
    "MonotonicClock",
    "ObstacleEstimate",
    "PlanView",
    "PlannerLike",
    "RunLog",
    "Runner",
    "RunnerConfig",
    "ScaledClock",
    "SimulatedAdapter",
    "TruthSample",
    "integrate_twist",
    "object_pose_from_robots",
    "world_to_body",
    "wrap_pi",
]
