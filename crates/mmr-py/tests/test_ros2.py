"""mmr.adapters.ros2 on loopback: the runner drives a mock team node through the ROS 2
adapter (cmd_vel twists, 5-joint JointTrajectory commands, PoseStamped mocap poses,
JointState, Float64MultiArray obstacles) to the goal of hardware_2mmr with the grasp
kept, and the adapter publishes its plans as RViz markers. Skipped where rclpy is not installed (`pip install 'mmr-planner[ros2]'`)."""

import os
import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

pytest.importorskip(
    "rclpy", reason="rclpy is not installed: pip install 'mmr-planner[ros2]' (or -r crates/mmr-py/requirements-ros.txt)"
)

# Loopback only, and a domain no other test run uses (read by rclpy.init).
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_DOMAIN_ID"] = str(100 + os.getpid() % 100)

import mmr  # noqa: E402
import rclpy  # type: ignore[import-not-found,unused-ignore]  # noqa: E402
from conftest import SCENARIOS  # noqa: E402
from mmr.adapters import Runner, RunnerConfig, ScaledClock  # noqa: E402
from mmr.adapters.ros2 import MARKERS_TOPIC, MockTeam, RobotTopics, Ros2Adapter  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # type: ignore[import-untyped,import-not-found,unused-ignore]  # noqa: E402
from rclpy.node import Node  # type: ignore[import-untyped,import-not-found,unused-ignore]  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # type: ignore[import-untyped,import-not-found,unused-ignore]  # noqa: E402

# The ROS Python stack (lark, under rosidl_parser) imports deprecated stdlib modules.
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

# Real time: the solves run synchronously between two commands (loaded CI machines).
SPEED_UP = 1.0
NAMES = ["mmr0", "mmr1"]


@pytest.fixture(scope="module")
def ros() -> Iterator[None]:
    rclpy.init()
    yield
    rclpy.shutdown()


def wait_for_state(adapter: Ros2Adapter, seconds: float = 10.0) -> None:
    deadline = time.monotonic() + seconds
    while adapter.read_state() is None:
        assert time.monotonic() < deadline, "no state from the mock team"
        time.sleep(0.05)


def wait_for_obstacles(adapter: Ros2Adapter, count: int, seconds: float = 10.0) -> None:
    """The obstacle topic is a separate subscription: its first message may arrive after
    the first complete state (seen once on a loaded CI machine)."""
    deadline = time.monotonic() + seconds
    while len(adapter.read_obstacles()) < count:
        assert time.monotonic() < deadline, f"fewer than {count} obstacles from the mock team"
        time.sleep(0.05)


def test_topics() -> None:
    r = RobotTopics("a")
    assert (r.topic("cmd_vel"), r.topic("pose"), r.topic("joint_states")) == (
        "/a/cmd_vel",
        "/vicon/a/a",
        "/a/joint_states",
    )
    assert RobotTopics("b", pose="/mocap/{name}").topic("pose") == "/mocap/b"


def test_mock_team_reaches_the_goal_through_ros(ros: None) -> None:
    scenario = mmr.Scenario.from_file(SCENARIOS / "hardware_2mmr.yaml")
    regions = mmr.decompose(scenario)
    plan = mmr.plan(scenario, regions)
    start = plan.nodes[0].states
    clock = ScaledClock(SPEED_UP)
    team = MockTeam(NAMES, start, obstacles=scenario.dynamic_obstacles, clock=clock, period_s=0.005)
    adapter = Ros2Adapter(NAMES, clock=clock)
    # an RViz stand-in: every MarkerArray the adapter publishes
    listener = Node("marker_listener")
    markers: list[Any] = []
    listener.create_subscription(MarkerArray, MARKERS_TOPIC, markers.append, 100)
    executor = SingleThreadedExecutor()
    executor.add_node(listener)
    listening = threading.Event()

    def listen() -> None:
        while not listening.is_set():
            executor.spin_once(timeout_sec=0.01)

    listener_thread = threading.Thread(target=listen, daemon=True)
    listener_thread.start()
    try:
        deadline = time.monotonic() + 10.0
        while listener.count_publishers(MARKERS_TOPIC) < 1:
            assert time.monotonic() < deadline, "the marker publisher was not discovered"
            time.sleep(0.05)
        wait_for_state(adapter)
        m = adapter.read_state()
        assert m is not None
        # 5-joint round trip; the mocap yaw is wrapped (the runner unwraps it)
        difference = m.states - start
        difference[:, [2, 3, 5]] = mmr.adapters.wrap_pi(difference[:, [2, 3, 5]])
        np.testing.assert_allclose(difference, 0.0, atol=1e-9)
        wait_for_obstacles(adapter, 1)
        assert len(adapter.read_obstacles()) == 1
        runner = Runner(
            scenario,
            mmr.Nmpc(scenario, regions, plan),
            adapter,
            clock,
            RunnerConfig(stale_after_s=0.5, watchdog_s=1.5),
            plan.reference.duration_s,
        )
        # the true team's grasp residual, sampled while it runs
        model = mmr.FormationModel(scenario)
        grasps = scenario.to_dict()["team"]["object"]["grasps"]
        true_residuals: list[float] = []
        done = threading.Event()

        def sample() -> None:
            while not done.wait(0.05):
                x = team.rpr_states()
                true_residuals.append(
                    model.grasp_residual(
                        mmr.adapters.object_pose_from_robots(grasps, x, float(x[0, 2] + x[0, 3] + x[0, 5] - np.pi)), x
                    )
                )

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        started = time.monotonic()
        log = runner.run(start)
        done.set()
        sampler.join()
        print(
            f"hardware_2mmr over ROS 2: {time.monotonic() - started:.1f} s wall at x{SPEED_UP}, max grasp residual {np.max(log.grasp_residuals):.2e}"
        )
        print(f"true grasp residual max {max(true_residuals):.2e} over {len(true_residuals)} samples")
        assert log.outcome == "reached_goal", log.reason
        # the grasp of the true team is kept. In real time the bases hold their last twist
        # (and the arms their last rates) while a horizon is solved between two commands
        # (0.15 s or more here, longer on a loaded machine), so the team drifts slightly
        # from the plan (1e-3 to 3e-3 m measured, growing with the solve time) before the
        # next command corrects it; the simulated-adapter test, with no such latency, keeps
        # it below 1e-3. The bound is the paper's hardware grasp error (within 0.013 m,
        # its Fig. 12), rounded down to 1 cm.
        assert len(true_residuals) > 100 and max(true_residuals) < 1e-2
        # the measured one adds the skew of the asynchronous topics: robots moving at
        # ~v_op measured up to one mock period (5 ms) apart, plus delivery jitter
        assert np.max(log.grasp_residuals) < 1e-2
        true = team.rpr_states()
        pose = mmr.adapters.object_pose_from_robots(grasps, true, float(log.poses[-1, 2]))
        assert np.linalg.norm(pose[:2] - scenario.goal[:2]) <= scenario.goal_tolerance_m + 0.02
        # RViz markers: one array per replanning reached the listener (discovery was
        # waited for; a few may still be in flight at the end), each showing the team
        # where it was measured, its planned object path and the one obstacle estimate
        time.sleep(0.2)
        assert len(log.horizons) - 2 <= len(markers) <= len(log.horizons)
        measured = np.asarray(log.states)
        for array in markers:
            by_ns: dict[str, list[Any]] = {}
            assert array.markers[0].action == Marker.DELETEALL
            for m in array.markers[1:]:
                assert m.header.frame_id == "world" and m.action == Marker.ADD
                by_ns.setdefault(m.ns, []).append(m)
            assert {len(by_ns[k]) for k in ("bases", "base_paths")} == {len(NAMES)}
            assert len(by_ns["object_path"]) == 1 and len(by_ns["object_path"][0].points) > 2
            assert len(by_ns["obstacles"]) == len(by_ns["obstacle_predictions"]) == 1
            assert by_ns["obstacles"][0].scale.x >= 2.0 * scenario.dynamic_obstacles[0].radius - 1e-9
            bases = np.array([[m.pose.position.x, m.pose.position.y] for m in by_ns["bases"]])
            # the plan starts from the team as measured then (within the estimator's
            # prediction over its delay)
            gap = np.min(np.max(np.linalg.norm(measured[:, :, :2] - bases[None], axis=2), axis=1))
            assert gap < 0.05, gap
    finally:
        listening.set()
        listener_thread.join(timeout=2.0)
        executor.remove_node(listener)
        listener.destroy_node()
        adapter.close()
        team.close()


def test_a_silent_robot_is_lost(ros: None) -> None:
    scenario = mmr.Scenario.from_file(SCENARIOS / "hardware_2mmr.yaml")
    regions = mmr.decompose(scenario)
    plan = mmr.plan(scenario, regions)
    clock = ScaledClock(SPEED_UP)
    names = ["lost0", "lost1"]
    team = MockTeam(names, plan.nodes[0].states, clock=clock)
    adapter = Ros2Adapter(names, clock=clock, node_name="mmr_adapter_lost")
    try:
        wait_for_state(adapter)
        team.silenced.add(1)
        log = Runner(scenario, mmr.Nmpc(scenario, regions, plan), adapter, clock, RunnerConfig(stale_after_s=0.5)).run()
        assert log.outcome == "robot_lost" and "[1]" in log.reason
        # the bases were stopped
        time.sleep(0.1)
        np.testing.assert_array_equal(team.twist, 0.0)
    finally:
        adapter.close()
        team.close()
