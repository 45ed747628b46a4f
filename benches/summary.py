#!/usr/bin/env python3
"""Summary of the closed loop on the main scenarios: `mmr run --no-render` on each.

For every scenario (default: `scenarios/case1.yaml`, `case2.yaml`, `case3.yaml`,
`comparison.yaml`, `hardware_2mmr.yaml`) runs `mmr run SCENARIO --no-render` `--runs`
times and takes from its run.json the outcome, the time to goal, the horizons by status,
the median and largest per-horizon solve time (medians over the runs), the median
factorisations per horizon and the smallest real-shape margins to the static and the
moving obstacles. The counts, times to goal and margins are the same in every run (the
planner is deterministic); the solve times are of the machine the script ran on.

With `--modes converged,sqp,rti` every scenario also runs with `nmpc: {nlp_solver: sqp}`
and with `nmpc: {mode: rti}` (each checked in the run.json's resolved scenario), one row
per mode, the runs of a scenario interleaved over the modes, and a column with each mode's
median solve time as a ratio of the converged interior-point one's in the same runs (the
machine's speed drifts between runs; the ratios are what compares).

Prints the table as Markdown, headed by the date, the machine and the command, and with
`--write FILE` (repeatable) puts it into FILE between the lines
`<!-- summary:begin -->` and `<!-- summary:end -->` (`<!-- summary-modes:begin -->` and
`<!-- summary-modes:end -->` with several modes; appended when FILE has none): the
README's performance table, docs/benchmarks.md and the methods table of docs/design.md
come from here.

Usage: python3 benches/summary.py [--mmr target/release/mmr] [--runs 3]
[--scenarios case1.yaml,...] [--modes converged,sqp,rti]
[--write README.md --write docs/benchmarks.md]. The binary:
`cargo build --release -p mmr-cli` (`MMR_CLI` overrides the default path). No third-party
packages are needed.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
BEGIN = "<!-- summary:begin -->"
END = "<!-- summary:end -->"
SCENARIOS = ["case1.yaml", "case2.yaml", "case3.yaml", "comparison.yaml", "hardware_2mmr.yaml"]
# per mode: the `nmpc` settings added to the scenario, and what the resolved scenario must say
MODES = {
    "converged": ({}, {"mode": "converged", "nlp_solver": "interior_point"}),
    "sqp": ({"nlp_solver": "sqp"}, {"mode": "converged", "nlp_solver": "sqp"}),
    "rti": ({"mode": "rti"}, {"mode": "rti"}),
}


def with_nmpc(text: str, settings: dict[str, str]) -> str:
    """The scenario text with `settings` in its `nmpc` section (added after the section's
    line when it has one, as a new section otherwise)."""
    if not settings:
        return text
    lines = [f"  {k}: {v}" for k, v in settings.items()]
    out = text.splitlines()
    for i, line in enumerate(out):
        if line.rstrip() == "nmpc:":
            return "\n".join(out[: i + 1] + lines + out[i + 1 :]) + "\n"
    return text.rstrip("\n") + "\nnmpc:\n" + "\n".join(lines) + "\n"


def run_once(mmr: str, scenario: Path, mode: str = "converged") -> dict[str, Any]:
    """The run.json of one `mmr run SCENARIO --no-render` in `mode`."""
    settings, expected = MODES[mode]
    with tempfile.TemporaryDirectory() as out:
        path = scenario
        if settings:
            path = Path(out) / scenario.name
            path.write_text(with_nmpc(scenario.read_text(), settings))
        result = subprocess.run(
            [mmr, "run", str(path), "--no-render", "--out", out],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=False,
        )
        if result.returncode not in (0, 3, 4, 5):
            sys.exit(f"mmr run {scenario} failed ({result.returncode}):\n{result.stderr}")
        data: dict[str, Any] = json.loads((Path(out) / "run.json").read_text())
        resolved = data["scenario"]["nmpc"]
        if any(resolved.get(k) != v for k, v in expected.items()):
            sys.exit(f"{scenario} in mode {mode}: the run's nmpc settings are {resolved}, not {expected}")
        return data


def machine() -> str:
    """The CPU model and core count, as far as the platform tells."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def margin(v: float | None) -> str:
    return "-" if v is None else f"{v:.3f} m"


def row(name: str, mode: str | None, results: list[dict[str, Any]], ratio: str | None) -> str:
    s = results[0]["summary"]
    n = len(results[0]["steps"][0]["robots"])
    goal = s["time_to_goal_s"]
    cells = [name.removesuffix(".yaml")]
    if mode is not None:
        cells.append(mode)
    cells += [
        str(n),
        s["outcome"],
        "-" if goal is None else f"{goal:g} s",
        f"{s['horizons']} ({s['status_counts'][0]} / {s['status_counts'][1]} / {s['status_counts'][2]})",
        f"{1e3 * statistics.median(r['summary']['solve_median_s'] for r in results):.1f} ms "
        f"/ {1e3 * statistics.median(r['summary']['solve_max_s'] for r in results):.0f} ms",
    ]
    if ratio is not None:
        cells.append(ratio)
    cells += [
        f"{s['factorisations_median']:g}",
        f"{margin(s['min_static_margin_m'])} / {margin(s['min_dynamic_margin_m'])}",
    ]
    return "| " + " | ".join(cells) + " |"


def table(mmr: str, scenarios: list[str], runs: int, modes: list[str]) -> str:
    several = len(modes) > 1
    rows = []
    for name in scenarios:
        # the runs interleaved over the modes, so that a drift of the machine's speed
        # reaches every mode alike
        results: dict[str, list[dict[str, Any]]] = {m: [] for m in modes}
        for _ in range(runs):
            for m in modes:
                results[m].append(run_once(mmr, ROOT / "scenarios" / name, m))
        for m in modes:
            ratio = None
            if several:
                base = results.get("converged")
                ratio = (
                    "-"
                    if base is None
                    else f"{statistics.median(r['summary']['solve_median_s'] / b['summary']['solve_median_s'] for r, b in zip(results[m], base)):.2f}"
                )
            rows.append(row(name, m if several else None, results[m], ratio))
    command = "python3 benches/summary.py " + f"--runs {runs} --scenarios {','.join(scenarios)}"
    if modes != ["converged"]:
        command += f" --modes {','.join(modes)}"
    columns = (
        ["scenario"]
        + (["mode"] if several else [])
        + [
            "robots",
            "outcome",
            "time to goal",
            "horizons (converged / feasible / failed)",
            "solve per horizon, median / max",
        ]
    )
    columns += ["median solve / converged's (same runs)"] if several else []
    columns += ["factorisations per horizon (median)", "min static / dynamic margin"]
    head = [
        f"Generated by `{command}` on {datetime.date.today().isoformat()} ({machine()}); "
        f"solve times are medians over {runs} run(s) of `mmr run SCENARIO --no-render`, the other "
        "figures are the same in every run."
        + (
            " Modes: `converged` (the default, interior point), `sqp` (`nmpc: {nlp_solver: sqp}`), "
            "`rti` (`nmpc: {mode: rti}`)."
            if several
            else ""
        ),
        "",
        "| " + " | ".join(columns) + " |",
        "|" + "---|" * len(columns),
    ]
    return "\n".join(head + rows)


def write_section(path: Path, text: str, begin: str = BEGIN, end: str = END) -> None:
    body = f"{begin}\n{text}\n{end}"
    old = path.read_text() if path.exists() else ""
    if begin in old and end in old:
        head, rest = old.split(begin, 1)
        _, tail = rest.split(end, 1)
        new = head + body + tail
    else:
        new = (old.rstrip("\n") + "\n\n" if old else "") + body + "\n"
    path.write_text(new)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mmr", default=os.environ.get("MMR_CLI", str(ROOT / "target" / "release" / "mmr")))
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--modes", default="converged", help=f"comma-separated, of {', '.join(MODES)}")
    ap.add_argument("--write", action="append", default=[], help="file to put the table into (repeatable)")
    args = ap.parse_args()
    if args.runs < 1:
        sys.exit("--runs must be at least 1")
    modes = [m for m in args.modes.split(",") if m]
    unknown = [m for m in modes if m not in MODES]
    if unknown or not modes:
        sys.exit(f"--modes: unknown mode(s) {unknown or modes}, expected some of {', '.join(MODES)}")
    text = table(args.mmr, [s for s in args.scenarios.split(",") if s], args.runs, modes)
    print(text)
    markers = (BEGIN, END) if len(modes) == 1 else ("<!-- summary-modes:begin -->", "<!-- summary-modes:end -->")
    for f in args.write:
        write_section(ROOT / f if not Path(f).is_absolute() else Path(f), text, *markers)


if __name__ == "__main__":
    main()
