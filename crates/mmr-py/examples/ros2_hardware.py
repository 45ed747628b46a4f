"""Drives a team through the ROS 2 adapter (needs `pip install 'mmr-planner[ros2]'`).

    python crates/mmr-py/examples/ros2_hardware.py [SCENARIO] --robots mmr0 mmr1 [--mock]

On hardware: the robots' `/<name>/cmd_vel`, `/<name>/arm_controller/joint_trajectory`,
`/<name>/joint_states`, the mocap poses `/vicon/<name>/<name>` and the obstacle estimates
`/mmr/obstacles` (see mmr.adapters.ros2). With `--mock` a mock team node started in this
process stands in for the robots (loopback: set ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
and a ROS_DOMAIN_ID of your own). Ctrl-C stops every robot.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import mmr
import numpy as np
from mmr.adapters import MonotonicClock, Runner, RunnerConfig
from mmr.adapters.ros2 import MockTeam, Ros2Adapter

REPO = Path(__file__).resolve().parents[3]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(REPO / "scenarios" / "hardware_2mmr.yaml"))
    parser.add_argument("--robots", nargs="+", default=["mmr0", "mmr1"])
    parser.add_argument("--mock", action="store_true", help="run against an in-process mock team")
    parser.add_argument("--control-period", type=float, default=None, help="command period (s), a divisor of Tc")
    args = parser.parse_args()
    scenario = mmr.Scenario.from_file(args.scenario)
    regions = mmr.decompose(scenario)
    plan = mmr.plan(scenario, regions)
    clock = MonotonicClock()
    team = (
        MockTeam(args.robots, plan.nodes[0].states, obstacles=scenario.dynamic_obstacles, clock=clock)
        if args.mock
        else None
    )
    adapter = Ros2Adapter(args.robots, clock=clock)
    try:
        print("waiting for the robots' poses and joint states ...")
        while adapter.read_state() is None:
            time.sleep(0.1)
        m = adapter.read_state()
        assert m is not None
        start = plan.nodes[0].states
        print(
            f"start formation offset (max |measured - plan| of x, y): {np.max(np.abs(m.states[:, :2] - start[:, :2])):.3f} m"
        )
        # The planner starts from the measured formation, not the plan's start node.
        pose = mmr.adapters.object_pose_from_robots(
            scenario.to_dict()["team"]["object"]["grasps"], m.states, float(scenario.start[2])
        )
        nmpc = mmr.Nmpc(scenario, regions, plan, pose, m.states)
        runner = Runner(
            scenario,
            nmpc,
            adapter,
            clock,
            RunnerConfig(control_period_s=args.control_period),
            plan.reference.duration_s,
        )
        log = runner.run(start)
        print(f"{log.outcome}: {log.reason}; max measured grasp residual {np.max(log.grasp_residuals):.2e}")
    except KeyboardInterrupt:
        print("interrupted: stopping the robots")
    finally:
        adapter.close()
        if team is not None:
            team.close()


if __name__ == "__main__":
    main()
