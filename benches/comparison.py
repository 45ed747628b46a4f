"""The paper's Table 5: solve time per horizon of mmr and of the Alonso-Mora et al. 2017
baseline on the altered obstacle p = [0.5 + 0.056 t, 1.0 - 0.112 t] (scenarios/comparison.yaml),
and the Fig. 10 outcome of each planner (scenarios/comparison_fig10.yaml).

Runs `mmr run --planner P --no-render` for both planners on both scenarios in one go, reads
each run.json, and writes the table into docs/benchmarks.md between its `comparison`
markers (the binary: `cargo build --release -p mmr-cli`; `MMR_CLI` overrides it).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- comparison:begin -->", "<!-- comparison:end -->"
# Table 5 of the paper (Python, AMD Ryzen 5800H): min, mean, max, SD (s)
PAPER = {"mmr": (0.27, 0.48, 0.62, 0.09), "alonso_mora": (0.46, 0.86, 1.26, 0.26)}
NAMES = {"mmr": "mmr (proposed)", "alonso_mora": "Alonso-Mora et al. 2017"}


def run(mmr: str, scenario: str, planner: str, out: Path) -> dict:
    subprocess.run(
        [mmr, "run", str(ROOT / "scenarios" / scenario), "--planner", planner, "--no-render", "--out", str(out)],
        check=False,
        stdout=subprocess.DEVNULL,
    )
    return json.loads((out / "run.json").read_text())


def table(mmr: str) -> str:
    rows = [
        "Solve time per horizon on `scenarios/comparison.yaml` (the paper's altered obstacle), "
        "one run per planner (ms; the paper's Table 5 in s, Python):",
        "",
        "| planner | outcome | horizons | min | mean | max | SD | paper min / mean / max / SD (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    fig10 = [
        "",
        "`scenarios/comparison_fig10.yaml` (the Fig. 10 situation; the paper: the baseline finds no "
        "region at t = 14-14.25 s):",
        "",
        "| planner | outcome | time to goal (s) | first horizon without a region (s) |",
        "|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for planner in ("mmr", "alonso_mora"):
            r = run(mmr, "comparison.yaml", planner, Path(tmp) / f"t5_{planner}")
            times = [1e3 * h["solve_s"] for h in r["horizons"]]
            paper = " / ".join(f"{v:.2f}" for v in PAPER[planner])
            rows.append(
                f"| {NAMES[planner]} | {r['outcome']} | {len(times)} | {min(times):.1f} | "
                f"{statistics.fmean(times):.1f} | {max(times):.1f} | {statistics.pstdev(times):.1f} | {paper} |"
            )
            f = run(mmr, "comparison_fig10.yaml", planner, Path(tmp) / f"f10_{planner}")
            failed = [h["t"] for h in f["horizons"] if h.get("alonso_mora") == "no_region"]
            goal = f["summary"]["time_to_goal_s"]
            fig10.append(
                f"| {NAMES[planner]} | {f['outcome']} | {'-' if goal is None else f'{goal:.2f}'} | "
                f"{'-' if not failed else f'{failed[0]:.2f}'} |"
            )
    return "\n".join(rows + fig10)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--mmr", default=os.environ.get("MMR_CLI", str(ROOT / "target" / "release" / "mmr")), help="the mmr binary"
    )
    ap.add_argument("--doc", default=str(ROOT / "docs" / "benchmarks.md"), help="the file with the markers")
    args = ap.parse_args()
    text = table(args.mmr)
    print(text)
    doc = Path(args.doc)
    body = doc.read_text()
    if BEGIN in body and END in body:
        head, rest = body.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        body = f"{head}{BEGIN}\n{text}\n{END}{tail}"
    else:
        body = f"{body.rstrip()}\n\n## Comparison with Alonso-Mora et al. 2017\n\n{BEGIN}\n{text}\n{END}\n"
    doc.write_text(body)


if __name__ == "__main__":
    main()
