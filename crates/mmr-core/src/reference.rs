//! The reference trajectory `p_r` of the online planner (sections "Path Finding" and
//! "Cost Function"): the global plan's piecewise-linear path smoothed at its corners with
//! cubic Bézier segments, parametrised by the normalised arc length `c_t in [0, 1]`, timed
//! at the operating speed `v_op` and sampled every `Tc`.
//!
//! At a corner `P_k` the path is cut at `A = P_k - d u_in` and `B = P_k + d u_out`
//! (`d` at most half of either adjacent segment and [`MAX_CORNER_CUT_M`]) and joined by the
//! cubic Bézier with control points `A, A + 2/3 (P_k - A), B + 2/3 (P_k - B), B`, which is
//! tangent to both segments. Every smoothed corner is checked: if a point of the curve does
//! not hold the object circle (with `d_safe`) inside some free region, that corner keeps
//! its straight segments.

use crate::geometry::Point2;
use crate::regions::FreeRegion;
use serde::Serialize;

/// Largest distance from a corner at which its Bézier blend starts (m).
pub const MAX_CORNER_CUT_M: f64 = 0.6;

/// Points per Bézier segment used for the arc-length table and the clearance check.
const CURVE_POINTS: usize = 64;

/// One sample of the reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReferenceSample {
    /// Time from the start (s).
    pub t: f64,
    /// Object centre `[x, y]` (m).
    pub position: Point2,
    /// Object heading (rad), interpolated between the path nodes' headings.
    pub psi: f64,
    /// Normalised path parameter `c_t in [0, 1]`.
    pub c: f64,
}

/// The timed reference trajectory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceTrajectory {
    /// Samples every `Tc` from `t = 0` to the arrival time (the last sample is at the goal).
    pub samples: Vec<ReferenceSample>,
    /// Length of the smoothed path (m).
    pub length_m: f64,
    /// Duration at `v_op` (s).
    pub duration_s: f64,
    /// Sampling step `Tc` (s).
    pub step_s: f64,
    /// Corners that kept their straight segments because the blend left the free space.
    pub straight_corners: Vec<usize>,
}

impl ReferenceTrajectory {
    /// The reference at time `t` (s), linearly interpolated between samples; held at the
    /// ends outside `[0, duration]`.
    pub fn at(&self, t: f64) -> ReferenceSample {
        let Some(first) = self.samples.first() else {
            return ReferenceSample {
                t,
                position: [0.0, 0.0],
                psi: 0.0,
                c: 0.0,
            };
        };
        if self.samples.len() == 1 || t <= first.t {
            return ReferenceSample { t, ..*first };
        }
        let k = ((t / self.step_s).floor() as usize).min(self.samples.len() - 2);
        let (a, b) = (self.samples[k], self.samples[k + 1]);
        let span = (b.t - a.t).max(1e-12);
        let w = ((t - a.t) / span).clamp(0.0, 1.0);
        ReferenceSample {
            t,
            position: [
                a.position[0] + w * (b.position[0] - a.position[0]),
                a.position[1] + w * (b.position[1] - a.position[1]),
            ],
            psi: a.psi + w * (b.psi - a.psi),
            c: a.c + w * (b.c - a.c),
        }
    }
}

/// The reference of a global plan: its path's object centres and headings, the clearance
/// `r_obj + d_safe`, `v_op` and `Tc` from the scenario.
pub fn for_plan(
    scenario: &crate::scenario::Scenario,
    free: &crate::regions::FreeRegions,
    plan: &crate::global_plan::GlobalPlan,
) -> ReferenceTrajectory {
    let waypoints: Vec<Point2> = plan
        .path
        .iter()
        .map(|&k| [plan.nodes[k].object[0], plan.nodes[k].object[1]])
        .collect();
    let headings: Vec<f64> = plan.path.iter().map(|&k| plan.nodes[k].object[2]).collect();
    build(
        &waypoints,
        &headings,
        &free.regions,
        plan.object_radius_m + scenario.planner.d_safe_m,
        scenario.planner.operating_speed_mps,
        scenario.planner.step_s,
    )
}

fn bezier(p: [Point2; 4], s: f64) -> Point2 {
    let u = 1.0 - s;
    let w = [u * u * u, 3.0 * u * u * s, 3.0 * u * s * s, s * s * s];
    [
        w[0] * p[0][0] + w[1] * p[1][0] + w[2] * p[2][0] + w[3] * p[3][0],
        w[0] * p[0][1] + w[1] * p[1][1] + w[2] * p[2][1] + w[3] * p[3][1],
    ]
}

/// Builds the reference through `waypoints` (object centres) with `headings` (rad) at them,
/// keeping the object circle of radius `clearance_m` inside the `regions`; `speed_mps` is
/// `v_op` and `step_s` is `Tc`.
pub fn build(
    waypoints: &[Point2],
    headings: &[f64],
    regions: &[FreeRegion],
    clearance_m: f64,
    speed_mps: f64,
    step_s: f64,
) -> ReferenceTrajectory {
    let held = |p: Point2| regions.iter().any(|r| r.clearance(p) >= clearance_m - 1e-9);
    // Dense polyline of the smoothed path, with the heading carried along.
    let mut dense: Vec<(Point2, f64)> = Vec::new();
    let mut straight_corners = Vec::new();
    let m = waypoints.len();
    if m == 0 {
        return ReferenceTrajectory {
            samples: Vec::new(),
            length_m: 0.0,
            duration_s: 0.0,
            step_s,
            straight_corners,
        };
    }
    let lerp = |a: Point2, b: Point2, t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    dense.push((waypoints[0], headings[0]));
    for k in 1..m.saturating_sub(1) {
        let (a, p, b) = (waypoints[k - 1], waypoints[k], waypoints[k + 1]);
        let (l_in, l_out) = (
            (p[0] - a[0]).hypot(p[1] - a[1]),
            (b[0] - p[0]).hypot(b[1] - p[1]),
        );
        let d = (0.5 * l_in).min(0.5 * l_out).min(MAX_CORNER_CUT_M);
        if d <= 1e-9 {
            dense.push((p, headings[k]));
            continue;
        }
        let start = lerp(p, a, d / l_in);
        let end = lerp(p, b, d / l_out);
        let ctrl = [
            start,
            lerp(start, p, 2.0 / 3.0),
            lerp(end, p, 2.0 / 3.0),
            end,
        ];
        let curve: Vec<Point2> = (0..=CURVE_POINTS)
            .map(|i| bezier(ctrl, i as f64 / CURVE_POINTS as f64))
            .collect();
        if curve.iter().all(|&q| held(q)) {
            let h_start = headings[k - 1] + (1.0 - d / l_in) * (headings[k] - headings[k - 1]);
            let h_end = headings[k] + (d / l_out) * (headings[k + 1] - headings[k]);
            for (i, q) in curve.into_iter().enumerate() {
                let s = i as f64 / CURVE_POINTS as f64;
                let h = if s < 0.5 {
                    h_start + 2.0 * s * (headings[k] - h_start)
                } else {
                    headings[k] + (2.0 * s - 1.0) * (h_end - headings[k])
                };
                dense.push((q, h));
            }
        } else {
            straight_corners.push(k);
            dense.push((p, headings[k]));
        }
    }
    if m > 1 {
        dense.push((waypoints[m - 1], headings[m - 1]));
    }
    // Arc length table.
    let mut s = vec![0.0; dense.len()];
    for i in 1..dense.len() {
        s[i] =
            s[i - 1] + (dense[i].0[0] - dense[i - 1].0[0]).hypot(dense[i].0[1] - dense[i - 1].0[1]);
    }
    let length_m = *s.last().unwrap_or(&0.0);
    let duration_s = length_m / speed_mps;
    let count = (duration_s / step_s).ceil() as usize;
    let mut samples = Vec::with_capacity(count + 1);
    let mut j = 0;
    for k in 0..=count {
        let t = (k as f64 * step_s).min(duration_s);
        let arc = (speed_mps * t).min(length_m);
        while j + 1 < s.len() - 1 && s[j + 1] < arc {
            j += 1;
        }
        let (p, h) = if dense.len() == 1 {
            dense[0]
        } else {
            let span = (s[j + 1] - s[j]).max(1e-15);
            let w = ((arc - s[j]) / span).clamp(0.0, 1.0);
            (
                lerp(dense[j].0, dense[j + 1].0, w),
                dense[j].1 + w * (dense[j + 1].1 - dense[j].1),
            )
        };
        let c = if length_m > 0.0 { arc / length_m } else { 1.0 };
        samples.push(ReferenceSample {
            t: k as f64 * step_s,
            position: p,
            psi: h,
            c,
        });
    }
    ReferenceTrajectory {
        samples,
        length_m,
        duration_s,
        step_s,
        straight_corners,
    }
}
