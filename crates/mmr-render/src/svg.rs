//! SVG drawings of the world, the plan and the formation: the small [`Canvas`], the
//! `regions.svg`/`plan.svg` figures of `mmr regions`/`mmr plan`, and the snapshots of a
//! run (the paper's Figs. 7–9).

use crate::analysis::{Frame, Scene, Source};
use mmr_core::geometry::Point2;
use mmr_core::regions::{FreeRegions, SeedKind};
use mmr_core::scenario::Scenario;
use std::fmt::Write;

/// World-to-SVG mapping: y up, a fixed pixel scale, a 20 px margin.
pub struct Canvas {
    bounds: [f64; 4],
    scale: f64,
    extra_height: f64,
    body: String,
}

impl Canvas {
    /// A canvas whose longer world side is 800 px.
    pub fn new(bounds: [f64; 4]) -> Self {
        Self::with_size(bounds, 800.0)
    }

    /// A canvas whose longer world side is `size_px`.
    pub fn with_size(bounds: [f64; 4], size_px: f64) -> Self {
        let span = (bounds[2] - bounds[0]).max(bounds[3] - bounds[1]).max(1e-9);
        Self {
            bounds,
            scale: size_px / span,
            extra_height: 0.0,
            body: String::new(),
        }
    }

    /// Pixels per metre.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// World point to pixel coordinates.
    pub fn px(&self, p: Point2) -> (f64, f64) {
        (
            (p[0] - self.bounds[0]) * self.scale + 20.0,
            (self.bounds[3] - p[1]) * self.scale + 20.0,
        )
    }

    /// A closed polygon with SVG attributes `style`.
    pub fn polygon(&mut self, pts: &[Point2], style: &str) {
        let d = self.points(pts);
        let _ = writeln!(self.body, r#"<polygon points="{d}" {style}/>"#);
    }

    /// Closed rings as one path (a polygon with holes under `fill-rule="evenodd"`).
    pub fn rings(&mut self, rings: &[&[Point2]], style: &str) {
        let d: Vec<String> = rings
            .iter()
            .filter(|r| !r.is_empty())
            .map(|r| format!("M{}Z", self.points(r)))
            .collect();
        let _ = writeln!(self.body, r#"<path d="{}" {style}/>"#, d.join(" "));
    }

    /// An open polyline.
    pub fn polyline(&mut self, pts: &[Point2], style: &str) {
        let d = self.points(pts);
        let _ = writeln!(self.body, r#"<polyline points="{d}" {style}/>"#);
    }

    fn points(&self, pts: &[Point2]) -> String {
        let mut d = String::new();
        for p in pts {
            let (x, y) = self.px(*p);
            let _ = write!(d, "{x:.2},{y:.2} ");
        }
        d.trim_end().to_string()
    }

    /// A circle of radius `r_px` pixels.
    pub fn circle(&mut self, c: Point2, r_px: f64, style: &str) {
        let (x, y) = self.px(c);
        let _ = writeln!(
            self.body,
            r#"<circle cx="{x:.2}" cy="{y:.2}" r="{r_px:.2}" {style}/>"#
        );
    }

    /// A circle of radius `r_m` metres.
    pub fn circle_m(&mut self, c: Point2, r_m: f64, style: &str) {
        self.circle(c, r_m * self.scale, style);
    }

    /// Text at a world point, shifted by `dx` px right and up (`s` is XML-escaped).
    pub fn text(&mut self, p: Point2, dx: f64, s: &str, style: &str) {
        let (x, y) = self.px(p);
        let _ = writeln!(
            self.body,
            r#"<text x="{:.2}" y="{:.2}" {style}>{}</text>"#,
            x + dx,
            y - dx,
            escape(s)
        );
    }

    /// Text at pixel coordinates below the world (in the caption band of
    /// [`Self::caption_band`]).
    pub fn raw(&mut self, svg: &str) {
        self.body.push_str(svg);
        self.body.push('\n');
    }

    /// Adds `h` px below the world for captions; returns the y pixel where it starts.
    pub fn caption_band(&mut self, h: f64) -> f64 {
        let y = (self.bounds[3] - self.bounds[1]) * self.scale + 40.0 + self.extra_height;
        self.extra_height += h;
        y
    }

    /// The SVG document.
    pub fn finish(self) -> String {
        let w = (self.bounds[2] - self.bounds[0]) * self.scale + 40.0;
        let h = (self.bounds[3] - self.bounds[1]) * self.scale + 40.0 + self.extra_height;
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\" font-family=\"DejaVu Sans, sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n{}</svg>\n",
            self.body
        )
    }
}

/// XML-escapes text content.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn draw_bounds_and_obstacles(c: &mut Canvas, scenario: &Scenario) {
    let b = scenario.world.bounds;
    c.polygon(
        &[[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]],
        r#"class="bounds" fill="none" stroke="black" stroke-width="2""#,
    );
    for o in &scenario.world.obstacles {
        c.polygon(
            o,
            r##"class="obstacle" fill="#888" stroke="#444" stroke-width="1""##,
        );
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
                r##"class="map" fill="#888" fill-rule="evenodd" stroke="#444" stroke-width="1""##,
            );
        }
    }
}

fn draw_start_goal(c: &mut Canvas, scenario: &Scenario, labels: bool) {
    let s = scenario.task.start;
    let g = scenario.task.goal;
    c.circle([s[0], s[1]], 6.0, r##"fill="#1a7f37""##);
    c.circle([g[0], g[1]], 6.0, r##"fill="#cf222e""##);
    if labels {
        c.text([s[0], s[1]], 8.0, "start", r#"font-size="14""#);
        c.text([g[0], g[1]], 8.0, "goal", r#"font-size="14""#);
    }
}

fn draw_world(c: &mut Canvas, scenario: &Scenario) {
    draw_bounds_and_obstacles(c, scenario);
    draw_start_goal(c, scenario, true);
}

const PATH_REGION: &str =
    r##"class="region" fill="#2da44e" fill-opacity="0.16" stroke="#1a7f37" stroke-width="1.2""##;
const OTHER_REGION: &str =
    r##"class="region" fill="none" stroke="#0969da" stroke-opacity="0.35" stroke-width="0.8""##;

/// Bounds, obstacles, regions (targeted in green, random in blue) and the numbered targeted
/// seeds (hollow when skipped), like the paper's Figs. 4 and 5.
pub fn regions_svg(scenario: &Scenario, free: &FreeRegions) -> String {
    let mut c = Canvas::new(scenario.world.bounds);
    for r in &free.regions {
        let style = match r.kind {
            SeedKind::Targeted => {
                r##"fill="#2da44e" fill-opacity="0.18" stroke="#1a7f37" stroke-width="1.5""##
            }
            SeedKind::Random | SeedKind::Endpoint | SeedKind::Corridor => {
                r##"fill="#0969da" fill-opacity="0.10" stroke="#0969da" stroke-width="1""##
            }
        };
        c.polygon(&r.vertices, style);
    }
    draw_world(&mut c, scenario);
    for s in &free.targeted_seeds {
        let style = if s.region.is_some() {
            r##"fill="#9a6700""##
        } else {
            r##"fill="white" stroke="#9a6700" stroke-width="1.5""##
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
        c.polygon(v, if *on_path { PATH_REGION } else { OTHER_REGION });
    }
    draw_world(&mut c, scenario);
    c.polyline(
        path,
        r##"class="path" fill="none" stroke="black" stroke-width="2""##,
    );
    c.polyline(reference, r##"class="reference" fill="none" stroke="#cf222e" stroke-width="1.5" stroke-dasharray="6 3""##);
    if let Some(model) = model {
        for x in configurations {
            draw_formation(&mut c, model, x);
        }
    }
    c.finish()
}

/// Bases, arms and the object of one formation configuration.
pub fn draw_formation(c: &mut Canvas, model: &mmr_core::formation::FormationModel, x: &[f64]) {
    if let Ok(obj) = model.object_polygon_world(x) {
        c.polygon(
            &obj,
            r##"fill="#54aeff" fill-opacity="0.6" stroke="#0550ae" stroke-width="1""##,
        );
    }
    for i in 0..model.n_robots() {
        if let Ok(base) = model.base_footprint_world(x, i) {
            c.polygon(
                &base,
                r##"fill="#4ac26b" fill-opacity="0.7" stroke="#116329" stroke-width="1""##,
            );
        }
        if let Ok((a, b)) = model.arm_segment(x, i) {
            c.polyline(&[a, b], r##"stroke="#cf222e" stroke-width="2""##);
        }
    }
}

fn draw_frame_formation(c: &mut Canvas, f: &Frame, arm_circles: bool) {
    c.raw(r#"<g class="formation">"#);
    c.polygon(
        &f.object,
        r##"class="object" fill="#54aeff" fill-opacity="0.7" stroke="#0550ae" stroke-width="1""##,
    );
    for b in &f.bases {
        c.polygon(
            b,
            r##"class="base" fill="#4ac26b" fill-opacity="0.8" stroke="#116329" stroke-width="1""##,
        );
    }
    for a in &f.arms {
        c.polyline(
            a,
            r##"class="arm" stroke="#cf222e" stroke-width="2.5" stroke-linecap="round""##,
        );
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
/// obstacles now (solid) and predicted over the horizon (lighter), the formation.
pub fn snapshot_svg(scene: &Scene, k: usize, style: &SnapshotStyle) -> String {
    let mut c = Canvas::with_size(scene.scenario.world.bounds, style.size_px);
    let Some(f) = scene
        .frames
        .get(k.min(scene.frames.len().saturating_sub(1)))
    else {
        return c.finish();
    };
    if style.regions {
        for (v, on_path) in &scene.regions {
            if *on_path {
                c.polygon(v, PATH_REGION);
            }
        }
    }
    draw_bounds_and_obstacles(&mut c, &scene.scenario);
    let reference: Vec<Point2> = scene.plan.reference.iter().map(|r| [r[1], r[2]]).collect();
    c.polyline(&reference, r##"class="reference" fill="none" stroke="#cf222e" stroke-width="1.5" stroke-dasharray="6 3""##);
    let travelled: Vec<Point2> = scene.frames[..=k.min(scene.frames.len() - 1)]
        .iter()
        .map(|f| [f.x[0], f.x[1]])
        .collect();
    c.polyline(
        &travelled,
        r##"class="travelled" fill="none" stroke="#0550ae" stroke-width="2""##,
    );
    draw_start_goal(&mut c, &scene.scenario, false);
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
            r##"class="dynamic-obstacle" fill="#bf8700" stroke="#6e4b00" stroke-width="1.5""##,
        );
    }
    draw_frame_formation(&mut c, f, style.arm_circles);
    if style.caption {
        let y = c.caption_band(34.0);
        let dm = f
            .dynamic_margin
            .map_or("none".to_string(), |d| format!("{d:.3} m"));
        let kind = match scene.source {
            Source::Run => "",
            Source::PlanReplay => "  (reference replay, not a simulation)",
        };
        let text = format!(
            "t = {:.1} s · static margin {:.3} m · dynamic margin {dm}{kind}",
            f.t, f.static_margin
        );
        c.raw(&format!(
            r#"<text class="caption" x="20" y="{:.1}" font-size="16">{}</text>"#,
            y + 4.0,
            escape(&text)
        ));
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
