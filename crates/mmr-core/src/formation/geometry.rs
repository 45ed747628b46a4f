//! Small planar geometry helpers (polygons as `[f64; 2]` lists, no allocation-heavy
//! machinery). Crate-private except for [`rot`].

use std::f64::consts::{PI, TAU};

use super::config::GraspConfig;
use super::error::FormationError;

/// Rotates `v` by angle `a` (rad).
pub fn rot(a: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = a.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

pub(crate) fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    let mut a = 0.0;
    for i in 0..n {
        let (u, v) = (p[i], p[(i + 1) % n]);
        a += u[0] * v[1] - v[0] * u[1];
    }
    0.5 * a
}

/// Copy of `p` in counter-clockwise order.
pub(crate) fn ccw(p: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut v = p.to_vec();
    if signed_area(&v) < 0.0 {
        v.reverse();
    }
    v
}

pub(crate) fn max_norm(p: &[[f64; 2]]) -> f64 {
    p.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max)
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Checks that `p` is a finite, strictly convex, simple polygon of positive area that
/// contains the origin strictly inside (`what` names the origin in errors).
pub(crate) fn validate_polygon(
    field: &str,
    p: &[[f64; 2]],
    what: &'static str,
) -> Result<(), FormationError> {
    for (k, v) in p.iter().enumerate() {
        for (j, c) in v.iter().enumerate() {
            if !c.is_finite() {
                return Err(FormationError::NonFinite {
                    field: format!("{field}[{k}][{j}]"),
                    value: *c,
                });
            }
        }
    }
    if p.len() < 3 {
        return Err(FormationError::TooFewVertices {
            field: field.into(),
            count: p.len(),
        });
    }
    let area = signed_area(p);
    let scale = max_norm(p).max(1e-300);
    if area.abs() <= 1e-9 * scale * scale || area.abs() < 1e-12 {
        return Err(FormationError::Degenerate {
            field: field.into(),
            area,
        });
    }
    let q = ccw(p);
    let n = q.len();
    // Every turn strictly left and the total turning exactly one revolution (simple).
    let mut turning = 0.0;
    for i in 0..n {
        let (a, b, c) = (q[i], q[(i + 1) % n], q[(i + 2) % n]);
        let e1 = [b[0] - a[0], b[1] - a[1]];
        let e2 = [c[0] - b[0], c[1] - b[1]];
        let l1 = e1[0].hypot(e1[1]);
        let l2 = e2[0].hypot(e2[1]);
        if l1 <= 1e-12 * scale || l2 <= 1e-12 * scale {
            return Err(FormationError::Degenerate {
                field: field.into(),
                area,
            });
        }
        let cr = cross(a, b, c) / (l1 * l2);
        if cr <= 1e-9 {
            return Err(FormationError::NonConvex {
                field: field.into(),
                vertex: (i + 1) % n,
            });
        }
        turning += (e1[0] * e2[1] - e1[1] * e2[0]).atan2(e1[0] * e2[0] + e1[1] * e2[1]);
    }
    if (turning - TAU).abs() > 1e-6 {
        return Err(FormationError::NonConvex {
            field: field.into(),
            vertex: 0,
        });
    }
    for i in 0..n {
        if cross(q[i], q[(i + 1) % n], [0.0, 0.0]) <= 1e-12 * scale * scale {
            return Err(FormationError::OriginOutside {
                field: field.into(),
                what,
            });
        }
    }
    Ok(())
}

/// Euclidean distance from `x` to the convex CCW polygon `p` (0 inside).
pub(crate) fn point_polygon_distance(x: [f64; 2], p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    let mut inside = true;
    let mut best = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        if cross(a, b, x) < 0.0 {
            inside = false;
        }
        let ab = [b[0] - a[0], b[1] - a[1]];
        let ax = [x[0] - a[0], x[1] - a[1]];
        let l2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if l2 > 0.0 {
            ((ax[0] * ab[0] + ax[1] * ab[1]) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = (ax[0] - t * ab[0]).hypot(ax[1] - t * ab[1]);
        best = best.min(d);
    }
    if inside {
        0.0
    } else {
        best
    }
}

/// Directions (rad, in `(-pi, pi]`) of the grasp points seen from the CoM, and the CCW
/// angular gaps `g_i` from grasp `i` to grasp `i+1 (mod n)`. Errors unless the grasps are
/// strictly CCW ordered (gaps sum to one revolution) with every gap in `(0, pi]`. For a
/// single robot the only gap is `2 pi` (no cones are built).
pub(crate) fn grasp_gaps(grasps: &[GraspConfig]) -> Result<(Vec<f64>, Vec<f64>), FormationError> {
    let n = grasps.len();
    let dirs: Vec<f64> = grasps
        .iter()
        .map(|g| g.point[1].atan2(g.point[0]))
        .collect();
    if n == 1 {
        return Ok((dirs, vec![TAU]));
    }
    let mut gaps = Vec::with_capacity(n);
    for i in 0..n {
        let g = (dirs[(i + 1) % n] - dirs[i]).rem_euclid(TAU);
        if g <= 1e-9 {
            return Err(FormationError::GraspOrder {
                robot: (i + 1) % n,
                reason: format!("grasp direction coincides with grasp {i}'s"),
            });
        }
        if g > PI + 1e-9 {
            return Err(FormationError::GraspOrder {
                robot: i,
                reason: format!(
                    "angular gap {g} rad to the next grasp exceeds pi, a cone would not be convex"
                ),
            });
        }
        gaps.push(g);
    }
    let total: f64 = gaps.iter().sum();
    if (total - TAU).abs() > 1e-6 {
        return Err(FormationError::GraspOrder {
            robot: 0,
            reason: format!("grasps are not ordered counter-clockwise (gaps sum to {total} rad)"),
        });
    }
    Ok((dirs, gaps))
}
