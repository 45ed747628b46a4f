//! SVG drawings of the world, the plan and the formation on a [`Canvas`] (axes in metres,
//! a legend): the `regions.svg`/`plan.svg` figures of `mmr regions`/`mmr plan`, and the
//! snapshots of a run (the paper's Figs. 7–9).

use crate::analysis::{Frame, Scene, Source};
pub use crate::canvas::{Canvas, Symbol};
pub use crate::text::escape;
use mmr_core::geometry::Point2;
use mmr_core::regions::{FreeRegions, SeedKind};
use mmr_core::scenario::Scenario;

// One style per kind of thing, used by the drawing and by its legend entry.
const OBSTACLE: &str = r##"fill="#888" stroke="#444" stroke-width="1""##;
const PATH_REGION: &str =
    r##"fill="#2da44e" fill-opacity="0.16" stroke="#1a7f37" stroke-width="1.2""##;
const OTHER_REGION: &str =
    r##"fill="none" stroke="#0969da" stroke-opacity="0.35" stroke-width="0.8""##;
const TARGETED_REGION: &str =
    r##"fill="#2da44e" fill-opacity="0.18" stroke="#1a7f37" stroke-width="1.5""##;
const RANDOM_REGION: &str =
    r##"fill="#0969da" fill-opacity="0.10" stroke="#0969da" stroke-width="1""##;
const BASELINE_REGION: &str = r##"fill="#2da44e" fill-opacity="0.30" stroke="#116329" stroke-width="1.5" stroke-dasharray="5 3""##;
const REFERENCE: &str =
    r##"fill="none" stroke="#cf222e" stroke-width="1.5" stroke-dasharray="6 3""##;
const PATH: &str = r##"fill="none" stroke="black" stroke-width="2""##;
const TRAVELLED: &str = r##"fill="none" stroke="#0550ae" stroke-width="2""##;
const OBJECT: &str = r##"fill="#54aeff" fill-opacity="0.7" stroke="#0550ae" stroke-width="1""##;
const BASE: &str = r##"fill="#4ac26b" fill-opacity="0.8" stroke="#116329" stroke-width="1""##;
const ARM: &str = r##"stroke="#cf222e" stroke-width="2.5" stroke-linecap="round""##;
const DYNAMIC: &str = r##"fill="#bf8700" stroke="#6e4b00" stroke-width="1.5""##;
const PREDICTION: &str =
    r##"fill="#bf8700" fill-opacity="0.2" stroke="#9a6700" stroke-opacity="0.3""##;
const START: &str = r##"fill="#1a7f37" stroke="white" stroke-width="1.5""##;
const GOAL: &str = r##"fill="#cf222e" stroke="white" stroke-width="1.5""##;
const SEED: &str = r##"fill="#9a6700""##;
const SKIPPED_SEED: &str = r##"fill="white" stroke="#9a6700" stroke-width="1.5""##;

fn draw_bounds_and_obstacles(c: &mut Canvas, scenario: &Scenario) {
    let b = scenario.world.bounds;
    c.polygon(
        &[[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]],
        r#"class="bounds" fill="none" stroke="black" stroke-width="2""#,
    );
    for o in &scenario.world.obstacles {
        c.polygon(o, &format!(r#"class="obstacle" {OBSTACLE}"#));
    }
    // the map's outlines as they are (holes left free by the even-odd rule), not the
    // convex pieces the planner uses
    if let Some(map) = &scenario.world.map_outline {
        for comp in &map.components {
            let rings: Vec<&[Point2]> = std::iter::once(comp.outer.as_slice())
                .chain(comp.holes.iter().map(|h| h.as_slice()))
                .collect();
            c.rings(
                &rings,
                &format!(r#"class="map" fill-rule="evenodd" {OBSTACLE}"#),
            );
        }
    }
}

/// Start and goal object positions, drawn last (on top of the formation).
fn draw_start_goal(c: &mut Canvas, scenario: &Scenario) {
    let s = scenario.task.start;
    let g = scenario.task.goal;
    c.circle([s[0], s[1]], 6.0, &format!(r#"class="start" {START}"#));
    c.circle([g[0], g[1]], 6.0, &format!(r#"class="goal" {GOAL}"#));
}

/// Legend entries of the world (obstacles, start, goal).
fn world_legend() -> [(Symbol, &'static str); 3] {
    [
        (Symbol::Area(OBSTACLE), "static obstacle"),
        (Symbol::Dot(START), "start"),
        (Symbol::Dot(GOAL), "goal"),
    ]
}

/// Legend entries of the formation.
fn formation_legend() -> [(Symbol, &'static str); 3] {
    [
        (Symbol::Area(OBJECT), "object"),
        (Symbol::Area(BASE), "bases"),
        (Symbol::Line(ARM), "arms"),
    ]
}

/// Bounds, obstacles, regions (targeted in green, random in blue) and the numbered targeted
/// seeds (hollow when skipped), like the paper's Figs. 4 and 5.
pub fn regions_svg(scenario: &Scenario, free: &FreeRegions) -> String {
    let mut c = Canvas::new(scenario.world.bounds);
    for r in &free.regions {
        let style = match r.kind {
            SeedKind::Targeted => TARGETED_REGION,
            SeedKind::Random | SeedKind::Endpoint | SeedKind::Corridor => RANDOM_REGION,
        };
        c.polygon(&r.vertices, &format!(r#"class="region" {style}"#));
    }
    draw_bounds_and_obstacles(&mut c, scenario);
    for s in &free.targeted_seeds {
        let style = if s.region.is_some() {
            SEED
        } else {
            SKIPPED_SEED
        };
        c.circle(s.point, 4.0, style);
        c.text(
            s.point,
            5.0,
            &s.rank.to_string(),
            r##"font-size="12" fill="#9a6700""##,
        );
    }
    for r in free.regions.iter().filter(|r| r.kind == SeedKind::Random) {
        c.circle(r.seed, 2.5, r##"fill="#0969da""##);
    }
    draw_start_goal(&mut c, scenario);
    let mut legend = vec![
        (Symbol::Area(TARGETED_REGION), "targeted region"),
        (
            Symbol::Area(RANDOM_REGION),
            "endpoint, random, corridor region",
        ),
        (Symbol::Dot(SEED), "targeted seed (rank)"),
        (Symbol::Dot(SKIPPED_SEED), "skipped seed"),
    ];
    legend.extend(world_legend());
    c.legend(&legend);
    c.finish()
}

/// Regions around the path, the path, the reference and the formation at each path node,
/// like the paper's Fig. 6.
pub fn plan_svg(
    scenario: &Scenario,
    free: &FreeRegions,
    plan: &mmr_core::global_plan::GlobalPlan,
    reference: &mmr_core::reference::ReferenceTrajectory,
) -> String {
    let regions: Vec<(Vec<Point2>, bool)> = free
        .regions
        .iter()
        .enumerate()
        .map(|(k, r)| (r.vertices.clone(), plan.path_regions.contains(&k)))
        .collect();
    let path: Vec<Point2> = plan
        .path
        .iter()
        .map(|&k| [plan.nodes[k].object[0], plan.nodes[k].object[1]])
        .collect();
    let reference_points: Vec<Point2> = reference.samples.iter().map(|s| s.position).collect();
    let configurations: Vec<Vec<f64>> = plan
        .path
        .iter()
        .map(|&k| plan.nodes[k].configuration())
        .collect();
    let model = mmr_core::formation::FormationModel::new(&scenario.team).ok();
    plan_figure(
        scenario,
        &regions,
        &path,
        &reference_points,
        model.as_ref(),
        &configurations,
    )
}

/// The plan figure from its parts (shared by `plan_svg` and the plan.json renderer).
pub(crate) fn plan_figure(
    scenario: &Scenario,
    regions: &[(Vec<Point2>, bool)],
    path: &[Point2],
    reference: &[Point2],
    model: Option<&mmr_core::formation::FormationModel>,
    configurations: &[Vec<f64>],
) -> String {
    let mut c = Canvas::new(scenario.world.bounds);
    for (v, on_path) in regions {
        let style = if *on_path { PATH_REGION } else { OTHER_REGION };
        c.polygon(v, &format!(r#"class="region" {style}"#));
    }
    draw_bounds_and_obstacles(&mut c, scenario);
    c.polyline(path, &format!(r#"class="path" {PATH}"#));
    c.polyline(reference, &format!(r#"class="reference" {REFERENCE}"#));
    if let Some(model) = model {
        for x in configurations {
            draw_formation(&mut c, model, x);
        }
    }
    draw_start_goal(&mut c, scenario);
    let mut legend = vec![
        (Symbol::Area(PATH_REGION), "free region of the path"),
        (Symbol::Area(OTHER_REGION), "other free region"),
        (Symbol::Line(PATH), "path (formation nodes)"),
        (Symbol::Line(REFERENCE), "reference"),
    ];
    legend.extend(formation_legend());
    legend.extend(world_legend());
    c.legend(&legend);
    c.finish()
}

/// Bases, arms and the object of one formation configuration.
pub fn draw_formation(c: &mut Canvas, model: &mmr_core::formation::FormationModel, x: &[f64]) {
    if let Ok(obj) = model.object_polygon_world(x) {
        c.polygon(&obj, &format!(r#"class="object" {OBJECT}"#));
    }
    for i in 0..model.n_robots() {
        if let Ok(base) = model.base_footprint_world(x, i) {
            c.polygon(&base, &format!(r#"class="base" {BASE}"#));
        }
        if let Ok((a, b)) = model.arm_segment(x, i) {
            c.polyline(&[a, b], &format!(r#"class="arm" {ARM}"#));
        }
    }
}

fn draw_frame_formation(c: &mut Canvas, f: &Frame, arm_circles: bool) {
    c.raw(r#"<g class="formation">"#);
    c.polygon(&f.object, &format!(r#"class="object" {OBJECT}"#));
    for b in &f.bases {
        c.polygon(b, &format!(r#"class="base" {BASE}"#));
    }
    for a in &f.arms {
        c.polyline(a, &format!(r#"class="arm" {ARM}"#));
    }
    if arm_circles {
        for a in &f.arm_circles {
            c.circle_m([a[0], a[1]], a[2], r##"class="arm-circle" fill="none" stroke="#cf222e" stroke-opacity="0.5" stroke-dasharray="3 2""##);
        }
    }
    c.raw("</g>");
}

/// Options of a snapshot drawing.
#[derive(Debug, Clone, Copy)]
pub struct SnapshotStyle {
    /// Pixels of the longer world side.
    pub size_px: f64,
    /// Draw the free regions.
    pub regions: bool,
    /// Draw the predicted obstacle states.
    pub predictions: bool,
    /// Draw the arm collision circles.
    pub arm_circles: bool,
    /// Draw the caption (time, margins).
    pub caption: bool,
}

impl Default for SnapshotStyle {
    fn default() -> Self {
        Self {
            size_px: 800.0,
            regions: true,
            predictions: true,
            arm_circles: false,
            caption: true,
        }
    }
}

/// A snapshot at frame `k` like the paper's Figs. 7–9: bounds, static obstacles, the free
/// regions around the path, the reference, the travelled object path, the dynamic
/// obstacles now (solid) and predicted over the horizon (lighter), the formation, axes in
/// metres, a legend and a caption with the time and the margins.
pub fn snapshot_svg(scene: &Scene, k: usize, style: &SnapshotStyle) -> String {
    let mut c = Canvas::with_size(scene.scenario.world.bounds, style.size_px);
    let Some(last) = scene.frames.len().checked_sub(1) else {
        return c.finish();
    };
    let k = k.min(last);
    let f = &scene.frames[k];
    // a baseline run shows the baseline's own free area, not the regions of the path it
    // was given (the paper's Fig. 9, right column)
    let baseline_run = !scene.baseline_regions.is_empty();
    let path_regions = style.regions && !baseline_run;
    if path_regions {
        for (v, on_path) in &scene.regions {
            if *on_path {
                c.polygon(v, &format!(r#"class="region" {PATH_REGION}"#));
            }
        }
    }
    let baseline_region = scene.baseline_region_at(f.t);
    if let Some(v) = baseline_region {
        c.polygon(v, &format!(r#"class="baseline-region" {BASELINE_REGION}"#));
    }
    draw_bounds_and_obstacles(&mut c, &scene.scenario);
    let reference: Vec<Point2> = scene.plan.reference.iter().map(|r| [r[1], r[2]]).collect();
    c.polyline(&reference, &format!(r#"class="reference" {REFERENCE}"#));
    let travelled: Vec<Point2> = scene.frames[..=k]
        .iter()
        .map(|f| [f.x[0], f.x[1]])
        .collect();
    c.polyline(&travelled, &format!(r#"class="travelled" {TRAVELLED}"#));
    let has_dynamic = !f.dynamic.is_empty();
    if style.predictions {
        let steps = 4;
        for j in (1..=steps).rev() {
            let tau = scene.horizon_s * j as f64 / steps as f64;
            let opacity = 0.35 * (1.0 - (j as f64 - 1.0) / steps as f64) + 0.05;
            for o in f.predicted(tau) {
                c.circle_m([o[0], o[1]], o[2], &format!(r##"class="prediction" fill="#bf8700" fill-opacity="{opacity:.2}" stroke="#9a6700" stroke-opacity="{opacity:.2}""##));
            }
        }
    }
    for o in &f.dynamic {
        c.circle_m(
            [o[0], o[1]],
            o[2],
            &format!(r#"class="dynamic-obstacle" {DYNAMIC}"#),
        );
    }
    draw_frame_formation(&mut c, f, style.arm_circles);
    draw_start_goal(&mut c, &scene.scenario);
    let horizon = format!(
        "predicted over {} s",
        mmr_core::scenario::validate::show(scene.horizon_s)
    );
    let mut legend = Vec::new();
    if path_regions {
        legend.push((Symbol::Area(PATH_REGION), "free region of the path"));
    }
    if baseline_region.is_some() {
        legend.push((
            Symbol::Area(BASELINE_REGION),
            "position-time region now (Alonso-Mora et al.)",
        ));
    }
    legend.push((Symbol::Line(REFERENCE), "reference"));
    legend.push((Symbol::Line(TRAVELLED), "travelled (object)"));
    if has_dynamic {
        legend.push((Symbol::Dot(DYNAMIC), "dynamic obstacle"));
        if style.predictions {
            legend.push((Symbol::Dot(PREDICTION), horizon.as_str()));
        }
    }
    legend.extend(formation_legend());
    legend.extend(world_legend());
    c.legend(&legend);
    if style.caption {
        let metres = |d: f64| {
            if d.is_finite() {
                format!("{d:.3} m")
            } else {
                "none".to_string()
            }
        };
        let dm = f.dynamic_margin.map_or("none".to_string(), metres);
        let kind = match scene.source {
            Source::Run => "",
            Source::PlanReplay => " (reference replay, not a simulation)",
        };
        let text = format!(
            "t = {:.1} s · static margin {} · dynamic margin {dm}{kind}",
            f.t,
            metres(f.static_margin)
        );
        c.caption(&text, "caption");
    }
    c.finish()
}

/// The plan figure (like Fig. 6) of a scene built from a plan.
pub fn plan_snapshot_svg(scene: &Scene) -> String {
    let p = &scene.plan;
    let path: Vec<Point2> = p
        .path
        .iter()
        .filter_map(|&k| p.nodes.get(k))
        .map(|n| [n.object[0], n.object[1]])
        .collect();
    let reference: Vec<Point2> = p.reference.iter().map(|r| [r[1], r[2]]).collect();
    let configurations: Vec<Vec<f64>> = p
        .path
        .iter()
        .filter_map(|&k| p.nodes.get(k))
        .map(|n| {
            let mut x = n.object.to_vec();
            x.extend(n.robots.iter().flatten());
            x
        })
        .collect();
    plan_figure(
        &scene.scenario,
        &scene.regions,
        &path,
        &reference,
        Some(&scene.model),
        &configurations,
    )
}
