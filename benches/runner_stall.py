#!/usr/bin/env python3
"""Command stall of the receding-horizon runner, solving at the replanning instant against
solving ahead of it (:attr:`mmr.adapters.RunnerConfig.solve_ahead_s`).

Each run drives a :class:`mmr.adapters.SimulatedAdapter` (given its scenario, so it
reports the true grasp error) with :class:`mmr.adapters.Runner` in real time on a
:class:`mmr.adapters.MonotonicClock`, and records the clock at every base command. Per
mode it prints one Markdown table row: the outcome, the commands sent, the median and the
largest interval between two commands, the stall (the largest interval less the control
period: how long the commands waited) over the whole run and after the first plan (the
first horizon is always solved at its instant: there is no plan to predict from), the
largest solve time of a horizon and the largest true grasp error. The run is cut at ``--time-limit`` seconds of the scenario's time.

Usage: .venv/bin/python benches/runner_stall.py [--scenario case1] [--time-limit 20]
[--ahead 0.5] (needs the `mmr` package installed; no other third-party packages).
"""

from __future__ import annotations

import argparse
import statistics
from typing import Any

import mmr
import numpy as np
from mmr.adapters import MonotonicClock, Runner, RunnerConfig, SimulatedAdapter


def run(scenario: mmr.Scenario, solve_ahead_s: float | None, time_limit_s: float) -> dict[str, Any]:
    regions = mmr.decompose(scenario)
    plan = mmr.plan(scenario, regions)
    clock = MonotonicClock()
    start = plan.nodes[0].states
    adapter = SimulatedAdapter(clock, start, scenario.dynamic_obstacles, scenario=scenario)
    sent: list[float] = []
    original = adapter.send_base_twists

    def send_base_twists(twists: Any) -> None:
        original(twists)
        sent.append(clock.now())

    adapter.send_base_twists = send_base_twists  # type: ignore[method-assign]
    nmpc = mmr.Nmpc(scenario, regions, plan)
    config = RunnerConfig(solve_ahead_s=solve_ahead_s, time_limit_s=time_limit_s)
    log = Runner(scenario, nmpc, adapter, clock, config, reference_duration_s=plan.reference.duration_s).run(start)
    gaps = np.diff(sent)
    # the settling ticks, then the first plan's: the gaps after it
    settle = round(config.settle_s / nmpc.tc)
    later = gaps[settle:]
    return {
        "mode": "at the instant" if solve_ahead_s is None else f"ahead by {solve_ahead_s} s",
        "outcome": log.outcome,
        "commands": len(sent),
        "median_ms": 1e3 * statistics.median(gaps),
        "max_ms": 1e3 * float(np.max(gaps)),
        "stall_ms": 1e3 * max(0.0, float(np.max(gaps)) - nmpc.tc),
        "later_stall_ms": 1e3 * max(0.0, float(np.max(later)) - nmpc.tc),
        "solve_max_ms": 1e3 * max(h["solve_s"] for h in log.horizons),
        "grasp_error_mm": 1e3 * float(np.nanmax(log.true_grasp_errors)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="case1", help="a scenario of mmr.scenarios (default case1)")
    parser.add_argument("--time-limit", type=float, default=20.0, help="scenario seconds per run (default 20)")
    parser.add_argument("--ahead", type=float, default=0.5, help="solve_ahead_s of the second run (default 0.5)")
    args = parser.parse_args()
    scenario = mmr.Scenario.from_file(mmr.scenarios.path(args.scenario))
    print(
        "| mode | outcome | commands | median interval (ms) | largest interval (ms) | stall (ms) "
        "| stall after the first plan (ms) | largest solve (ms) | largest true grasp error (mm) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for ahead in (None, args.ahead):
        r = run(scenario, ahead, args.time_limit)
        print(
            f"| {r['mode']} | {r['outcome']} | {r['commands']} | {r['median_ms']:.1f} | {r['max_ms']:.1f} "
            f"| {r['stall_ms']:.1f} | {r['later_stall_ms']:.1f} | {r['solve_max_ms']:.1f} | {r['grasp_error_mm']:.3f} |"
        )


if __name__ == "__main__":
    main()
