"""Runs scenarios/case1.yaml in the closed loop (what `mmr run` does) and plots it.

    python crates/mmr-py/examples/run_case1.py [SCENARIO] [--out DIR]

Writes DIR/trajectory.csv (object pose and robot bases every Tc) and, with matplotlib
installed, DIR/trajectory.png; without matplotlib, DIR/trajectory.svg (a plain SVG of the
obstacles, the object path and the bases).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import mmr
import numpy as np

REPO = Path(__file__).resolve().parents[3]


def write_csv(path: Path, sim: mmr.Simulation) -> None:
    n = sim.n_robots
    header = ["t", "x", "y", "psi"] + [f"{c}{i}" for i in range(n) for c in ("x", "y", "phi")]
    rows = np.column_stack([sim.t, sim.poses, sim.states[:, :, :3].reshape(len(sim), -1)])
    np.savetxt(path, rows, delimiter=",", header=",".join(header), comments="", fmt="%.6f")


def write_svg(path: Path, scenario: mmr.Scenario, sim: mmr.Simulation) -> None:
    xmin, ymin, xmax, ymax = scenario.bounds
    scale = 600.0 / max(xmax - xmin, ymax - ymin)

    def pt(x: float, y: float) -> str:
        return f"{(x - xmin) * scale:.1f},{(ymax - y) * scale:.1f}"

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{(xmax - xmin) * scale:.0f}" height="{(ymax - ymin) * scale:.0f}">'
    ]
    for obstacle in scenario.obstacles:
        parts.append(f'<polygon points="{" ".join(pt(x, y) for x, y in obstacle)}" fill="#888"/>')
    parts.append(
        f'<polyline points="{" ".join(pt(x, y) for x, y in sim.poses[:, :2])}" fill="none" stroke="black" stroke-width="2"/>'
    )
    for i, colour in zip(range(sim.n_robots), ["#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"] * 4):
        parts.append(
            f'<polyline points="{" ".join(pt(x, y) for x, y in sim.states[:, i, :2])}" fill="none" stroke="{colour}"/>'
        )
    parts.append("</svg>")
    path.write_text("\n".join(parts))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(REPO / "scenarios" / "case1.yaml"))
    parser.add_argument("--out", default="case1-run")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scenario = mmr.Scenario.from_file(args.scenario)
    started = time.perf_counter()
    sim = mmr.run(scenario)
    s = sim.summary
    print(
        f"{scenario.name}: {sim.outcome} in {s['final_time_s']:.2f} s simulated ({time.perf_counter() - started:.1f} s wall), "
        f"{s['horizons']} horizons, solve mean {1e3 * s['solve_mean_s']:.1f} ms, min static margin {s['min_static_margin_m']:.3f} m"
    )
    write_csv(out / "trajectory.csv", sim)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        write_svg(out / "trajectory.svg", scenario, sim)
        print(f"matplotlib not installed: wrote {out / 'trajectory.svg'} and {out / 'trajectory.csv'}")
        return
    fig, ax = plt.subplots(figsize=(7, 7))
    for obstacle in scenario.obstacles:
        ax.fill(obstacle[:, 0], obstacle[:, 1], color="0.6")
    ax.plot(sim.poses[:, 0], sim.poses[:, 1], "k-", lw=2, label="object")
    for i in range(sim.n_robots):
        ax.plot(sim.states[:, i, 0], sim.states[:, i, 1], lw=1, label=f"robot {i}")
    for k in range(sim.dynamic_obstacles.shape[1]):
        ax.plot(
            sim.dynamic_obstacles[:, k, 0],
            sim.dynamic_obstacles[:, k, 1],
            "r:",
            label="dynamic obstacle" if k == 0 else None,
        )
    xmin, ymin, xmax, ymax = scenario.bounds
    ax.set(
        xlim=(xmin, xmax),
        ylim=(ymin, ymax),
        aspect="equal",
        xlabel="x (m)",
        ylabel="y (m)",
        title=f"{scenario.name}: {sim.outcome}",
    )
    ax.legend(loc="best", fontsize=8)
    fig.savefig(out / "trajectory.png", dpi=120)
    print(f"wrote {out / 'trajectory.png'} and {out / 'trajectory.csv'}")


if __name__ == "__main__":
    main()
