"""The ROS 2 adapter (optional extra: ``pip install mmr[ros2]``, which brings ``rclpy``
and the message packages from PyPI) and a mock team node for tests and dry runs.

Topics per robot (names are templates with ``{name}``, see :class:`RobotTopics`):

* ``/{name}/cmd_vel`` — ``geometry_msgs/Twist``, published: the body-frame twist
  (``linear.x``, ``linear.y``, ``angular.z``) of the mecanum base;
* ``/{name}/arm_controller/joint_trajectory`` — ``trajectory_msgs/JointTrajectory``,
  published: one point in the arm's 5-joint space (Table 1; the RPR target mapped by
  :meth:`mmr.ArmModel.from_rpr` at the constant EE height) with positions, velocities
  (the change from the previous target over the period) and ``time_from_start`` = the
  control period, then a second point continuing at those velocities for ``hold_s``: a
  late command (e.g. during a replanning solve) finds the arms moving on like the bases,
  which hold their last twist, so the formation stays rigid;
* ``/vicon/{name}/{name}`` — ``geometry_msgs/PoseStamped``, subscribed: the base pose
  from motion capture (x, y and the yaw of the orientation);
* ``/{name}/joint_states`` — ``sensor_msgs/JointState``, subscribed: the arm joints,
  picked by name (``joint_names``; a joint not in the message reads 0, e.g. the fixed
  joint 5 of the hardware arm), mapped to RPR by :meth:`mmr.ArmModel.to_rpr`.

What the runner plans: ``/mmr/markers`` — ``visualization_msgs/MarkerArray``, published
after every replanning (:meth:`Ros2Adapter.show`) in the motion-capture frame
(``frame_id``, default ``world``) for RViz: a ``DELETEALL`` marker, then namespace
``object_path`` (the planned object centre over the horizon, a line strip), ``base_paths``
(one line strip per robot), ``bases`` (an arrow per robot at its planned pose now),
``obstacles`` (a cylinder per obstacle estimate) and ``obstacle_predictions`` (each
estimate's constant-velocity path over the horizon). Colours say what is followed: the
object path is green for a solved plan, orange for the previous plan's fallback tail and
red for a stop.

Dynamic obstacles: ``/mmr/obstacles`` — ``std_msgs/Float64MultiArray``, subscribed, one
row ``[x, y, vx, vy, radius]`` per obstacle (``data`` row-major, 5 values per
obstacle, slot order; world frame, m and m/s).

Stamps are the arrival times on the adapter's clock (robust to clock skew between
machines): a robot is *lost* when its pose or joint state stops arriving. The adapter
spins its own node on a background thread; ``read_state`` returns the latest data.
"""

from __future__ import annotations

import importlib.util
import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

if importlib.util.find_spec("rclpy") is None:  # pragma: no cover - where rclpy is missing
    raise ImportError("mmr.adapters.ros2 needs rclpy and the ROS message packages: pip install 'mmr[ros2]'")

import rclpy  # type: ignore[import-untyped, import-not-found, unused-ignore]
from geometry_msgs.msg import Point, PoseStamped, Twist  # type: ignore[import-untyped, import-not-found, unused-ignore]
from rclpy.executors import SingleThreadedExecutor  # type: ignore[import-untyped, import-not-found, unused-ignore]
from rclpy.node import Node  # type: ignore[import-untyped, import-not-found, unused-ignore]
from sensor_msgs.msg import JointState  # type: ignore[import-untyped, import-not-found, unused-ignore]
from std_msgs.msg import Float64MultiArray, MultiArrayDimension  # type: ignore[import-untyped, import-not-found, unused-ignore]
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # type: ignore[import-untyped, import-not-found, unused-ignore]
from visualization_msgs.msg import Marker, MarkerArray  # type: ignore[import-untyped, import-not-found, unused-ignore]

from .. import DEFAULT_EE_HEIGHT_M, ArmModel, DynamicObstacle
from .base import (
    Adapter,
    Clock,
    FloatArray,
    FormationMeasurement,
    MonotonicClock,
    ObstacleEstimate,
    PlanView,
    integrate_twist,
)

OBSTACLES_TOPIC = "/mmr/obstacles"
"""The default obstacle estimate topic."""
MARKERS_TOPIC = "/mmr/markers"
"""The default topic of the RViz markers of the runner's plans."""
_FOLLOWED_COLOUR = {"plan": (0.1, 0.7, 0.2), "tail": (0.95, 0.55, 0.1), "stop": (0.9, 0.1, 0.1)}
DEFAULT_JOINT_NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5")
"""The default names of the arm's 5 joints in JointState / JointTrajectory."""


@dataclass(frozen=True)
class RobotTopics:
    """The topic names of one robot (``{name}`` is replaced by ``name``)."""

    name: str
    """Robot name (namespace and motion-capture subject)."""
    cmd_vel: str = "/{name}/cmd_vel"
    """Base twist commands (``geometry_msgs/Twist``)."""
    arm_command: str = "/{name}/arm_controller/joint_trajectory"
    """Arm commands (``trajectory_msgs/JointTrajectory``)."""
    pose: str = "/vicon/{name}/{name}"
    """Motion-capture base pose (``geometry_msgs/PoseStamped``)."""
    joint_states: str = "/{name}/joint_states"
    """Arm joint states (``sensor_msgs/JointState``)."""

    def topic(self, which: str) -> str:
        """The resolved name of topic ``which`` (a field name)."""
        template: str = getattr(self, which)
        return template.format(name=self.name)


def yaw_of(q: Any) -> float:
    """Yaw (rad) of a ``geometry_msgs/Quaternion``."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def ensure_init() -> None:
    """Initialises rclpy once (uses ``ROS_DOMAIN_ID`` and friends from the environment)."""
    if not rclpy.ok():
        rclpy.init()


class _Spinner:
    """A node spun by its own executor on a daemon thread."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(node)
        self.thread = threading.Thread(target=self._spin, name=f"spin-{node.get_name()}", daemon=True)
        self.running = True
        self.thread.start()

    def _spin(self) -> None:
        while self.running and rclpy.ok():
            self.executor.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        self.running = False
        self.thread.join(timeout=2.0)
        self.executor.remove_node(self.node)
        self.node.destroy_node()


class Ros2Adapter(Adapter):
    """A team of MMRs on ROS 2 (see the module docs for the topics)."""

    def __init__(
        self,
        robots: Sequence[str | RobotTopics],
        *,
        arm: ArmModel | None = None,
        joint_names: Sequence[str] = DEFAULT_JOINT_NAMES,
        ee_height: float = DEFAULT_EE_HEIGHT_M,
        obstacles_topic: str = OBSTACLES_TOPIC,
        clock: Clock | None = None,
        node_name: str = "mmr_adapter",
        hold_s: float = 0.5,
        markers_topic: str = MARKERS_TOPIC,
        frame_id: str = "world",
    ) -> None:
        """Subscribes and advertises the topics of ``robots`` (names or
        :class:`RobotTopics`). ``arm`` (default the hardware arm) maps RPR to the 5 joints
        ``joint_names`` at EE height ``ee_height``; ``clock`` stamps arrivals (give the
        runner the same clock). The plan markers go to ``markers_topic`` in ``frame_id``
        (the motion-capture frame)."""
        ensure_init()
        self.robots = [r if isinstance(r, RobotTopics) else RobotTopics(r) for r in robots]
        self.arm = arm if arm is not None else ArmModel.hardware()
        self.joint_names = list(joint_names)
        self.ee_height = float(ee_height)
        self.clock = clock if clock is not None else MonotonicClock()
        self.hold_s = float(hold_s)
        self.frame_id = str(frame_id)
        n = len(self.robots)
        self._lock = threading.Lock()
        self._base: list[tuple[float, float, float] | None] = [None] * n
        self._rpr: list[tuple[float, float, float] | None] = [None] * n
        self._base_stamp = np.full(n, -math.inf)
        self._joint_stamp = np.full(n, -math.inf)
        self._obstacles: list[ObstacleEstimate] = []
        self._last_qf: list[FloatArray | None] = [None] * n
        node = Node(node_name)
        self._cmd = [node.create_publisher(Twist, r.topic("cmd_vel"), 10) for r in self.robots]
        self._arm_pub = [node.create_publisher(JointTrajectory, r.topic("arm_command"), 10) for r in self.robots]
        for i, r in enumerate(self.robots):
            node.create_subscription(PoseStamped, r.topic("pose"), lambda msg, i=i: self._on_pose(i, msg), 10)
            node.create_subscription(JointState, r.topic("joint_states"), lambda msg, i=i: self._on_joints(i, msg), 10)
        node.create_subscription(Float64MultiArray, obstacles_topic, self._on_obstacles, 10)
        self._markers = node.create_publisher(MarkerArray, markers_topic, 10)
        self._node = node
        self._spinner = _Spinner(node)

    # -- subscriptions ------------------------------------------------------------------
    def _on_pose(self, i: int, msg: Any) -> None:
        p = msg.pose
        with self._lock:
            self._base[i] = (p.position.x, p.position.y, yaw_of(p.orientation))
            self._base_stamp[i] = self.clock.now()

    def _on_joints(self, i: int, msg: Any) -> None:
        by_name = dict(zip(msg.name, msg.position))
        qf = np.array([by_name.get(j, 0.0) for j in self.joint_names], dtype=np.float64)
        r = self.arm.to_rpr(qf)
        with self._lock:
            self._rpr[i] = (float(r[0]), float(r[1]), float(r[2]))
            self._joint_stamp[i] = self.clock.now()
            if self._last_qf[i] is None:
                self._last_qf[i] = qf

    def _on_obstacles(self, msg: Any) -> None:
        data = np.asarray(msg.data, dtype=np.float64).reshape(-1, 5)
        with self._lock:
            self._obstacles = [
                ObstacleEstimate(position=row[:2].copy(), velocity=row[2:4].copy(), radius=float(row[4]))
                for row in data
            ]

    # -- Adapter ------------------------------------------------------------------------
    @property
    def n_robots(self) -> int:
        """Number of robots n."""
        return len(self.robots)

    def read_state(self) -> FormationMeasurement | None:
        """The latest poses and joints, ``None`` until every robot has sent both."""
        with self._lock:
            if any(b is None for b in self._base) or any(r is None for r in self._rpr):
                return None
            states = np.array([[*b, *r] for b, r in zip(self._base, self._rpr)], dtype=np.float64)  # type: ignore[misc]
            stamps = np.minimum(self._base_stamp, self._joint_stamp)
        return FormationMeasurement(t=float(np.max(stamps)), states=states, stamps=stamps)

    def read_obstacles(self) -> list[ObstacleEstimate]:
        """The latest obstacle estimates."""
        with self._lock:
            return list(self._obstacles)

    def send_base_twists(self, twists: FloatArray) -> None:
        """Publishes one ``Twist`` per robot."""
        for pub, v in zip(self._cmd, np.asarray(twists, dtype=np.float64).reshape(-1, 3)):
            msg = Twist()
            msg.linear.x, msg.linear.y, msg.angular.z = float(v[0]), float(v[1]), float(v[2])
            pub.publish(msg)

    def send_arm_commands(self, positions: FloatArray, velocities: FloatArray, duration: float) -> None:
        """Publishes one ``JointTrajectory`` point per robot in the 5-joint space."""
        for i, (pub, q) in enumerate(zip(self._arm_pub, np.asarray(positions, dtype=np.float64).reshape(-1, 3))):
            q3 = 0.0 if self.arm.wrist_roll_fixed is not None and abs(q[2]) < 1e-6 else float(q[2])
            qf = self.arm.from_rpr(float(q[0]), float(q[1]), q3, self.ee_height)
            with self._lock:
                last = self._last_qf[i]
                self._last_qf[i] = qf
            rate = np.zeros(5) if last is None or duration <= 0 else (qf - last) / duration
            seconds = max(float(duration), 0.0)
            msg = JointTrajectory()
            msg.joint_names = list(self.joint_names)
            msg.points = [_point(qf, rate, seconds), _point(qf + rate * self.hold_s, rate, seconds + self.hold_s)]
            pub.publish(msg)

    def show(self, view: PlanView) -> None:
        """Publishes the plan of one replanning as a ``MarkerArray`` (see the module docs)."""
        self._markers.publish(plan_markers(view, self.frame_id, self._node.get_clock().now().to_msg()))

    def stop(self) -> None:
        """Publishes zero twists to every base (arms keep their last targets)."""
        self.send_base_twists(np.zeros((self.n_robots, 3)))

    def close(self) -> None:
        """Stops the robots and destroys the node."""
        self.stop()
        self._spinner.close()


def plan_markers(view: PlanView, frame_id: str, stamp: Any) -> Any:
    """The ``MarkerArray`` of one plan (see the module docs): z = 0, metres."""
    out = MarkerArray()
    clear = Marker()
    clear.header.frame_id = frame_id
    clear.header.stamp = stamp
    clear.action = Marker.DELETEALL
    markers = [clear]

    def marker(ns: str, ident: int, kind: int, rgb: tuple[float, float, float], alpha: float = 1.0) -> Any:
        m = Marker()
        m.header.frame_id = frame_id
        m.header.stamp = stamp
        m.ns, m.id, m.type, m.action = ns, ident, kind, Marker.ADD
        m.pose.orientation.w = 1.0
        m.color.r, m.color.g, m.color.b, m.color.a = (*rgb, alpha)
        markers.append(m)
        return m

    def points(xy: Any) -> list[Any]:
        return [Point(x=float(p[0]), y=float(p[1]), z=0.0) for p in xy]

    path = marker("object_path", 0, Marker.LINE_STRIP, _FOLLOWED_COLOUR.get(view.executed, (0.5, 0.5, 0.5)))
    path.scale.x = 0.03
    path.points = points(np.asarray(view.poses)[:, :2])
    states = np.asarray(view.states)
    for i in range(states.shape[1]):
        strip = marker("base_paths", i, Marker.LINE_STRIP, (0.3, 0.3, 0.8), 0.8)
        strip.scale.x = 0.02
        strip.points = points(states[:, i, :2])
        arrow = marker("bases", i, Marker.ARROW, (0.3, 0.3, 0.8))
        x, y, phi = (float(v) for v in states[0, i, :3])
        arrow.pose.position.x, arrow.pose.position.y = x, y
        arrow.pose.orientation.z, arrow.pose.orientation.w = math.sin(phi / 2), math.cos(phi / 2)
        arrow.scale.x, arrow.scale.y, arrow.scale.z = 0.3, 0.05, 0.05
    for k, o in enumerate(view.obstacles):
        p, v, r = np.asarray(o.position, dtype=np.float64), np.asarray(o.velocity, dtype=np.float64), float(o.radius)
        disc = marker("obstacles", k, Marker.CYLINDER, (0.9, 0.1, 0.1), 0.7)
        disc.pose.position.x, disc.pose.position.y = float(p[0]), float(p[1])
        disc.scale.x = disc.scale.y = 2.0 * r
        disc.scale.z = 0.5
        ahead = marker("obstacle_predictions", k, Marker.LINE_STRIP, (0.9, 0.1, 0.1), 0.5)
        ahead.scale.x = 0.02
        ahead.points = points([p, p + view.horizon_s * v])
    out.markers = markers
    return out


def _point(positions: FloatArray, velocities: FloatArray, seconds: float) -> Any:
    point = JointTrajectoryPoint()
    point.positions = [float(v) for v in positions]
    point.velocities = [float(v) for v in velocities]
    point.time_from_start.sec = int(seconds)
    point.time_from_start.nanosec = int(round((seconds - int(seconds)) * 1e9))
    return point


class MockTeam:
    """A mock team node: integrates the ``cmd_vel`` twists of every base exactly
    (:func:`~mmr.adapters.integrate_twist`), moves each arm linearly through the points
    of its last ``JointTrajectory`` (by their ``time_from_start``), and publishes the poses
    (``PoseStamped``), the joint states and the obstacles of ``obstacles`` (true motion)
    every ``period_s`` of ``clock``. For tests and dry runs of the ROS 2 adapter."""

    def __init__(
        self,
        robots: Sequence[str | RobotTopics],
        initial_states: npt.ArrayLike,
        *,
        obstacles: Sequence[DynamicObstacle] = (),
        arm: ArmModel | None = None,
        joint_names: Sequence[str] = DEFAULT_JOINT_NAMES,
        ee_height: float = DEFAULT_EE_HEIGHT_M,
        obstacles_topic: str = OBSTACLES_TOPIC,
        clock: Clock | None = None,
        period_s: float = 0.01,
        node_name: str = "mmr_mock_team",
    ) -> None:
        """A team at ``initial_states (n, 6)`` (RPR joints) publishing every ``period_s``."""
        ensure_init()
        self.robots = [r if isinstance(r, RobotTopics) else RobotTopics(r) for r in robots]
        self.arm = arm if arm is not None else ArmModel.hardware()
        self.joint_names = list(joint_names)
        self.clock = clock if clock is not None else MonotonicClock()
        self.period_s = float(period_s)
        x = np.asarray(initial_states, dtype=np.float64).reshape(-1, 6)
        self.base = x[:, :3].copy()
        self.qf = np.array([self.arm.from_rpr(float(r[3]), float(r[4]), float(r[5]), ee_height) for r in x])
        n = len(self.robots)
        self.twist = np.zeros((n, 3))
        self._trajectory: list[tuple[list[float], FloatArray]] = [([], np.zeros((0, 5))) for _ in range(n)]
        self._obstacles = list(obstacles)
        self._t = self.clock.now()
        self._t0 = self._t
        self._lock = threading.Lock()
        self.silenced: set[int] = set()
        """Robots whose measurements are not published (fault injection)."""
        node = Node(node_name)
        self._pose_pub = [node.create_publisher(PoseStamped, r.topic("pose"), 10) for r in self.robots]
        self._joint_pub = [node.create_publisher(JointState, r.topic("joint_states"), 10) for r in self.robots]
        self._obstacle_pub = node.create_publisher(Float64MultiArray, obstacles_topic, 10)
        for i, r in enumerate(self.robots):
            node.create_subscription(Twist, r.topic("cmd_vel"), lambda msg, i=i: self._on_twist(i, msg), 10)
            node.create_subscription(JointTrajectory, r.topic("arm_command"), lambda msg, i=i: self._on_arm(i, msg), 10)
        self._running = True
        self._spinner = _Spinner(node)
        self._thread = threading.Thread(target=self._loop, name="mock-team", daemon=True)
        self._thread.start()

    def _arm_at(self, i: int, t: float) -> FloatArray:
        """Arm ``i``'s joints at time ``t`` on its trajectory (held after the last point)."""
        times, points = self._trajectory[i]
        if not times:
            return self.qf[i]
        return np.array([np.interp(t, times, points[:, j]) for j in range(points.shape[1])])

    def _advance(self, t: float) -> None:
        dt = t - self._t
        if dt <= 0:
            return
        self.base = integrate_twist(self.base, self.twist, dt)
        for i in range(len(self.robots)):
            self.qf[i] = self._arm_at(i, t)
        self._t = t

    def _on_twist(self, i: int, msg: Any) -> None:
        with self._lock:
            self._advance(self.clock.now())
            self.twist[i] = (msg.linear.x, msg.linear.y, msg.angular.z)

    def _on_arm(self, i: int, msg: Any) -> None:
        if not msg.points:
            return
        with self._lock:
            self._advance(self.clock.now())
            times = [self._t]
            rows = [self.qf[i].copy()]
            for point in msg.points:
                by_name = dict(zip(msg.joint_names, point.positions))
                times.append(self._t + max(point.time_from_start.sec + 1e-9 * point.time_from_start.nanosec, 1e-9))
                rows.append(np.array([by_name.get(j, self.qf[i][k]) for k, j in enumerate(self.joint_names)]))
            self._trajectory[i] = (times, np.asarray(rows))

    def rpr_states(self) -> FloatArray:
        """The true team state ``(n, 6)`` with RPR joints."""
        with self._lock:
            self._advance(self.clock.now())
            rows = [[*self.base[i], *self.arm.to_rpr(self.qf[i])[:3]] for i in range(len(self.robots))]
        return np.asarray(rows, dtype=np.float64)

    def _publish(self) -> None:
        with self._lock:
            self._advance(self.clock.now())
            base, qf, t = self.base.copy(), self.qf.copy(), self._t - self._t0
        for i, (pose_pub, joint_pub) in enumerate(zip(self._pose_pub, self._joint_pub)):
            if i in self.silenced:
                continue
            msg = PoseStamped()
            msg.header.frame_id = "world"
            msg.pose.position.x, msg.pose.position.y = float(base[i, 0]), float(base[i, 1])
            msg.pose.orientation.z, msg.pose.orientation.w = math.sin(base[i, 2] / 2), math.cos(base[i, 2] / 2)
            pose_pub.publish(msg)
            js = JointState()
            js.name = list(self.joint_names)
            js.position = [float(v) for v in qf[i]]
            joint_pub.publish(js)
        if self._obstacles:
            rows = [[*o.position_at(t), *o.velocity_at(t), o.radius] for o in self._obstacles]
            out = Float64MultiArray()
            out.layout.dim = [
                MultiArrayDimension(label="obstacle", size=len(rows), stride=5 * len(rows)),
                MultiArrayDimension(label="x_y_vx_vy_r", size=5, stride=5),
            ]
            out.data = [float(v) for row in rows for v in row]
            self._obstacle_pub.publish(out)

    def _loop(self) -> None:
        deadline = self.clock.now()
        while self._running and rclpy.ok():
            self._publish()
            deadline += self.period_s
            self.clock.sleep_until(deadline)

    def close(self) -> None:
        """Stops publishing and destroys the node."""
        self._running = False
        self._thread.join(timeout=2.0)
        self._spinner.close()
