//! `mmr render`: PNGs are valid, of the expected size and not blank; SVGs hold the expected
//! elements; the GIF has several frames; the viewer embeds the data; bad input exits 2.
//!
//! The run.json used here is a **renderer fixture**, not a planner result: the case-1
//! reference of a real `mmr plan`, replayed kinematically (formations interpolated between
//! the path nodes by `formation_from_object_pose`, obstacles at constant velocity).

use mmr_render::resvg::tiny_skia::Pixmap;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn mmr() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mmr"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mmr-render-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// plan.json of case 1 (from the real planner) and the run.json fixture built from it.
fn inputs() -> &'static (PathBuf, PathBuf) {
    static INPUTS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    INPUTS.get_or_init(|| {
        let dir = temp_dir("inputs");
        let scenario = format!("{}/../../scenarios/case1.yaml", env!("CARGO_MANIFEST_DIR"));
        let o = mmr().args(["plan", &scenario, "--out"]).arg(&dir).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let plan_path = dir.join("plan.json");
        let text = std::fs::read_to_string(&plan_path).unwrap();
        let plan_value: Value = serde_json::from_str(&text).unwrap();
        let mmr_render::Input::Plan(plan) = mmr_render::Input::from_json_str(&text, &plan_path).unwrap() else { panic!("plan.json not read as a plan") };
        // Renderer fixture: every 5th reference sample (0.5 s), replayed kinematically.
        let scene = mmr_render::Scene::from_plan_replay(&plan, &plan_path, 5).unwrap();
        let n = scene.model.n_robots();
        let steps: Vec<Value> = scene
            .frames
            .iter()
            .map(|f| {
                let robots: Vec<&[f64]> = (0..n).map(|i| &f.x[3 + 6 * i..9 + 6 * i]).collect();
                json!({"t": f.t, "object": &f.x[..3], "robots": robots, "controls": vec![vec![0.0; 6]; n], "dynamic_obstacles": f.dynamic})
            })
            .collect();
        // as `mmr run` writes it: the plan without its reference, which is top-level
        let mut plan_record = plan_value.clone();
        plan_record.as_object_mut().unwrap().remove("reference");
        let run = json!({
            "fixture": "renderer test fixture: kinematic replay of the case-1 reference, NOT a planner result",
            "scenario": plan_value["scenario"],
            "regions": plan_value["regions"],
            "plan": plan_record,
            "reference": plan_value["reference"],
            "steps": steps,
            "horizons": [{"t": 0.0, "solve_s": 0.01, "method": "interior_point", "newton_iterations": 3, "sqp_iterations": 0, "factorisations": 3, "status": "fixture"}],
            // (the replay ends at the goal; render accepts only outcomes a run can have)
            "outcome": "reached_goal",
            "summary": {},
        });
        let run_path = dir.join("run.json");
        std::fs::write(&run_path, run.to_string()).unwrap();
        (plan_path, run_path)
    })
}

fn rendered_run() -> &'static PathBuf {
    static OUT: OnceLock<PathBuf> = OnceLock::new();
    OUT.get_or_init(|| {
        let out = temp_dir("run");
        let o = mmr()
            .arg("render")
            .arg(&inputs().1)
            .args(["--times", "0,20,40", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    })
}

/// Decodes a PNG, checks its size and that it is not blank (luminance variance).
fn check_png(path: &Path, width: u32, height: u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    let pm = Pixmap::decode_png(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        (pm.width(), pm.height()),
        (width, height),
        "{}",
        path.display()
    );
    let lum: Vec<f64> = pm
        .pixels()
        .iter()
        .map(|p| (p.red() as f64 + p.green() as f64 + p.blue() as f64) / 3.0)
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let var = lum.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / lum.len() as f64;
    assert!(
        var > 50.0,
        "{} looks blank (variance {var:.1})",
        path.display()
    );
    let dark = lum.iter().filter(|v| **v < 128.0).count();
    assert!(
        dark > 500,
        "{} has almost nothing drawn ({dark} dark pixels)",
        path.display()
    );
}

#[test]
fn run_snapshots_are_valid_pngs_and_svgs_with_the_scene() {
    let out = rendered_run();
    for t in ["000.0", "020.0", "040.0"] {
        let svg = std::fs::read_to_string(out.join(format!("snapshot_t{t}s.svg"))).unwrap();
        assert!(svg.starts_with("<svg"));
        assert_eq!(
            svg.matches(r#"class="obstacle""#).count(),
            7,
            "case 1 has 7 static obstacles"
        );
        assert_eq!(svg.matches(r#"class="base""#).count(), 5, "five bases");
        assert_eq!(svg.matches(r#"class="arm""#).count(), 5, "five arms");
        assert_eq!(svg.matches(r#"class="object""#).count(), 1);
        assert_eq!(svg.matches(r#"class="dynamic-obstacle""#).count(), 1);
        assert!(
            svg.matches(r#"class="prediction""#).count() >= 2,
            "predicted obstacle states"
        );
        assert!(
            svg.contains(r#"class="region""#)
                && svg.contains(r#"class="reference""#)
                && svg.contains("static margin")
        );
        // the reference is drawn: its polyline has every sample of the run's reference
        // (run.json's top-level `reference`), not an empty point list
        let line = svg
            .lines()
            .find(|l| l.contains(r#"class="reference""#))
            .unwrap();
        assert_eq!(
            polyline_points(line),
            run_reference_len(),
            "points of the reference polyline"
        );
        assert!(
            polyline_points(
                svg.lines()
                    .find(|l| l.contains(r#"class="travelled""#))
                    .unwrap()
            ) >= 1
        );
        check_png_of_svg(&out.join(format!("snapshot_t{t}s.png")), &svg);
    }
}

/// Number of points of a `<polyline points="...">` element.
fn polyline_points(line: &str) -> usize {
    line.split(r#"points=""#)
        .nth(1)
        .and_then(|r| r.split('"').next())
        .unwrap_or("")
        .split_whitespace()
        .count()
}

/// Number of samples of the fixture run.json's `reference`.
fn run_reference_len() -> usize {
    let run: Value = serde_json::from_str(&std::fs::read_to_string(&inputs().1).unwrap()).unwrap();
    run["reference"].as_array().unwrap().len()
}

/// The `width` and `height` an SVG declares.
fn svg_size(svg: &str) -> (u32, u32) {
    let attr = |name: &str| -> u32 {
        let head = &svg[..svg.find('>').unwrap()];
        head.split(&format!(" {name}=\""))
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no {name} in {head}"))
    };
    (attr("width"), attr("height"))
}

/// `check_png` at the size the SVG it was rasterised from declares.
fn check_png_of_svg(path: &Path, svg: &str) {
    let (w, h) = svg_size(svg);
    check_png(path, w, h);
}

#[test]
fn plots_are_valid_pngs_and_svgs() {
    let out = rendered_run();
    for (stem, panels, needle) in [
        ("margins", 2, "d_safe_dyn"),
        ("base_pose", 3, "base heading"),
        ("joints", 3, "q2 (prismatic reach)"),
        ("ee_tracking", 3, "EE tracking error"),
        ("grasp_error", 2, "EE distance error"),
    ] {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert_eq!(
            svg.matches(r#"<g class="panel">"#).count(),
            panels,
            "{stem}"
        );
        assert!(svg.contains(needle), "{stem} lacks {needle}");
        assert!(svg.matches(r#"class="series""#).count() >= 2, "{stem}");
        check_png(
            &out.join(format!("{stem}.png")),
            900,
            70 + 230 * panels as u32,
        );
    }
    // ee_tracking draws the EE positions the reference asks for: a dashed line per robot
    // with a point at every step
    let svg = std::fs::read_to_string(out.join("ee_tracking.svg")).unwrap();
    let steps = scene_of_run().frames.len();
    let dashed: Vec<&str> = svg
        .lines()
        .filter(|l| l.contains(r#"class="series""#) && l.contains("stroke-dasharray"))
        .collect();
    assert_eq!(dashed.len(), 2 * 5, "x and y of five EE references");
    for l in dashed {
        let d = l.split(r#"d=""#).nth(1).unwrap().split('"').next().unwrap();
        assert_eq!(d.split_whitespace().count(), steps, "{l}");
    }
}

/// The scene of the fixture run.json, as `mmr render` reads it.
fn scene_of_run() -> mmr_render::Scene {
    let path = &inputs().1;
    let mmr_render::Input::Run(run) = mmr_render::Input::from_file(path).unwrap() else {
        panic!("run.json not read as a run")
    };
    mmr_render::Scene::from_run(&run, path).unwrap()
}

/// Every `<g class="axis" ...>` group of an SVG: its `data-axis` and its tick labels.
fn axes(svg: &str) -> Vec<(String, Vec<String>)> {
    svg.split(r#"<g class="axis" data-axis=""#)
        .skip(1)
        .map(|part| {
            let name = part.split('"').next().unwrap().to_string();
            let body = &part[..part.find("</g>").unwrap()];
            let labels = body
                .split(r#"<text class="tick""#)
                .skip(1)
                .map(|t| t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()].to_string())
                .collect();
            (name, labels)
        })
        .collect()
}

/// Every axis has at least two tick labels and no two alike; every text element lies
/// inside the image as the rasteriser lays it out with the system fonts.
fn check_ticks_and_text(what: &str, svg: &str) {
    let found = axes(svg);
    assert!(!found.is_empty(), "{what}: no axes");
    for (axis, labels) in found {
        assert!(labels.len() >= 2, "{what} axis {axis}: {labels:?}");
        let mut sorted = labels.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), labels.len(), "{what} axis {axis}: {labels:?}");
    }
    let ((w, h), boxes) = mmr_render::raster::text_boxes(svg, what).unwrap();
    assert!(
        boxes.len() > 10,
        "{what}: {} text elements laid out (are the system fonts missing?)",
        boxes.len()
    );
    for b in boxes {
        let [x0, y0, x1, y1] = b.bounds;
        assert!(
            x0 >= 0.0 && y0 >= 0.0 && x1 <= w && y1 <= h,
            "{what}: {:?} at {:?} leaves the {w}x{h} image",
            b.text,
            b.bounds
        );
    }
}

#[test]
fn every_figure_has_distinct_ticks_and_its_text_inside() {
    let mut svgs: Vec<(String, String)> = Vec::new();
    let mut add_dir = |dir: &Path| {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "svg") {
                svgs.push((
                    p.display().to_string(),
                    std::fs::read_to_string(&p).unwrap(),
                ));
            }
        }
    };
    add_dir(rendered_run());
    add_dir(&rendered_plan());
    // the GIF's frames at its smallest and default sizes, and a replay's longer caption
    let scene = scene_of_run();
    for size_px in [200.0, 300.0, 360.0] {
        let style = mmr_render::svg::SnapshotStyle {
            size_px,
            ..Default::default()
        };
        for k in [0, scene.frames.len() / 2, scene.frames.len() - 1] {
            svgs.push((
                format!("GIF frame {k} at {size_px} px"),
                mmr_render::svg::snapshot_svg(&scene, k, &style),
            ));
        }
    }
    let mmr_render::Input::Plan(plan) = mmr_render::Input::from_file(&inputs().0).unwrap() else {
        panic!()
    };
    let replay = mmr_render::Scene::from_plan_replay(&plan, &inputs().0, 5).unwrap();
    svgs.push((
        "replay snapshot at 300 px".into(),
        mmr_render::svg::snapshot_svg(
            &replay,
            3,
            &mmr_render::svg::SnapshotStyle {
                size_px: 300.0,
                ..Default::default()
            },
        ),
    ));
    svgs.push((
        "replay margins".into(),
        mmr_render::plots::margins_svg(&replay),
    ));
    assert!(svgs.len() >= 20, "{} figures", svgs.len());
    for (what, svg) in &svgs {
        check_ticks_and_text(what, svg);
    }
}

fn rendered_plan() -> PathBuf {
    static OUT: OnceLock<PathBuf> = OnceLock::new();
    OUT.get_or_init(|| {
        let out = temp_dir("plan-figures");
        let o = mmr()
            .arg("render")
            .arg(&inputs().0)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    })
    .clone()
}

/// A closed-loop run of case 1 with a sensing model has a grasp error of millimetres: the
/// figure plots it in mm; the ideal fixture's is at round-off level and says so.
#[test]
fn grasp_error_is_readable_for_a_noisy_run_and_says_round_off_for_an_ideal_one() {
    let dir = temp_dir("noisy");
    let scenario = format!("{}/../../scenarios/case1.yaml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(scenario).unwrap()
        + "\nsensing:\n  noise_m: 0.005\n  noise_rad: 0.005\n  delay_s: 0.05\n  seed: 1\n";
    let noisy = dir.join("case1_noisy.yaml");
    std::fs::write(&noisy, text).unwrap();
    let out = dir.join("run");
    let o = mmr()
        .arg("run")
        .arg(&noisy)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(out.join("grasp_error.svg")).unwrap();
    assert!(
        svg.contains("error (mm)") && !svg.contains("round-off"),
        "{svg}"
    );
    assert!(
        svg.contains("sensing noise 0.005 m"),
        "the title names the sensing model"
    );
    for stem in ["grasp_error", "margins", "ee_tracking"] {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        check_ticks_and_text(stem, &svg);
    }
    let ideal = std::fs::read_to_string(rendered_run().join("grasp_error.svg")).unwrap();
    assert!(ideal.contains("round-off level"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gif_has_many_frames_of_one_size() {
    let file = std::fs::File::open(rendered_run().join("run.gif")).unwrap();
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(file).unwrap();
    let (w, h) = (dec.width(), dec.height());
    // the size of the snapshot drawing at the GIF's default size
    let scene = scene_of_run();
    let style = mmr_render::svg::SnapshotStyle {
        size_px: mmr_render::animation::GifOptions::default().size_px,
        ..Default::default()
    };
    let (sw, sh) = svg_size(&mmr_render::svg::snapshot_svg(&scene, 0, &style));
    assert_eq!((u32::from(w), u32::from(h)), (sw, sh));
    let mut frames = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (w, h));
        frames += 1;
    }
    assert!(frames > 1, "{frames} frames");
}

#[test]
fn viewer_embeds_the_frames_and_has_the_controls() {
    let html = std::fs::read_to_string(rendered_run().join("viewer.html")).unwrap();
    for id in [
        "slider",
        "play",
        "speed",
        "readout",
        "readout-static",
        "readout-dynamic",
        "toggle-regions",
        "toggle-predictions",
        "toggle-arm-circles",
        "margin-chart",
        "hover-readout",
        "scene",
    ] {
        assert!(html.contains(&format!("id=\"{id}\"")), "viewer lacks #{id}");
    }
    assert!(
        html.contains(r#"id: "formation""#),
        "the script creates #formation"
    );
    let outside_links =
        html.matches("http").count() - html.matches("http://www.w3.org/2000/svg").count();
    assert_eq!(
        outside_links, 0,
        "the viewer must not reference the network"
    );
    assert!(
        !html.contains("<script src") && !html.contains("<link"),
        "the viewer must be self-contained"
    );
    let start = html
        .find(r#"<script type="application/json" id="run-data">"#)
        .unwrap();
    let body = &html[start..];
    let json_text = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    let data: Value = serde_json::from_str(&json_text.replace("<\\/", "</")).unwrap();
    let run: Value = serde_json::from_str(&std::fs::read_to_string(&inputs().1).unwrap()).unwrap();
    assert_eq!(
        data["frames"].as_array().unwrap().len(),
        run["steps"].as_array().unwrap().len()
    );
    assert_eq!(data["kind"], "run");
    assert_eq!(
        data["reference"].as_array().unwrap().len(),
        run["reference"].as_array().unwrap().len(),
        "the viewer embeds the run's reference"
    );
    assert!(data["frames"][0]["static_margin"].as_f64().unwrap() > 0.0);
}

#[test]
fn replay_satisfies_the_grasp_constraints() {
    let (plan_path, _) = inputs();
    let mmr_render::Input::Plan(plan) = mmr_render::Input::from_file(plan_path).unwrap() else {
        panic!()
    };
    let scene = mmr_render::Scene::from_plan_replay(&plan, plan_path, 1).unwrap();
    assert_eq!(scene.frames.len(), plan.plan.reference.len());
    for f in &scene.frames {
        assert!(
            f.grasp_residual < 1e-9 && f.grasp_error() < 1e-9,
            "t = {}: {} {}",
            f.t,
            f.grasp_residual,
            f.grasp_error()
        );
        assert!(f.static_margin.is_finite() && f.dynamic_margin.is_some());
    }
}

#[test]
fn plan_input_writes_the_plan_snapshot_and_viewer() {
    let out = temp_dir("plan");
    let o = mmr()
        .arg("render")
        .arg(&inputs().0)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(out.join("plan_snapshot.svg")).unwrap();
    assert!(svg.contains(r#"class="path""#) && svg.contains(r#"class="reference""#));
    check_png_of_svg(&out.join("plan_snapshot.png"), &svg);
    let html = std::fs::read_to_string(out.join("viewer.html")).unwrap();
    assert!(html.contains("plan-replay") && html.contains("reference replay, not a simulation"));
    assert!(
        !out.join("run.gif").exists(),
        "the GIF is written only with --replay"
    );
    let _ = std::fs::remove_dir_all(&out);
}

fn expect_exit_2(input: &Path, needle: &str) {
    let out = temp_dir("bad-out");
    let o = mmr()
        .arg("render")
        .arg(input)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&input.display().to_string()) && stderr.contains(needle),
        "{stderr}"
    );
}

#[test]
fn bad_inputs_exit_2_with_the_path_and_the_problem() {
    let dir = temp_dir("bad");
    expect_exit_2(&dir.join("missing.json"), "cannot read");
    let p = dir.join("garbage.json");
    std::fs::write(&p, "{ not json").unwrap();
    expect_exit_2(&p, "not valid JSON");
    let p = dir.join("neither.json");
    std::fs::write(&p, "{\"x\": 1}").unwrap();
    expect_exit_2(&p, "neither a run.json");
    let mut run: Value =
        serde_json::from_str(&std::fs::read_to_string(&inputs().1).unwrap()).unwrap();
    run["steps"][3]["robots"].as_array_mut().unwrap().pop();
    let p = dir.join("short.json");
    std::fs::write(&p, run.to_string()).unwrap();
    expect_exit_2(&p, "steps[3] has 4 robots");
    run["steps"][2]["object"] = json!("nope");
    let p = dir.join("typed.json");
    std::fs::write(&p, run.to_string()).unwrap();
    expect_exit_2(&p, "steps[2].object");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run of the Alonso-Mora et al. baseline draws, in its snapshots, the section of its
/// position-time region in force (the paper's Fig. 9, right column) in place of the free
/// regions of the path; an mmr run draws those regions and no baseline region.
#[test]
fn a_baseline_run_s_snapshots_draw_its_region_and_mmr_s_the_path_regions() {
    let scenario = format!(
        "{}/../../scenarios/comparison_fig10.yaml",
        env!("CARGO_MANIFEST_DIR")
    );
    for (planner, baseline) in [("alonso_mora", true), ("mmr", false)] {
        let dir = temp_dir(&format!("fig9-{planner}"));
        let o = mmr()
            .args([
                "run",
                &scenario,
                "--no-render",
                "--planner",
                planner,
                "--out",
            ])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let run: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
        // the section in force at 8 s: the last solve at or before it
        let recorded = run["horizons"]
            .as_array()
            .unwrap()
            .iter()
            .rfind(|h| h["t"].as_f64().unwrap() <= 8.0 + 1e-9)
            .and_then(|h| h["alonso_mora_region"].as_array().cloned());
        assert_eq!(recorded.is_some(), baseline, "{planner}");
        let o = mmr()
            .arg("render")
            .arg(dir.join("run.json"))
            .args(["--times", "8", "--no-gif", "--out"])
            .arg(dir.join("fig"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let svg = std::fs::read_to_string(dir.join("fig").join("snapshot_t008.0s.svg")).unwrap();
        let drawn: Vec<&str> = svg
            .lines()
            .filter(|l| l.contains(r#"class="baseline-region""#))
            .collect();
        assert_eq!(drawn.len(), usize::from(baseline), "{planner}");
        assert_eq!(svg.contains(r#"class="region""#), !baseline, "{planner}");
        if let Some(vertices) = recorded {
            // one polygon point per recorded vertex
            let points = drawn[0]
                .split("points=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            assert_eq!(points.split_whitespace().count(), vertices.len());
        }
    }
}
