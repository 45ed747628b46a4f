//! The self-contained HTML viewer: one file, the scene embedded as JSON
//! (`<script type="application/json" id="run-data">`), vanilla JS drawing inline SVG, no
//! network. Stable element ids for tests: `#scene` (the SVG), `#formation` (the formation
//! group, `data-frame`/`data-t` attributes), `#slider`, `#play`, `#speed`, `#time`,
//! `#toggle-regions`, `#toggle-predictions`, `#toggle-arm-circles`, `#readout` (with
//! `#readout-static`, `#readout-dynamic`, `#readout-grasp`, each with `data-value` in
//! metres), `#reference` (the reference polyline), `#scene-axes`, `#scene-legend`,
//! `#margin-chart` (with `#chart-legend`, `#chart-xlabel`, `#chart-ylabel` and `.tick`
//! labels with `data-axis`) and `#hover-readout`.

use crate::analysis::{Scene, Source};
use serde_json::{json, Value};

fn r4(v: f64) -> Value {
    if v.is_finite() {
        json!((v * 1e4).round() / 1e4)
    } else {
        Value::Null
    }
}

fn r6(v: f64) -> Value {
    if v.is_finite() {
        json!((v * 1e6).round() / 1e6)
    } else {
        Value::Null
    }
}

fn pts(v: &[[f64; 2]]) -> Value {
    Value::Array(v.iter().map(|p| json!([r4(p[0]), r4(p[1])])).collect())
}

fn circles(v: &[[f64; 3]]) -> Value {
    Value::Array(
        v.iter()
            .map(|c| json!([r4(c[0]), r4(c[1]), r4(c[2])]))
            .collect(),
    )
}

/// The JSON the viewer embeds (also handy for tests): world, regions, reference and per
/// frame the drawn shapes and the margins.
pub fn viewer_data(scene: &Scene) -> Value {
    let steps = 4;
    let frames: Vec<Value> = scene
        .frames
        .iter()
        .map(|f| {
            let predictions: Vec<Value> = (1..=steps)
                .map(|j| circles(&f.predicted(scene.horizon_s * j as f64 / steps as f64)))
                .collect();
            json!({
                "t": r4(f.t),
                "object": pts(&f.object),
                "bases": f.bases.iter().map(|b| pts(b)).collect::<Vec<_>>(),
                "arms": f.arms.iter().map(|a| pts(a)).collect::<Vec<_>>(),
                "arm_circles": circles(&f.arm_circles),
                "dynamic": circles(&f.dynamic),
                "predictions": predictions,
                "static_margin": r6(f.static_margin),
                "dynamic_margin": f.dynamic_margin.map_or(Value::Null, r6),
                "grasp_error": r6(f.grasp_error()),
            })
        })
        .collect();
    let s = &scene.scenario;
    json!({
        "kind": match scene.source { Source::Run => "run", Source::PlanReplay => "plan-replay" },
        "name": s.name,
        "bounds": s.world.bounds,
        "obstacles": s.world.obstacles.iter().map(|o| pts(o)).collect::<Vec<_>>(),
        "map": s.world.map_outline.iter().flat_map(|m| m.components.iter()).map(|c| std::iter::once(&c.outer).chain(c.holes.iter()).map(|r| pts(r)).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "regions": scene.regions.iter().map(|(v, on)| json!({"vertices": pts(v), "on_path": on})).collect::<Vec<_>>(),
        "reference": scene.plan.reference.iter().map(|r| json!([r4(r[1]), r4(r[2])])).collect::<Vec<_>>(),
        "start": s.task.start,
        "goal": s.task.goal,
        "d_safe": s.planner.d_safe_m,
        "d_safe_dyn": s.planner.d_safe_dyn_m,
        "horizon_s": scene.horizon_s,
        "frames": frames,
    })
}

const TEMPLATE: &str = include_str!("viewer.html");

/// The viewer page for `scene`.
pub fn viewer_html(scene: &Scene) -> String {
    // `<\/` keeps a `</script>` inside a string from closing the data block.
    let data = viewer_data(scene).to_string().replace("</", "<\\/");
    let title = match scene.source {
        Source::Run => format!("mmr run — {}", scene.scenario.name),
        Source::PlanReplay => format!(
            "mmr plan — {} (reference replay, not a simulation)",
            scene.scenario.name
        ),
    };
    TEMPLATE
        .replace("__TITLE__", &crate::svg::escape(&title))
        .replacen("__DATA__", &data, 1)
}
