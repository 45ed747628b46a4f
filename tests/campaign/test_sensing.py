"""`mmr campaign --noise-m M --noise-rad R --delay-s D`: every generated world gets that
sensing model (the scenario's `sensing` section, noise seed = world seed), the kept
scenario.yaml carries it (so `mmr run` on it repeats the run), the setting is recorded
in campaign.json, and values out of the fields' ranges are usage errors naming the flag.

The mmr binary: $MMR_CLI (scripts/test sets it), default target/release/mmr.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MMR = os.environ.get("MMR_CLI", str(ROOT / "target" / "release" / "mmr"))


def mmr(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([MMR, *args], capture_output=True, text=True, timeout=900)


def test_every_world_gets_the_sensing_model(tmp_path: Path) -> None:
    p = mmr(
        "campaign",
        "--seeds",
        "0..4",
        "--keep-runs",
        "--noise-m",
        "0.005",
        "--noise-rad",
        "0.004",
        "--delay-s",
        "0.05",
        "--out",
        str(tmp_path),
    )
    assert p.returncode == 0, p.stderr
    campaign = json.loads((tmp_path / "campaign.json").read_text())
    assert campaign["sensing"] == {"noise_m": 0.005, "noise_rad": 0.004, "delay_s": 0.05}
    simulated = 0
    for rec in campaign["runs"]:
        text = (tmp_path / str(rec["seed"]) / rec["mode"] / "scenario.yaml").read_text()
        assert "\nsensing:\n" in text, text[-400:]
        assert "noise_m: 0.005" in text and "noise_rad: 0.004" in text and "delay_s: 0.05" in text
        assert f"seed: {rec['seed']}\n" in text
        assert rec["verdict"] != "crash", rec
        if rec["outcome"] is not None:
            simulated += 1
            # the true team's grasp opens under noise (an ideal run holds it to 1e-4)
            assert 1e-4 < rec["max_grasp_error"] < 0.013, rec
    assert simulated >= 1


def test_the_default_is_the_ideal_loop(tmp_path: Path) -> None:
    p = mmr("campaign", "--seeds", "0..2", "--keep-runs", "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr
    campaign = json.loads((tmp_path / "campaign.json").read_text())
    assert campaign["sensing"] == {"noise_m": 0.0, "noise_rad": 0.0, "delay_s": 0.0}
    for rec in campaign["runs"]:
        text = (tmp_path / str(rec["seed"]) / rec["mode"] / "scenario.yaml").read_text()
        assert "\nsensing:" not in text


def test_out_of_range_settings_are_usage_errors(tmp_path: Path) -> None:
    for flag, bad in (("--noise-m", "0.5"), ("--noise-rad", "-0.1"), ("--delay-s", "0.4"), ("--delay-s", "nan")):
        p = mmr("campaign", "--seeds", "0..1", flag, bad, "--out", str(tmp_path / "bad"))
        assert p.returncode == 2, (flag, bad, p.stderr)
        assert flag in p.stderr and "must be in [" in p.stderr, p.stderr
