#!/usr/bin/env python3
"""Map-size study of the offline planner: `mmr plan` on generated warehouse halls.

For every hall side (default 12, 20, 30, 40, 60, 100, 140, 200 m) and pattern (`fixed`: the regular
shelf rows of `mmr warehouse SIDE`; `shuffled`: `mmr warehouse SIDE --shuffle SEED` for every
seed of `--shuffle`, shelves missing, shorter and shifted), writes the hall with
`mmr warehouse`, runs `mmr plan` on it `--runs` times and takes from its plan.json the
median time of each stage (regions, formations, graph, total), the regions, the
intersections (all, and those the lazy search optimised formations at) and the path
length. Per pattern it then fits `time ~ N^p` (least squares in log-log,
`benches/scaling.py`'s `power_exponent`) against the number of shelves N for every stage:
p = 1 is growth in proportion to the map. The shuffled pattern's fit takes every hall of
every seed (one random hall per side says more about that hall than about the pattern: a
few tight crossings where only bent arms fit cost as much as hundreds of open ones), and
the table also gives the range of the exponents fitted to each seed's halls alone; its
rows give the medians over the seeds. A second fit takes the two largest sides only: the
growth the stages are heading for, apart from the small halls, whose shuffled pattern has
hardly a tight crossing (the SQP solves per evaluated intersection, from plan.json's
`sqp_solves`, show where the bent-arm optimizations begin).

Prints the tables as Markdown and, with `--write FILE`, puts them into FILE between the
lines `<!-- warehouse:begin -->` and `<!-- warehouse:end -->` (appended when FILE has none;
the benchmarks document is docs/benchmarks.md). Timings are of the machine it runs on.

Usage: python3 benches/warehouse.py [--mmr target/release/mmr] [--runs 3]
[--sides 12,20,30,40,60,100,140,200] [--shuffle 1,2,3] [--write docs/benchmarks.md]. The binary:
`cargo build --release -p mmr-cli` (`MMR_CLI` overrides the default path). No third-party
packages are needed.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BEGIN = "<!-- warehouse:begin -->"
END = "<!-- warehouse:end -->"
STAGES = ["regions_s", "formations_s", "graph_s", "total_s"]


def scaling_module():
    spec = importlib.util.spec_from_file_location("scaling", ROOT / "benches" / "scaling.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(cmd: list[str]) -> str:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"error: `{' '.join(cmd)}` exited with {proc.returncode}:\n{proc.stdout}{proc.stderr}")
    return proc.stdout


def measure(mmr: str, generator: str, side: float, shuffle: int | None, runs: int, scratch: Path) -> dict:
    """Medians of one hall's `mmr plan` runs."""
    tag = f"{side:g}" + (f"_s{shuffle}" if shuffle is not None else "")
    hall = scratch / f"hall_{tag}.yaml"
    cmd = [generator, "warehouse", f"{side:g}", "--out", str(hall)]
    if shuffle is not None:
        cmd += ["--shuffle", str(shuffle)]
    run(cmd)
    plans = []
    for r in range(runs):
        out = scratch / f"plan_{tag}_{r}"
        run([mmr, "plan", str(hall), "--out", str(out)])
        plans.append(json.loads((out / "plan.json").read_text()))
    first = plans[0]
    row = {
        "side": side,
        "shelves": len(first["scenario"]["world"]["obstacles"]),
        "regions": len(first["regions"]),
        "intersections": first["intersections"],
        "evaluated": first.get("evaluated_intersections", first["intersections"]),
        "sqp": first.get("sqp_solves", float("nan")),
        "path_m": first["path_length_m"],
    }
    for stage in STAGES:
        row[stage] = statistics.median(p["timings"][stage] for p in plans)
    return row


def ms(v: float) -> str:
    return f"{1e3 * v:.0f} ms" if v < 10 else f"{v:.1f} s"


def table(pattern: str, groups: list[list[dict]], runs: int, power_exponent) -> str:
    """The Markdown table of one pattern: `groups` holds one list of rows (one per side)
    per hall seed; a row gives the medians over the seeds, the fit takes every hall."""
    seeds = len(groups)
    lines = [
        f"**{pattern}** pattern, median of {runs} run(s) of `mmr plan` per hall"
        + (f", then the median over the {seeds} seeds' halls of each side:" if seeds > 1 else ":"),
        "",
        "| side (m) | shelves | regions | intersections (evaluated) | path (m) | regions | formations "
        "| graph | total | formations per evaluated intersection | SQP solves per evaluated intersection |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    med = statistics.median
    for k in range(len(groups[0])):
        rs = [g[k] for g in groups]
        per = med(1e3 * r["formations_s"] / r["evaluated"] if r["evaluated"] else float("nan") for r in rs)
        sqp = med(r["sqp"] / r["evaluated"] if r["evaluated"] else float("nan") for r in rs)
        count = {key: f"{med(r[key] for r in rs):g}" for key in ("shelves", "regions", "intersections", "evaluated")}
        lines.append(
            f"| {rs[0]['side']:g} | {count['shelves']} | {count['regions']} | {count['intersections']} "
            f"({count['evaluated']}) | {med(r['path_m'] for r in rs):.1f} | "
            + " | ".join(ms(med(r[s] for r in rs)) for s in STAGES)
            + f" | {per:.2f} ms | {sqp:.2f} |"
        )

    def exponents(rows: list[dict], keys: list[str], floor: float) -> list[float] | None:
        fit = [r for r in rows if r["shelves"] > 0]
        if len(fit) < 2:
            return None
        ns = [r["shelves"] for r in fit]
        return [power_exponent(ns, [max(r[key], floor) for r in fit]) for key in keys]

    def sqp_cell(rows: list[dict], p: float) -> str:
        # a pattern whose halls all fit rigid formations has no SQP solve to fit
        return f"p = {p:.2f}" if any(r["sqp"] > 0 for r in rows) else "no SQP solve"

    pooled = [r for g in groups for r in g]
    times = exponents(pooled, STAGES, 1e-6)
    counts = exponents(pooled, ["regions", "intersections", "evaluated", "sqp"], 1)
    if times is not None and counts is not None:
        cells = [f"p = {p:.2f}" for p in times]
        if seeds > 1:
            each = [exponents(g, STAGES, 1e-6) for g in groups]
            for i in range(len(STAGES)):
                ps = [e[i] for e in each if e is not None]
                if ps:
                    cells[i] += f" ({min(ps):.2f} to {max(ps):.2f})"
        label = "growth exponent p (time ~ shelves^p)" + (", all halls (each seed's halls alone)" if seeds > 1 else "")
        lines.append(f"| {label} | | | | | " + " | ".join(cells) + " | | |")
        # the same fit over the two largest sides only: the growth the map size is heading
        # for, without the small halls (where a stage's fixed costs, or a pattern without
        # its tight crossings, weigh in)
        sides = sorted({r["side"] for r in pooled})
        if len(sides) > 2:
            top = [r for r in pooled if r["side"] in sides[-2:]]
            local = exponents(top, STAGES, 1e-6)
            local_counts = exponents(top, ["regions", "intersections", "evaluated", "sqp"], 1)
            if local is not None and local_counts is not None:
                lines.append(
                    f"| growth exponent p between the {sides[-2]:g} m and {sides[-1]:g} m halls | | "
                    f"p = {local_counts[0]:.2f} | p = {local_counts[1]:.2f} ({local_counts[2]:.2f}) | | "
                    + " | ".join(f"p = {p:.2f}" for p in local)
                    + f" | | {sqp_cell(top, local_counts[3])} |"
                )
        lines.append(
            f"| growth exponent p of the counts (count ~ shelves^p) | | p = {counts[0]:.2f} "
            f"| p = {counts[1]:.2f} ({counts[2]:.2f}) | | | | | | | {sqp_cell(pooled, counts[3])} |"
        )
    return "\n".join(lines)


def write_section(path: Path, text: str) -> None:
    body = f"{BEGIN}\n{text}\n{END}"
    old = path.read_text() if path.exists() else ""
    if BEGIN in old and END in old:
        head, rest = old.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        new = head + body + tail
    else:
        new = (old.rstrip("\n") + "\n\n" if old else "") + body + "\n"
    path.write_text(new)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mmr", default=os.environ.get("MMR_CLI", str(ROOT / "target" / "release" / "mmr")))
    ap.add_argument(
        "--generator",
        help="the mmr binary that writes the halls (default: --mmr), to time an mmr without `mmr warehouse`",
    )
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--sides", default="12,20,30,40,60,100,140,200")
    ap.add_argument("--shuffle", default="1,2,3", help="seeds of the shuffled pattern's halls (comma-separated)")
    ap.add_argument("--write", type=Path, help="put the tables into this Markdown file")
    args = ap.parse_args()
    sides = [float(s) for s in args.sides.split(",") if s]
    try:
        seeds = [int(s) for s in args.shuffle.split(",") if s]
    except ValueError:
        sys.exit(f"error: --shuffle must be comma-separated integers, got {args.shuffle!r}")
    if not seeds:
        sys.exit("error: --shuffle needs at least one seed")
    power_exponent = scaling_module().power_exponent
    parts = []
    with tempfile.TemporaryDirectory() as tmp:
        scratch = Path(tmp)
        for pattern, shuffles in [("fixed", [None]), ("shuffled", seeds)]:
            groups = [
                [measure(args.mmr, args.generator or args.mmr, side, shuffle, args.runs, scratch) for side in sides]
                for shuffle in shuffles
            ]
            name = pattern if shuffles == [None] else f"{pattern} (--shuffle {', '.join(map(str, shuffles))})"
            parts.append(table(name, groups, args.runs, power_exponent))
    text = (
        "Generated by `python3 benches/warehouse.py"
        + (f" --runs {args.runs}" if args.runs != 3 else "")
        + (f" --sides {args.sides}" if args.sides != "12,20,30,40,60,100,140,200" else "")
        + (f" --shuffle {args.shuffle}" if args.shuffle != "1,2,3" else "")
        + "`: the halls of `mmr warehouse SIDE`.\n\n"
        + "\n\n".join(parts)
    )
    print(text)
    if args.write:
        write_section(args.write, text)
        print(f"\nwrote {args.write}")


if __name__ == "__main__":
    main()
