#!/usr/bin/env python3
"""Team-size study of the online planner: per-horizon time split into iterations and the
cost of one iteration.

Runs `mmr run SCENARIO --no-render` on the scaling scenarios (`scenarios/scaling/nK.yaml`,
the case-1 map, and `scenarios/scaling/open_nK.yaml`, the open floor with one pillar) for
n = 2, 3, 4, 5, 6, 8, 10, `--runs` times each, and prints from their run.json:

* per team size: the median solve time per horizon, the median factorisations per
  horizon (`factorisations`: one per interior-point Newton iteration and per QP iteration) and the median time
  per factorisation (`summary.solve_per_factorisation_median_s`), each also as a ratio to
  n = 2; times are medians over the runs, the counts are the same in every run (the
  planner is deterministic) and a differing count is reported;
* the median iterations per horizon (by default: the Newton iterations of the horizons the
  interior-point method solved alone, those not marked `sqp_fallback`; with `--nmpc`, of
  all horizons);
* the exponent p of a least-squares fit `value ~ n^p` over the team sizes (p = 1:
  growth in proportion to the team);
* a least-squares straight line `value ~ a + b n` over the team sizes: its slope b (per
  added robot), intercept a, coefficient of determination R^2, the largest deviation of a
  team size from the line relative to its value, and the increments per added robot between
  neighbouring team sizes (min to max); constant increments are linear growth with an
  offset, which p alone does not show (an offset a < 0 makes p > 1);
* the median iterations of the horizons not marked `sqp_fallback` (by default the Newton
  iterations of the horizons the interior-point method solved alone), by how many
  constraints changed activity between the warm start and the plan
  (`horizons[].active_set_changes`): at equal changes they hardly depend on the team size.

Usage: python3 benches/scaling.py [--mmr target/release/mmr] [--runs 3] [--family map|open|both]
[--nmpc KEY=VALUE ...] (the binary: `cargo build --release -p mmr-cli`; `MMR_CLI` overrides
the default path). `--nmpc nlp_solver=sqp` or `--nmpc mode=rti` runs copies of the scenarios
with that `nmpc:` setting added (scenarios/README.md lists the settings). No third-party
packages are needed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
TEAMS = [2, 3, 4, 5, 6, 8, 10]
FAMILIES = {"map": "scenarios/scaling/n{n}.yaml", "open": "scenarios/scaling/open_n{n}.yaml"}
# bins of active_set_changes for the iteration table
BINS = [(0, 24), (25, 49), (50, 99), (100, None)]


def iterations(horizon: dict[str, Any]) -> int:
    """The iterations of a run.json horizon: Newton iterations of the interior-point method
    plus SQP iterations (one of the two is 0 unless the SQP took over)."""
    return int(horizon["newton_iterations"]) + int(horizon["sqp_iterations"])


def with_nmpc(scenario: Path, overrides: list[str], scratch: Path) -> Path:
    """`scenario`, or a copy of it with an `nmpc:` section of `overrides` (KEY=VALUE)."""
    if not overrides:
        return scenario
    text = scenario.read_text()
    if any(line.startswith("nmpc:") for line in text.splitlines()):
        sys.exit(f"error: {scenario} has its own nmpc: section; --nmpc cannot add one")
    pairs = []
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            sys.exit(f"error: --nmpc {item!r}: expected KEY=VALUE, e.g. nlp_solver=sqp")
        pairs.append(f"{key.strip()}: {value.strip()}")
    copy = scratch / f"{scenario.stem}_{'_'.join(o.replace('=', '-') for o in overrides)}.yaml"
    copy.write_text(text.rstrip("\n") + "\nnmpc: {" + ", ".join(pairs) + "}\n")
    return copy


def run_once(mmr: str, scenario: Path, out: Path) -> dict:
    """One `mmr run`; returns its run.json (exits on a failed run)."""
    proc = subprocess.run([mmr, "run", str(scenario), "--out", str(out), "--no-render"], capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"error: `mmr run {scenario}` exited with {proc.returncode}:\n{proc.stdout}{proc.stderr}")
    return json.loads((out / "run.json").read_text())


def power_exponent(ns: list[int], values: list[float]) -> float:
    """Least-squares slope of log(value) against log(n)."""
    xs = [math.log(n) for n in ns]
    ys = [math.log(v) for v in values]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)


def straight_line(ns: list[int], values: list[float]) -> dict[str, float]:
    """Least-squares line `value ~ a + b n`: slope b, intercept a, R^2, the largest
    |value - line| / value, and the smallest and largest increment per added robot."""
    mx, my = statistics.fmean(ns), statistics.fmean(values)
    b = sum((x - mx) * (y - my) for x, y in zip(ns, values)) / sum((x - mx) ** 2 for x in ns)
    a = my - b * mx
    ss_res = sum((y - a - b * x) ** 2 for x, y in zip(ns, values))
    ss_tot = sum((y - my) ** 2 for y in values)
    increments = [(y1 - y0) / (x1 - x0) for x0, x1, y0, y1 in zip(ns, ns[1:], values, values[1:])]
    return {
        "slope": b,
        "intercept": a,
        "r2": 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0,
        "deviation": max(abs(y - a - b * x) / y for x, y in zip(ns, values)),
        "increment_min": min(increments),
        "increment_max": max(increments),
    }


def median_or_zero(values: list[int]) -> float:
    return statistics.median(values) if values else 0.0


def bin_label(lo: int, hi: int | None) -> str:
    return f"{lo}+" if hi is None else f"{lo}-{hi}"


def study(mmr: str, family: str, runs: int, scratch: Path, overrides: list[str]) -> None:
    rows = []
    by_bin: dict[int, dict[tuple[int, int | None], list[int]]] = {}
    for n in TEAMS:
        scenario = with_nmpc(ROOT / FAMILIES[family].format(n=n), overrides, scratch)
        results = [run_once(mmr, scenario, scratch / f"{family}_n{n}_{r}") for r in range(runs)]
        summaries = [r["summary"] for r in results]
        factorisations = {s["factorisations_median"] for s in summaries}
        if len(factorisations) > 1:
            print(f"note: {scenario.name}: the median factorisations differ between runs: {sorted(factorisations)}")
        rows.append(
            {
                "n": n,
                "solve_ms": 1e3 * statistics.median(s["solve_median_s"] for s in summaries),
                "factorisations": summaries[0]["factorisations_median"],
                "per_factorisation_ms": 1e3
                * statistics.median(s["solve_per_factorisation_median_s"] for s in summaries),
                "goal": summaries[0]["time_to_goal_s"],
                "alone": median_or_zero(
                    [iterations(h) for h in results[0]["horizons"] if overrides or not h["sqp_fallback"]]
                ),
            }
        )
        bins: dict[tuple[int, int | None], list[int]] = {b: [] for b in BINS}
        for h in results[0]["horizons"]:
            if h["sqp_fallback"]:
                continue
            for lo, hi in BINS:
                if h["active_set_changes"] >= lo and (hi is None or h["active_set_changes"] <= hi):
                    bins[(lo, hi)].append(iterations(h))
        by_bin[n] = bins

    base = rows[0]
    setting = ", nmpc: {" + ", ".join(o.replace("=", ": ", 1) for o in overrides) + "}" if overrides else ""
    print(f"\n## {family}: {FAMILIES[family].format(n='K')}{setting}, {runs} run(s) each")
    alone = "iterations" if overrides else "Newton iterations alone"
    print(f"| n | median solve | factorisations | per factorisation | {alone} | time to goal |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['n']} | {r['solve_ms']:.2f} ms ({r['solve_ms'] / base['solve_ms']:.1f}x) "
            f"| {r['factorisations']:g} ({r['factorisations'] / base['factorisations']:.2f}x) "
            f"| {r['per_factorisation_ms']:.3f} ms ({r['per_factorisation_ms'] / base['per_factorisation_ms']:.1f}x) "
            f"| {r['alone']:g} | {r['goal']} s |"
        )
    ns = [r["n"] for r in rows]
    print(
        f"fit value ~ n^p over n = {ns[0]}..{ns[-1]} ({ns[-1] / ns[0]:g}x the robots): "
        f"median solve p = {power_exponent(ns, [r['solve_ms'] for r in rows]):.2f}, "
        f"factorisations p = {power_exponent(ns, [r['factorisations'] for r in rows]):.2f}, "
        f"per factorisation p = {power_exponent(ns, [r['per_factorisation_ms'] for r in rows]):.2f}"
    )
    for label, key, unit in [("median solve", "solve_ms", "ms"), ("per factorisation", "per_factorisation_ms", "ms")]:
        line = straight_line(ns, [r[key] for r in rows])
        print(
            f"fit {label} ~ a + b n over n = {ns[0]}..{ns[-1]}: b = {line['slope']:.3f} {unit} per robot, "
            f"a = {line['intercept']:.3f} {unit}, R^2 = {line['r2']:.4f}, largest deviation {100 * line['deviation']:.0f} %, "
            f"increments per added robot {line['increment_min']:.3f} to {line['increment_max']:.3f} {unit}"
        )
    print(
        "\nIterations (`newton_iterations + sqp_iterations`) of the horizons not marked `sqp_fallback` (with the interior point: the "
        "Newton iterations of the horizons it solved alone), by active_set_changes: median (horizons)"
    )
    print("| n | " + " | ".join(bin_label(lo, hi) for lo, hi in BINS) + " |")
    print("|---|" + "---|" * len(BINS))
    for n in TEAMS:
        cells = []
        for b in BINS:
            v = by_bin[n][b]
            cells.append(f"{statistics.median(v):g} ({len(v)})" if v else "-")
        print(f"| {n} | " + " | ".join(cells) + " |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--mmr", default=os.environ.get("MMR_CLI", str(ROOT / "target" / "release" / "mmr")), help="the mmr binary"
    )
    ap.add_argument("--runs", type=int, default=3, help="runs per scenario (times are medians over them)")
    ap.add_argument("--family", choices=["map", "open", "both"], default="both")
    ap.add_argument(
        "--nmpc",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an nmpc: setting added to every scenario (repeatable)",
    )
    args = ap.parse_args()
    if args.runs < 1:
        sys.exit("error: --runs must be at least 1")
    if not Path(args.mmr).exists():
        sys.exit(f"error: no mmr binary at {args.mmr} (cargo build --release -p mmr-cli, or --mmr PATH)")
    families = ["map", "open"] if args.family == "both" else [args.family]
    with tempfile.TemporaryDirectory(prefix="mmr-scaling-") as scratch:
        for family in families:
            study(args.mmr, family, args.runs, Path(scratch), args.nmpc)


if __name__ == "__main__":
    main()
