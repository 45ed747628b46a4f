"""The HTML viewer (viewer.html of `mmr render`) in a real headless browser.

Debian's `chromium` driven by Playwright (the system browser via `executable_path`; no
`playwright install`). The page is the viewer of a closed-loop run of case 1 (`mmr run`, which renders
its run.json). Skips,
with the reason, when Playwright, the `mmr` binary or Chromium is missing.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

sync_api = pytest.importorskip(
    "playwright.sync_api", reason="playwright is not installed (scripts/python-env installs it)"
)


def _chromium() -> str:
    for candidate in (os.environ.get("MMR_CHROMIUM"), shutil.which("chromium"), shutil.which("chromium-browser")):
        if candidate and Path(candidate).exists():
            return candidate
    pytest.skip("no chromium executable (apt-get install chromium, or set MMR_CHROMIUM)")


def _mmr() -> str:
    cli = os.environ.get("MMR_CLI") or str(REPO / "target" / "release" / "mmr")
    if not Path(cli).exists():
        pytest.skip(f"the mmr binary {cli} is missing (set MMR_CLI; scripts/test does)")
    return cli


@pytest.fixture(scope="module")
def viewer(tmp_path_factory: pytest.TempPathFactory) -> Path:
    cli = _mmr()
    out = tmp_path_factory.mktemp("viewer")
    # A closed-loop run of case 1 (about 20-30 s); `mmr run` renders its viewer.html.
    subprocess.run(
        [cli, "run", str(REPO / "scenarios" / "case1.yaml"), "--out", str(out)], check=True, capture_output=True
    )
    return out / "viewer.html"


@pytest.fixture(scope="module")
def page(viewer: Path):
    exe = _chromium()
    with sync_api.sync_playwright() as p:
        try:
            browser = p.chromium.launch(executable_path=exe, headless=True, args=["--no-sandbox", "--disable-gpu"])
        except Exception as e:  # a chromium that cannot start here is an environment problem
            pytest.skip(f"chromium {exe} does not start: {e}")
        pg = browser.new_page(viewport={"width": 1400, "height": 1000})
        errors: list[str] = []
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        pg.goto(viewer.as_uri())
        pg.wait_for_selector("#formation")
        pg.errors = errors  # type: ignore[attr-defined]
        yield pg
        browser.close()


def _data(page) -> dict:
    return json.loads(page.eval_on_selector("#run-data", "e => e.textContent").replace("<\\/", "</"))


def _seek(page, k: int) -> None:
    page.eval_on_selector(
        "#slider", "(e, v) => { e.value = String(v); e.dispatchEvent(new Event('input', {bubbles: true})); }", k
    )


def _state(page) -> dict:
    return page.evaluate(
        """() => ({
            frame: Number(document.getElementById('formation').dataset.frame),
            object: document.getElementById('object').getAttribute('points'),
            base: document.querySelector('#formation .base').getAttribute('points'),
            static: document.getElementById('readout-static').dataset.value,
            dynamic: document.getElementById('readout-dynamic').dataset.value,
            text: document.getElementById('readout').textContent,
            time: document.getElementById('time').textContent,
        })"""
    )


def test_loads_without_errors_and_shows_frame_0(page) -> None:
    data = _data(page)
    assert data["kind"] == "run" and len(data["frames"]) > 100
    s = _state(page)
    assert s["frame"] == 0 and s["object"] and s["base"]
    assert page.get_attribute("#slider", "max") == str(len(data["frames"]) - 1)
    assert page.errors == []  # type: ignore[attr-defined]


def test_slider_moves_the_formation_and_the_readout_follows(page) -> None:
    frames = _data(page)["frames"]
    _seek(page, 0)
    before = _state(page)
    for k in (len(frames) // 3, (2 * len(frames)) // 3, len(frames) - 1):
        _seek(page, k)
        s = _state(page)
        assert s["frame"] == k
        assert s["object"] != before["object"] and s["base"] != before["base"], "the formation did not move"
        f = frames[k]
        assert float(s["static"]) == pytest.approx(f["static_margin"], abs=1e-9)
        assert float(s["dynamic"]) == pytest.approx(f["dynamic_margin"], abs=1e-9)
        # The text shows the same numbers, rounded (JS toFixed and Python may round a tie apart).
        shown = [float(v) for v in re.findall(r"margin\s+(-?[0-9.]+) m", s["text"])]
        assert shown == pytest.approx([f["static_margin"], f["dynamic_margin"]], abs=6e-4)
        assert float(re.fullmatch(r"t = (-?[0-9.]+) s", s["time"]).group(1)) == pytest.approx(f["t"], abs=0.051)
        before = s
    # A real key press on the focused slider steps one frame back.
    page.focus("#slider")
    page.keyboard.press("ArrowLeft")
    assert _state(page)["frame"] == len(frames) - 2


def test_play_pause_and_toggles(page) -> None:
    _seek(page, 0)
    page.select_option("#speed", "8")
    page.click("#play")
    page.wait_for_function("() => Number(document.getElementById('formation').dataset.frame) > 5", timeout=10_000)
    page.click("#play")
    assert page.text_content("#play") == "Play"
    paused = _state(page)["frame"]
    page.wait_for_timeout(300)
    assert _state(page)["frame"] == paused, "still playing after pause"
    for toggle, group, initially_hidden in (
        ("#toggle-regions", "#regions", False),
        ("#toggle-predictions", "#predictions", False),
        ("#toggle-arm-circles", "#arm-circles", True),
    ):
        hidden = lambda group=group: "hidden" in (page.get_attribute(group, "class") or "")  # noqa: E731
        assert hidden() == initially_hidden, toggle
        page.click(toggle)
        assert hidden() != initially_hidden, toggle
    shot = os.environ.get("MMR_VIEWER_SCREENSHOT")
    if shot:
        page.screenshot(path=shot, full_page=True)


def test_hovering_the_margin_chart_reads_the_margins(page) -> None:
    box = page.locator("#margin-chart").bounding_box()
    assert box is not None
    page.mouse.move(box["x"] + box["width"] * 0.5, box["y"] + box["height"] * 0.5)
    text = page.text_content("#hover-readout") or ""
    assert text.startswith("t = ") and "static" in text and "dynamic" in text


def test_the_page_draws_the_runs_reference(page, viewer: Path) -> None:
    # read from the page, not from the embedded data: the polyline the browser draws
    points = page.get_attribute("#reference", "points") or ""
    run = json.loads((viewer.parent / "run.json").read_text())
    assert len(points.split()) == len(run["reference"]) > 100
    first = [float(v) for v in points.split()[0].split(",")]
    last = [float(v) for v in points.split()[-1].split(",")]
    assert first != last, "the reference polyline is a single point"


def test_chart_has_round_distinct_ticks_labelled_axes_and_its_legend_outside_the_data(page) -> None:
    for axis in ("x", "y"):
        labels = page.eval_on_selector_all(
            f"#margin-chart .tick[data-axis='{axis}']", "es => es.map(e => e.textContent)"
        )
        assert len(labels) >= 3 and len(set(labels)) == len(labels), labels
        values = [float(v) for v in labels]
        steps = {round(b - a, 9) for a, b in zip(values, values[1:])}
        assert len(steps) == 1, f"{axis} ticks not evenly spaced: {labels}"
        (step,) = steps
        mantissa = step / 10 ** math.floor(math.log10(step))
        assert any(abs(mantissa - m) < 1e-6 for m in (1, 2, 2.5, 5)), f"{axis} step {step} is not round"
    assert page.text_content("#chart-xlabel") == "time (s)"
    assert page.text_content("#chart-ylabel") == "margin (m)"
    plot = page.eval_on_selector("#margin-chart rect", "e => e.getBoundingClientRect().toJSON()")
    legend = page.eval_on_selector("#chart-legend", "e => e.getBoundingClientRect().toJSON()")
    chart = page.eval_on_selector("#margin-chart", "e => e.getBoundingClientRect().toJSON()")
    assert legend["left"] >= plot["right"], (legend, plot)
    assert legend["right"] <= chart["right"] + 0.5, (legend, chart)
    scene_ticks = page.eval_on_selector_all("#scene-axes .tick", "es => es.map(e => e.textContent)")
    assert "0" in scene_ticks and len(scene_ticks) >= 6
    assert "reference" in (page.text_content("#scene-legend") or "")
