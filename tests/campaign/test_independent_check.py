"""`mmr campaign` on random worlds, checked from the outside.

1. `mmr campaign --seeds 0..6 --keep-runs`: every kept run.json is re-checked here with
   shapely, from the shapes the run's resolved scenario declares (base footprint, object
   polygon, arm segments from the joint states), on the same sub-steps as the campaign's
   own check (robots and object moving linearly between steps, 5 sub-steps per Tc); the
   verdict (contact or not) and the minimum static and dynamic clearances must agree with
   campaign.json to 1e-6 m. This is a second code path: none of mmr's distance code runs.
2. A short campaign of 24 worlds in both modes: no crash, no collision, every `no_path`
   listed with its message in campaign.md; the table is printed (`pytest -s`).
3. `mmr world` is reproducible and `--seeds 5..3` is a usage error naming the flag.

The mmr binary: $MMR_CLI (scripts/test sets it), default target/release/mmr.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import pytest

np = pytest.importorskip("numpy", reason="numpy is not installed (pip install -r tests/campaign/requirements.txt)")
shapely = pytest.importorskip(
    "shapely", reason="shapely is not installed (pip install -r tests/campaign/requirements.txt)"
)

ROOT = Path(__file__).resolve().parents[2]
MMR = os.environ.get("MMR_CLI", str(ROOT / "target" / "release" / "mmr"))
SUBSTEPS = 5


def mmr(*args: str) -> subprocess.CompletedProcess[str]:
    if not Path(MMR).exists():
        pytest.skip(f"no mmr binary at {MMR} (cargo build --release -p mmr-cli)")
    return subprocess.run([MMR, *args], capture_output=True, text=True, timeout=600)


def ccw(poly: Any) -> Any:
    p = np.asarray(poly, dtype=float)
    area = np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    return p if area >= 0 else p[::-1]


def samples(steps: list[dict[str, Any]]) -> tuple[Any, Any, Any]:
    """Times (N,), object poses (N, 3), robot states (N, n, 6) of the check's sub-steps."""
    t = np.array([s["t"] for s in steps])
    obj = np.array([s["object"] for s in steps])
    rob = np.array([s["robots"] for s in steps])
    if len(steps) == 1:
        return t, obj, rob
    intervals = len(steps) - 1
    k = np.repeat(np.arange(intervals), SUBSTEPS)
    f = np.tile(np.arange(SUBSTEPS) / SUBSTEPS, intervals)
    k = np.append(k, intervals - 1)
    f = np.append(f, 1.0)

    def lerp(a: Any) -> Any:
        p, q = a[k], a[k + 1]
        ff = f.reshape((-1,) + (1,) * (a.ndim - 1))
        return p + ff * (q - p)

    return lerp(t), lerp(obj), lerp(rob)


def placed(shape: Any, x: Any, y: Any, th: Any) -> Any:
    """(N, m, 2) world vertices of `shape` (m, 2) at poses (x, y, th), each (N,)."""
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    vx, vy = shape[:, 0][None, :], shape[:, 1][None, :]
    return np.stack([x[:, None] + c * vx - s * vy, y[:, None] + s * vx + c * vy], axis=-1)


def recompute(run: dict[str, Any]) -> tuple[float, float]:
    """(min static clearance, min dynamic clearance) of a run.json, with shapely."""
    sc = run["scenario"]
    t, obj, rob = samples(run["steps"])
    footprint = ccw(sc["team"]["robot"]["footprint"])
    body = ccw(sc["team"]["object"]["vertices"])
    shapes = [shapely.polygons(placed(body, obj[:, 0], obj[:, 1], obj[:, 2]))]
    for i in range(rob.shape[1]):
        r = rob[:, i, :]
        shapes.append(shapely.polygons(placed(footprint, r[:, 0], r[:, 1], r[:, 2])))
        ee = np.stack(
            [r[:, 0] + r[:, 4] * np.cos(r[:, 2] + r[:, 3]), r[:, 1] + r[:, 4] * np.sin(r[:, 2] + r[:, 3])], axis=-1
        )
        shapes.append(shapely.linestrings(np.stack([r[:, :2], ee], axis=1)))
    b = sc["world"]["bounds"]
    outside = shapely.box(b[0] - 100, b[1] - 100, b[2] + 100, b[3] + 100).difference(shapely.box(*b))
    static = [outside] + [shapely.Polygon(o) for o in sc["world"]["obstacles"]]
    world = shapely.union_all(static)
    st = min(float(np.min(shapely.distance(g, world))) for g in shapes)
    dy = float("inf")
    for d in sc["dynamic_obstacles"]:
        assert d.get("motion", {"type": "linear"})["type"] == "linear"
        centres = shapely.points(np.array(d["position"])[None, :] + t[:, None] * np.array(d["velocity"])[None, :])
        for g in shapes:
            dy = min(dy, float(np.min(np.maximum(shapely.distance(g, centres) - d["radius"], 0.0))))
    return st, dy


@pytest.fixture(scope="module")
def kept(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("campaign")
    p = mmr("campaign", "--seeds", "0..6", "--keep-runs", "--out", str(out))
    assert p.returncode == 0, p.stderr
    return out


def test_the_clearances_agree_with_shapely(kept: Path) -> None:
    campaign = json.loads((kept / "campaign.json").read_text())
    assert [r["seed"] for r in campaign["runs"]] == list(range(6))
    checked = 0
    for rec in campaign["runs"]:
        path = kept / str(rec["seed"]) / rec["mode"] / "run.json"
        assert (path.parent / "scenario.yaml").exists()
        if rec["verdict"] in ("no_path", "no_path_certified"):
            assert not path.exists()
            continue
        run = json.loads(path.read_text())
        st, dy = recompute(run)
        ours_contact = st <= 0.0 or dy <= 0.0
        theirs_contact = rec["min_static_clearance_m"] <= 0.0 or (
            rec["min_dynamic_clearance_m"] is not None and rec["min_dynamic_clearance_m"] <= 0.0
        )
        assert ours_contact == theirs_contact, (rec["seed"], st, dy, rec)
        assert (rec["verdict"] == "collision") == (ours_contact or run["outcome"] == "collision"), rec
        assert abs(st - rec["min_static_clearance_m"]) <= 1e-6, (rec["seed"], st, rec["min_static_clearance_m"])
        if rec["min_dynamic_clearance_m"] is None:
            assert dy == float("inf")
        else:
            assert abs(dy - rec["min_dynamic_clearance_m"]) <= 1e-6, (rec["seed"], dy, rec["min_dynamic_clearance_m"])
        # mmr's own margins (parry, at its plant's sub-steps) are close to the re-check's
        assert abs(run["summary"]["min_static_margin_m"] - st) <= 5e-3
        checked += 1
    assert checked >= 2, "too few runs reached the simulation to check anything"


def test_the_campaign_files_are_complete(kept: Path) -> None:
    campaign = json.loads((kept / "campaign.json").read_text())
    assert campaign["format"] == "mmr-campaign/1"
    assert campaign["seeds"] == [0, 6]
    (summary,) = campaign["summary"]
    assert summary["mode"] == "converged" and summary["runs"] == 6
    assert sum(summary["verdicts"].values()) == 6
    keys = {
        "seed",
        "mode",
        "robots",
        "certificate",
        "verdict",
        "message",
        "time_to_goal_s",
        "min_static_clearance_m",
        "min_dynamic_clearance_m",
        "solve_median_s",
        "plan_s",
        "wall_s",
    }
    for rec in campaign["runs"]:
        assert keys <= rec.keys()
        assert rec["certificate"] in ("exists", "blocked", "unknown")
        assert 2 <= rec["robots"] <= 6
    md = (kept / "campaign.md").read_text()
    assert "| converged | 6 |" in md


def test_a_short_campaign_has_no_crash_and_no_collision(tmp_path: Path) -> None:
    p = mmr("campaign", "--seeds", "100..124", "--mode", "both", "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr
    campaign = json.loads((tmp_path / "campaign.json").read_text())
    md = (tmp_path / "campaign.md").read_text()
    print("\n" + md)
    runs = campaign["runs"]
    assert len(runs) == 48
    assert [(r["seed"], r["mode"]) for r in runs] == [(s, m) for s in range(100, 124) for m in ("converged", "rti")]
    verdicts = [r["verdict"] for r in runs]
    assert verdicts.count("crash") == 0, [r for r in runs if r["verdict"] == "crash"]
    assert verdicts.count("collision") == 0, [r for r in runs if r["verdict"] == "collision"]
    for r in runs:
        if r["verdict"] == "no_path":
            assert r["message"], r
            assert f"| {r['seed']} | {r['mode']} |" in md
        if r["verdict"] == "reached":
            assert r["time_to_goal_s"] is not None and r["min_static_clearance_m"] > 0
        # a certified blockage is never reached
        if r["certificate"] == "blocked":
            assert r["verdict"] != "reached", r


def test_world_is_reproducible(tmp_path: Path) -> None:
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    assert mmr("world", "17", "--out", str(a)).returncode == 0
    assert mmr("world", "17", "--out", str(b)).returncode == 0
    text = a.read_text()
    assert text == b.read_text()
    assert text.startswith("# mmr world 17: certificate ")
    printed = mmr("world", "17")
    assert printed.returncode == 0 and printed.stdout.strip() == text.strip()


def test_bad_seed_ranges_are_usage_errors(tmp_path: Path) -> None:
    for bad in ("5..3", "3..3", "x..4", "7"):
        p = mmr("campaign", "--seeds", bad, "--out", str(tmp_path / "bad"))
        assert p.returncode == 2, (bad, p.stderr)
        assert f"--seeds {bad}" in p.stderr
