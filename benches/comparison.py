"""The paper's comparisons: Table 5 (solve time per horizon of mmr and of the Alonso-Mora
et al. 2017 baseline on the altered obstacle p = [0.5 + 0.056 t, 1.0 - 0.112 t],
scenarios/comparison.yaml), the Fig. 10 outcome of each planner
(scenarios/comparison_fig10.yaml), Table 6 (path length of mmr and of the Zhang et al. 2025
baseline over ten `random_seed` values on case 1, `mmr sweep`), the Fig. 13 overlay of
those paths (docs/comparison_fig13.svg) and the Fig. 9 snapshots of both planners on the
Fig. 10 situation (docs/comparison_fig9.svg: `mmr render --times` of each run, mmr in the
top row, the baseline with its position-time region in the bottom one).

Runs `mmr run --planner P --no-render` and `mmr sweep` in one go, reads each run.json and
sweep.json, and writes the tables between the `comparison` markers of every `--write` file
(default: docs/benchmarks.md and README.md; appended where a file has none). The binary:
`cargo build --release -p mmr-cli`; `MMR_CLI` overrides it.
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
# Table 6 of the paper: path length (m) over 10 runs, min, mean, max, SD
PAPER_PATH = {"mmr": (9.00, 9.09, 9.47, 0.18), "zhang": (10.18, 11.07, 11.89, 0.58)}
NAMES = {"mmr": "mmr (proposed)", "alonso_mora": "Alonso-Mora et al. 2017", "zhang": "Zhang et al. 2025"}
# the Table 6 map and seeds
PATH_SCENARIO = "case1.yaml"
PATH_SEEDS = "0..10"
FIGURE = ROOT / "docs" / "comparison_fig13.svg"
FIG9 = ROOT / "docs" / "comparison_fig9.svg"
# the snapshot times of Fig. 9 (s): up to the baseline's first horizon without a region
FIG9_TIMES = [2.0, 8.0, 12.0, 14.0]
COLOURS = {"mmr": "#1f5fbf", "zhang": "#d9661f"}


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


def fig9(mmr: str) -> str:
    """Runs both planners on the Fig. 10 situation, renders their snapshots at FIG9_TIMES
    and lays them out in one SVG (a row per planner); returns the lines that name it."""
    cells: dict[str, list[str]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for planner in ("mmr", "alonso_mora"):
            out = Path(tmp) / planner
            run(mmr, "comparison_fig10.yaml", planner, out)
            times = ",".join(f"{t:g}" for t in FIG9_TIMES)
            subprocess.run(
                [mmr, "render", str(out / "run.json"), "--out", str(out / "fig"), "--times", times, "--no-gif"],
                check=True,
                stdout=subprocess.DEVNULL,
            )
            cells[planner] = [(out / "fig" / f"snapshot_t{t:05.1f}s.svg").read_text() for t in FIG9_TIMES]
    width = height = 0.0
    for texts in cells.values():
        for text in texts:
            head = text.split(">", 1)[0]
            width = max(width, float(head.split('width="', 1)[1].split('"', 1)[0]))
            height = max(height, float(head.split('height="', 1)[1].split('"', 1)[0]))
    title = 40.0
    parts = []
    for row, (planner, texts) in enumerate(cells.items()):
        y = row * (height + title)
        parts.append(
            f'<text x="10" y="{y + 28:.0f}" font-size="22" font-family="DejaVu Sans, sans-serif">'
            f"{NAMES[planner]}</text>"
        )
        for col, text in enumerate(texts):
            # one document: the snapshots' clip-path ids made unique
            unique = text.replace('id="world"', f'id="world-{row}-{col}"').replace(
                "url(#world)", f"url(#world-{row}-{col})"
            )
            unique = unique.replace("<svg ", f'<svg x="{col * width:.0f}" y="{y + title:.0f}" ', 1)
            parts.append(unique)
    total_w, total_h = 4 * width, 2 * (height + title)
    FIG9.write_text(
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{total_w:.0f}" height="{total_h:.0f}" '
        f'viewBox="0 0 {total_w:.0f} {total_h:.0f}">\n<rect width="100%" height="100%" fill="white"/>\n'
        + "\n".join(parts)
        + "\n</svg>\n"
    )
    return (
        f"\nThe Fig. 9 snapshots (`{FIG9.relative_to(ROOT)}`): both planners on "
        f"`scenarios/comparison_fig10.yaml` at t = {', '.join(f'{t:g}' for t in FIG9_TIMES)} s, mmr in the "
        "top row with the free regions of its path, the baseline in the bottom row with the section of "
        "its position-time region at each solve (run.json `horizons[].alonso_mora_region`).\n"
    )


def sweep(mmr: str, planner: str, out: Path) -> dict:
    subprocess.run(
        [
            mmr,
            "sweep",
            str(ROOT / "scenarios" / PATH_SCENARIO),
            "--seeds",
            PATH_SEEDS,
            "--planner",
            planner,
            "--out",
            str(out),
        ],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return json.loads((out / "sweep.json").read_text())


def figure(sweeps: dict[str, dict]) -> str:
    """The Fig. 13 overlay as SVG: the obstacles, every run's object path (thin) and each
    planner's shortest one (thick)."""
    world = next(iter(sweeps.values()))["scenario"]["world"]
    x0, y0, x1, y1 = world["bounds"]
    scale = 60.0
    w, h = (x1 - x0) * scale, (y1 - y0) * scale

    def pt(p: list[float]) -> str:
        return f"{(p[0] - x0) * scale:.1f},{(y1 - p[1]) * scale:.1f}"

    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0f}" height="{h + 40:.0f}" '
        f'viewBox="0 0 {w:.0f} {h + 40:.0f}">',
        f'<rect x="0" y="0" width="{w:.0f}" height="{h:.0f}" fill="white" stroke="black"/>',
    ]
    for o in world["obstacles"]:
        out.append(f'<polygon points="{" ".join(pt(p) for p in o)}" fill="#555"/>')
    for planner, data in sweeps.items():
        runs = data["runs"]
        best = min(runs, key=lambda r: r["path_length_m"])
        for r in runs:
            width, opacity = (3.0, 1.0) if r is best else (1.0, 0.35)
            out.append(
                f'<polyline points="{" ".join(pt(p) for p in r["path"])}" fill="none" '
                f'stroke="{COLOURS[planner]}" stroke-width="{width}" stroke-opacity="{opacity}"/>'
            )
    legend = [
        f"{NAMES[p]}: shortest {min(r['path_length_m'] for r in d['runs']):.2f} m (thick), {len(d['runs'])} runs"
        for p, d in sweeps.items()
    ]
    for k, (p, text) in enumerate(zip(sweeps, legend)):
        out.append(
            f'<text x="8" y="{h + 16 + 16 * k:.0f}" font-family="sans-serif" font-size="12" '
            f'fill="{COLOURS[p]}">{text}</text>'
        )
    out.append("</svg>")
    return "\n".join(out) + "\n"


def path_table(mmr: str) -> str:
    rows = [
        "",
        f"Path length (object centre, m) on `scenarios/{PATH_SCENARIO}` over `random_seed` {PATH_SEEDS} "
        f"(`mmr sweep scenarios/{PATH_SCENARIO} --seeds {PATH_SEEDS} --planner P`; the paper's Table 6). "
        "mmr's randomness is the random seeds of its free-space decomposition, Zhang's the RRT* "
        "samples:",
        "",
        "| planner | runs | distinct paths | min | mean | max | SD | paper min / mean / max / SD |",
        "|---|---|---|---|---|---|---|---|",
    ]
    sweeps = {}
    with tempfile.TemporaryDirectory() as tmp:
        for planner in ("mmr", "zhang"):
            data = sweep(mmr, planner, Path(tmp) / planner)
            sweeps[planner] = data
            lengths = [r["path_length_m"] for r in data["runs"]]
            distinct = len({round(v, 9) for v in lengths})
            paper = " / ".join(f"{v:.2f}" for v in PAPER_PATH[planner])
            rows.append(
                f"| {NAMES[planner]} | {len(lengths)} | {distinct} | {min(lengths):.2f} | "
                f"{statistics.fmean(lengths):.2f} | {max(lengths):.2f} | {statistics.pstdev(lengths):.2f} | {paper} |"
            )
    FIGURE.write_text(figure(sweeps))
    rows += [
        "",
        f"The Fig. 13 overlay of those paths: `{FIGURE.relative_to(ROOT)}`.",
    ]
    return "\n".join(rows)


def write_section(path: Path, text: str) -> None:
    body = path.read_text()
    if BEGIN in body and END in body:
        head, rest = body.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        body = f"{head}{BEGIN}\n{text}\n{END}{tail}"
    else:
        body = f"{body.rstrip()}\n\n## Comparison with the paper's baselines\n\n{BEGIN}\n{text}\n{END}\n"
    path.write_text(body)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--mmr", default=os.environ.get("MMR_CLI", str(ROOT / "target" / "release" / "mmr")), help="the mmr binary"
    )
    ap.add_argument(
        "--write",
        action="append",
        help="file to put the tables into between the comparison markers (repeatable; default: "
        "docs/benchmarks.md and README.md)",
    )
    args = ap.parse_args()
    text = (
        f"Generated by `python3 benches/comparison.py`.\n\n{table(args.mmr)}\n{fig9(args.mmr)}\n{path_table(args.mmr)}"
    )
    print(text)
    for f in args.write or ["docs/benchmarks.md", "README.md"]:
        write_section(ROOT / f if not Path(f).is_absolute() else Path(f), text)


if __name__ == "__main__":
    main()
