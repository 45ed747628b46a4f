//! The extent of a team's formation over its admissible joints: the nominal (straight-arm)
//! joints, the disc about the object centre that holds a formation, the narrowest width
//! any formation of the team can take. The free-space decomposition (the disc route) and
//! the global planner both use them.

use crate::formation::FormationModel;
use crate::geometry::Point2;

/// The straight-arm joints `[q1, q2, q3]` per robot that the regulariser pulls towards:
/// `q1 = 0` and `q3 = 0` (clamped into the admissible box), `q2` mid reach.
pub fn nominal_joints(model: &FormationModel) -> Vec<[f64; 3]> {
    model
        .admissible_boxes()
        .iter()
        .map(|b| {
            [
                b.q1.lower.max(0.0f64.min(b.q1.upper)),
                0.5 * (b.q2.lower + b.q2.upper),
                b.q3.lower.max(0.0f64.min(b.q3.upper)),
            ]
        })
        .collect()
}

/// Radius of the smallest disc about the object centre that holds every circle (object,
/// bases, arms) of the formation `x`, plus `clearance` (m).
pub fn disc_radius(
    model: &FormationModel,
    x: &[f64],
    clearance: f64,
) -> Result<f64, crate::formation::FormationError> {
    let o = model.object_circle(x)?;
    let mut r = o.radius;
    for i in 0..model.n_robots() {
        for c in [model.base_circle(x, i)?, model.arm_circle(x, i)?] {
            r = r.max((c.centre[0] - o.centre[0]).hypot(c.centre[1] - o.centre[1]) + c.radius);
        }
    }
    Ok(r + clearance)
}

/// Base offsets `r_i + q2 [cos(gamma_i - q3), sin(gamma_i - q3)]` over a `q2 x q3` grid of
/// each robot's admissible box, and the grid spacing (m).
pub(crate) fn reach_grid(
    model: &FormationModel,
    q2_points: usize,
    q3_points: usize,
) -> (Vec<Vec<Point2>>, f64) {
    let mut spacing: f64 = 0.0;
    let grids = model
        .config()
        .object
        .grasps
        .iter()
        .zip(model.admissible_boxes())
        .map(|(g, b)| {
            let mut pts = Vec::with_capacity(q2_points * q3_points);
            for a in 0..q2_points {
                let q2 = b.q2.lower + (b.q2.upper - b.q2.lower) * a as f64 / (q2_points - 1) as f64;
                for c in 0..q3_points {
                    let q3 =
                        b.q3.lower + (b.q3.upper - b.q3.lower) * c as f64 / (q3_points - 1) as f64;
                    let ang = g.angle - q3;
                    pts.push([g.point[0] + q2 * ang.cos(), g.point[1] + q2 * ang.sin()]);
                }
            }
            let step = ((b.q2.upper - b.q2.lower) / (q2_points - 1) as f64)
                .max(b.q2.upper * (b.q3.upper - b.q3.lower) / (q3_points - 1) as f64);
            spacing = spacing.max(step);
            pts
        })
        .collect();
    (grids, spacing)
}

/// A lower bound on the width of the formation's circles (inflated by `d_safe`) in its
/// narrowest direction over every admissible configuration (m): an intersection narrower
/// than this holds no formation, so its optimization is skipped.
///
/// For a direction `u` (in the object frame) every robot's base can at best bring its
/// circle to `min_q u . c_i(q)` from the centre, so the formation spans at least
/// `max_i min_q u . c_i - min_i max_q u . c_i + 2 (r_base + d_safe)` and at least the
/// object circle; `q` runs over a grid of the admissible `(q2, q3)` box, `u` over 720
/// directions, and the grid's spacing is subtracted so the bound stays a bound.
pub fn minimum_formation_width(model: &FormationModel, d_safe: f64) -> f64 {
    const DIRECTIONS: usize = 720;
    let (offsets, spacing) = reach_grid(model, 9, 17);
    let r_base = model.r_base() + d_safe;
    let r_obj = model.r_obj() + d_safe;
    let mut best = f64::INFINITY;
    for k in 0..DIRECTIONS {
        let t = std::f64::consts::PI * k as f64 / DIRECTIONS as f64;
        let u = [t.cos(), t.sin()];
        let mut hi = r_obj;
        let mut lo = -r_obj;
        for pts in &offsets {
            let (mn, mx) = pts
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(mn, mx), p| {
                    let d = u[0] * p[0] + u[1] * p[1];
                    (mn.min(d), mx.max(d))
                });
            hi = hi.max(mn + r_base);
            lo = lo.min(mx - r_base);
        }
        best = best.min(hi - lo);
    }
    (best - 2.0 * spacing).max(2.0 * r_obj)
}
