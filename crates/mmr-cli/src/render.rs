//! SVG drawings of the planner's outputs (kept out of the planning library).

use mmr_core::geometry::Point2;
use mmr_core::regions::{FreeRegions, SeedKind};
use mmr_core::scenario::Scenario;
use std::fmt::Write;

/// World-to-SVG mapping: y up, a fixed pixel scale.
pub struct Canvas {
    bounds: [f64; 4],
    scale: f64,
    body: String,
}

impl Canvas {
    fn new(bounds: [f64; 4]) -> Self {
        let span = (bounds[2] - bounds[0]).max(bounds[3] - bounds[1]);
        Self { bounds, scale: 800.0 / span, body: String::new() }
    }

    fn px(&self, p: Point2) -> (f64, f64) {
        ((p[0] - self.bounds[0]) * self.scale + 20.0, (self.bounds[3] - p[1]) * self.scale + 20.0)
    }

    fn polygon(&mut self, pts: &[Point2], style: &str) {
        let mut d = String::new();
        for p in pts {
            let (x, y) = self.px(*p);
            let _ = write!(d, "{x:.2},{y:.2} ");
        }
        let _ = writeln!(self.body, r#"<polygon points="{}" {style}/>"#, d.trim_end());
    }

    fn polyline(&mut self, pts: &[Point2], style: &str) {
        let mut d = String::new();
        for p in pts {
            let (x, y) = self.px(*p);
            let _ = write!(d, "{x:.2},{y:.2} ");
        }
        let _ = writeln!(self.body, r#"<polyline points="{}" {style}/>"#, d.trim_end());
    }

    fn circle(&mut self, c: Point2, r_px: f64, style: &str) {
        let (x, y) = self.px(c);
        let _ = writeln!(self.body, r#"<circle cx="{x:.2}" cy="{y:.2}" r="{r_px:.2}" {style}/>"#);
    }

    fn text(&mut self, p: Point2, dx: f64, s: &str, style: &str) {
        let (x, y) = self.px(p);
        let _ = writeln!(self.body, r#"<text x="{:.2}" y="{:.2}" {style}>{s}</text>"#, x + dx, y - dx);
    }

    fn finish(self) -> String {
        let w = (self.bounds[2] - self.bounds[0]) * self.scale + 40.0;
        let h = (self.bounds[3] - self.bounds[1]) * self.scale + 40.0;
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n{}</svg>\n",
            self.body
        )
    }
}

fn draw_world(c: &mut Canvas, scenario: &Scenario) {
    let b = scenario.world.bounds;
    c.polygon(&[[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]], r#"fill="none" stroke="black" stroke-width="2""#);
    for o in &scenario.world.obstacles {
        c.polygon(o, r##"fill="#888" stroke="#444" stroke-width="1""##);
    }
    let s = scenario.task.start;
    let g = scenario.task.goal;
    c.circle([s[0], s[1]], 6.0, r##"fill="#1a7f37""##);
    c.text([s[0], s[1]], 8.0, "start", r#"font-size="14""#);
    c.circle([g[0], g[1]], 6.0, r##"fill="#cf222e""##);
    c.text([g[0], g[1]], 8.0, "goal", r#"font-size="14""#);
}

/// Bounds, obstacles, regions (targeted in green, random in blue) and the numbered targeted
/// seeds (hollow when skipped), like the paper's Figs. 4 and 5.
pub fn regions_svg(scenario: &Scenario, free: &FreeRegions) -> String {
    let mut c = Canvas::new(scenario.world.bounds);
    for r in &free.regions {
        let style = match r.kind {
            SeedKind::Targeted => r##"fill="#2da44e" fill-opacity="0.18" stroke="#1a7f37" stroke-width="1.5""##,
            SeedKind::Random | SeedKind::Endpoint => r##"fill="#0969da" fill-opacity="0.10" stroke="#0969da" stroke-width="1""##,
        };
        c.polygon(&r.vertices, style);
    }
    draw_world(&mut c, scenario);
    for s in &free.targeted_seeds {
        let style = if s.region.is_some() { r##"fill="#9a6700""## } else { r##"fill="white" stroke="#9a6700" stroke-width="1.5""## };
        c.circle(s.point, 4.0, style);
        c.text(s.point, 5.0, &s.rank.to_string(), r##"font-size="12" fill="#9a6700""##);
    }
    for r in free.regions.iter().filter(|r| r.kind == SeedKind::Random) {
        c.circle(r.seed, 2.5, r##"fill="#0969da""##);
    }
    c.finish()
}

/// Regions around the path, the path, the reference and the formation at each path node,
/// like the paper's Fig. 6.
pub fn plan_svg(scenario: &Scenario, free: &FreeRegions, plan: &mmr_core::global_plan::GlobalPlan, reference: &mmr_core::reference::ReferenceTrajectory) -> String {
    let mut c = Canvas::new(scenario.world.bounds);
    let on_path: Vec<usize> = plan.path_regions.clone();
    for (k, r) in free.regions.iter().enumerate() {
        let style = if on_path.contains(&k) {
            r##"fill="#2da44e" fill-opacity="0.16" stroke="#1a7f37" stroke-width="1.2""##
        } else {
            r##"fill="none" stroke="#0969da" stroke-opacity="0.35" stroke-width="0.8""##
        };
        c.polygon(&r.vertices, style);
    }
    draw_world(&mut c, scenario);
    let path: Vec<Point2> = plan.path.iter().map(|&k| [plan.nodes[k].object[0], plan.nodes[k].object[1]]).collect();
    c.polyline(&path, r##"fill="none" stroke="black" stroke-width="2""##);
    let reference_points: Vec<Point2> = reference.samples.iter().map(|s| s.position).collect();
    c.polyline(&reference_points, r##"fill="none" stroke="#cf222e" stroke-width="1.5" stroke-dasharray="6 3""##);
    if let Ok(model) = mmr_core::formation::FormationModel::new(&scenario.team) {
        for &k in &plan.path {
            draw_formation(&mut c, &model, &plan.nodes[k].configuration());
        }
    }
    c.finish()
}

/// Bases, arms and the object of one formation configuration.
pub fn draw_formation(c: &mut Canvas, model: &mmr_core::formation::FormationModel, x: &[f64]) {
    if let Ok(obj) = model.object_polygon_world(x) {
        c.polygon(&obj, r##"fill="#54aeff" fill-opacity="0.6" stroke="#0550ae" stroke-width="1""##);
    }
    for i in 0..model.n_robots() {
        if let Ok(base) = model.base_footprint_world(x, i) {
            c.polygon(&base, r##"fill="#4ac26b" fill-opacity="0.7" stroke="#116329" stroke-width="1""##);
        }
        if let Ok((a, b)) = model.arm_segment(x, i) {
            c.polyline(&[a, b], r##"stroke="#cf222e" stroke-width="2""##);
        }
    }
}
