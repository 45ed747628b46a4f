#!/usr/bin/env python3
"""The hardware path under measurement noise and command delay: how well the team holds
the grasp on its TRUE states.

Each run drives a :class:`mmr.adapters.SimulatedAdapter` (given its scenario, so it
reports the truth) with :class:`mmr.adapters.Runner` on a :class:`mmr.adapters.FakeClock`,
Gaussian noise of standard deviation NOISE on all six state components of every robot
(m for x, y, q2; rad for phi, q1, q3) and every command delayed by DELAY. Per scenario and
noise/delay level it prints one Markdown table row: the outcomes over the seeds, the
largest true grasp error over all ticks of all runs (max-norm of the grasp residual of the
true states at the object pose fitted to them), the ticks whose true shapes touched an
obstacle or the world bounds (:func:`mmr.collision_margins`), and the delay the runner
measured (median over the runs of the delay at the end of the run). With estimation the
team first settles (``RunnerConfig.settle_s``); the scenario's time 0, when its dynamic
obstacles are where the scenario puts them, is the end of the settling.

Usage: .venv/bin/python benches/hardware_noise.py [--seeds 10] [--baseline]
[--scenarios case1 case2 ...] [--levels 0.005:0.05 0.01:0.1] [--obstacle-positions-only STD]
[--out FILE]
(`--baseline`: the runner without estimation, feedback or delay compensation,
``RunnerConfig(estimate=False)``; `--obstacle-positions-only STD`: the adapter reports
obstacle positions with noise STD (m) and no velocities, the runner estimates them,
``RunnerConfig(estimate_obstacle_velocity=True)``). Needs the `mmr` package installed (scripts/test builds
it); no other third-party packages.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import mmr
import numpy as np
from mmr.adapters import FakeClock, Runner, RunnerConfig, SimulatedAdapter

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ["case1", "case2", "case3", "comparison", "hardware_2mmr"]
LEVELS = ["0.005:0.05", "0.01:0.1"]


def run_one(
    scenario: mmr.Scenario,
    regions: mmr.FreeRegions,
    plan: mmr.GlobalPlan,
    noise: float,
    delay: float,
    seed: int,
    baseline: bool,
    obstacle_noise: float | None,
) -> dict[str, object]:
    """One run; its outcome, true grasp error max (m / rad), collision ticks and measured delay."""
    clock = FakeClock()
    positions_only = obstacle_noise is not None
    config = RunnerConfig(
        estimate=not baseline, estimate_obstacle_velocity=positions_only, obstacle_position_std=obstacle_noise or 0.02
    )
    # the scenario's time 0 (its obstacles' start) is when planning starts, after settling
    origin = 0.0 if baseline else config.settle_s
    adapter = SimulatedAdapter(
        clock,
        plan.nodes[0].states,
        scenario.dynamic_obstacles,
        delay_s=delay,
        noise_std=noise,
        seed=seed,
        t_origin=origin,
        scenario=scenario,
        obstacle_noise_std=obstacle_noise or 0.0,
        obstacle_velocity=not positions_only,
    )
    runner = Runner(
        scenario,
        mmr.Nmpc(scenario, regions, plan),
        adapter,
        clock,
        config,
        reference_duration_s=plan.reference.duration_s,
    )
    log = runner.run(plan.nodes[0].states)
    return {
        "outcome": log.outcome,
        "reason": log.reason,
        "error": float(np.max(log.true_grasp_errors)),
        "collisions": log.collisions,
        "delay": float(log.delays[-1]) if len(log.delays) else float("nan"),
        "t": float(log.t[-1]),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--baseline", action="store_true")
    parser.add_argument("--scenarios", nargs="+", default=SCENARIOS)
    parser.add_argument("--levels", nargs="+", default=LEVELS, help="NOISE:DELAY pairs (m or rad : s)")
    parser.add_argument(
        "--obstacle-positions-only",
        type=float,
        default=None,
        metavar="STD",
        help="obstacles seen as positions with this noise (m), velocities estimated",
    )
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    args = parser.parse_args()
    mode = (
        "baseline (raw measurement, open loop between replans)"
        if args.baseline
        else "estimation + feedback + delay compensation"
    )
    if args.obstacle_positions_only is not None:
        mode += f"; obstacles seen as positions only ({args.obstacle_positions_only * 1e3:g} mm noise), velocities estimated"
    lines = [
        f"runner: {mode}; {args.seeds} seeds per row",
        "",
        "| scenario | noise / delay | outcomes | true grasp error, max | collisions (ticks) | measured delay (median) |",
        "|---|---|---|---|---|---|",
    ]
    print("\n".join(lines), flush=True)
    for name in args.scenarios:
        scenario = mmr.Scenario.from_file(ROOT / "scenarios" / f"{name}.yaml")
        regions = mmr.decompose(scenario)
        plan = mmr.plan(scenario, regions)
        for level in args.levels:
            noise, delay = (float(v) for v in level.split(":"))
            started = time.perf_counter()
            runs = [
                run_one(scenario, regions, plan, noise, delay, seed, args.baseline, args.obstacle_positions_only)
                for seed in range(args.seeds)
            ]
            outcomes: dict[str, int] = {}
            for r in runs:
                outcomes[str(r["outcome"])] = outcomes.get(str(r["outcome"]), 0) + 1
            counts = ", ".join(f"{v} {k}" for k, v in sorted(outcomes.items()))
            error = max(float(str(r["error"])) for r in runs)
            collisions = sum(int(str(r["collisions"])) for r in runs)
            delays = [float(str(r["delay"])) for r in runs]
            measured = "-" if all(math.isnan(d) for d in delays) else f"{statistics.median(delays) * 1e3:.0f} ms"
            row = f"| {name} | {noise * 1e3:g} mm, {noise * 1e3:g} mrad / {delay * 1e3:g} ms | {counts} | {error * 1e3:.1f} mm | {collisions} | {measured} |"
            lines.append(row)
            print(row, flush=True)
            for r in runs:
                if r["outcome"] != "reached_goal":
                    print(f"    {name} {level}: {r['outcome']}: {r['reason']}", file=sys.stderr)
            print(f"    ({time.perf_counter() - started:.0f} s wall)", file=sys.stderr, flush=True)
    if args.out is not None:
        args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
