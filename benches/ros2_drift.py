#!/usr/bin/env python3
"""Grasp drift of the true team over ROS 2 on loopback, the runner solving at each
replanning instant against solving ahead of it (:attr:`mmr.adapters.RunnerConfig.solve_ahead_s`).

Each run drives :class:`mmr.adapters.ros2.MockTeam` (the true team, integrating the
commands it receives) through :class:`mmr.adapters.ros2.Ros2Adapter` with
:class:`mmr.adapters.Runner` in real time on hardware_2mmr (or ``--scenario``), samples the
true team's grasp residual every 50 ms, and prints per run the outcome and the largest and
median residual. The modes alternate, ``--pairs`` times, so that the machine's load reaches
both alike.

Usage: .venv/bin/python benches/ros2_drift.py [--scenario hardware_2mmr] [--pairs 2]
[--ahead 0.5] (needs the `mmr` package and its ROS 2 extra:
``pip install -r crates/mmr-py/requirements-ros.txt``). Loopback only, a domain of its own.
"""

from __future__ import annotations

import argparse
import os
import threading
import time

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))

import mmr  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # type: ignore[import-untyped, import-not-found, unused-ignore]  # noqa: E402
from mmr.adapters import Runner, RunnerConfig, ScaledClock  # noqa: E402
from mmr.adapters.ros2 import MockTeam, Ros2Adapter  # noqa: E402


def one_run(scenario: mmr.Scenario, solve_ahead_s: float | None, tag: str) -> str:
    regions = mmr.decompose(scenario)
    plan = mmr.plan(scenario, regions)
    model = mmr.FormationModel(scenario)
    grasps = scenario.to_dict()["team"]["object"]["grasps"]
    names = [f"{tag}r{i}" for i in range(scenario.n_robots)]
    clock = ScaledClock(1.0)
    start = plan.nodes[0].states
    team = MockTeam(
        names, start, obstacles=scenario.dynamic_obstacles, clock=clock, period_s=0.005, node_name=f"{tag}_team"
    )
    adapter = Ros2Adapter(names, clock=clock, node_name=f"{tag}_adapter")
    try:
        deadline = time.monotonic() + 10.0
        while adapter.read_state() is None or len(adapter.read_obstacles()) < len(scenario.dynamic_obstacles):
            if time.monotonic() > deadline:
                raise SystemExit("no state from the mock team within 10 s")
            time.sleep(0.05)
        config = RunnerConfig(stale_after_s=0.5, watchdog_s=1.5, solve_ahead_s=solve_ahead_s)
        runner = Runner(scenario, mmr.Nmpc(scenario, regions, plan), adapter, clock, config, plan.reference.duration_s)
        residuals: list[float] = []
        done = threading.Event()

        def sample() -> None:
            while not done.wait(0.05):
                x = team.rpr_states()
                psi = float(x[0, 2] + x[0, 3] + x[0, 5] - np.pi)
                residuals.append(model.grasp_residual(mmr.adapters.object_pose_from_robots(grasps, x, psi), x))

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        log = runner.run(start)
        done.set()
        sampler.join()
    finally:
        adapter.close()
        team.close()
    mode = "at the instant" if solve_ahead_s is None else f"ahead by {solve_ahead_s} s"
    return (
        f"| {mode} | {log.outcome} | {1e3 * max(residuals):.2f} mm | {1e3 * float(np.median(residuals)):.2f} mm "
        f"| {len(residuals)} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="hardware_2mmr")
    ap.add_argument("--pairs", type=int, default=2)
    ap.add_argument("--ahead", type=float, default=0.5)
    args = ap.parse_args()
    scenario = mmr.Scenario.from_file(mmr.scenarios.path(args.scenario))
    rclpy.init()
    try:
        print("| solve | outcome | largest true grasp residual | median | samples |")
        print("|---|---|---|---|---|")
        for k in range(args.pairs):
            for ahead in (None, args.ahead):
                print(one_run(scenario, ahead, f"drift{k}{'a' if ahead else 'i'}"), flush=True)
    finally:
        rclpy.shutdown()


if __name__ == "__main__":
    main()
