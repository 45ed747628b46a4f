//! IRIS region inflation in the plane (Deits and Tedrake, as used in the paper's section
//! "Static Obstacle-free Region"), with the seed kept inside by construction.
//!
//! One iteration alternates two steps, starting from a small circle at the seed:
//! 1. **Separating lines.** Map every obstacle into the frame of the current ellipse
//!    `E = {C u + d : |u| <= 1}` (`u = C^-1 (x - d)`), where distance to the ellipse becomes
//!    Euclidean distance to the unit disk. Obstacles are taken nearest first; one whose every
//!    vertex already lies beyond a chosen line is pruned. For the others we take the exact
//!    closest point of the obstacle to the set `K = conv(E ∪ {seed})` and the line through
//!    it perpendicular to the closest-pair segment. While the seed is inside `E`, `K = E`
//!    and this is IRIS's tangent line; otherwise the line also keeps the seed on the free
//!    side (restrictive inflation in the manner of FIRI), so the seed ends inside its region
//!    without stopping early. No solver is needed in 2-D.
//! 2. **Maximum-area inscribed ellipse** of the polygon, a Clarabel SOCP: maximise
//!    `t <= sqrt(det C)` subject to `|C a_i| <= b_i - a_i . d` for every unit row `a_i`.
//!    For a symmetric 2x2 `C`, `det C >= t^2` with `trace C >= 0` is exactly the 4-D
//!    second-order cone `((c11+c22)/2, c12, t, (c11-c22)/2)`.
//!
//! It stops when the ellipse's area grows by less than
//! [`IrisSettings::relative_area_tolerance`] or after [`IrisSettings::max_iterations`].

use crate::geometry::{vertices_of, HalfPlane, Point2};
use crate::scenario::IrisSettings;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use serde::{Deserialize, Serialize};

use super::RegionError;

/// An ellipse `{C u + d : |u| <= 1}` with symmetric positive definite `C` (metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ellipse {
    /// Shape matrix `C`, row major, symmetric.
    pub shape: [[f64; 2]; 2],
    /// Centre `d`.
    pub center: Point2,
}

impl Ellipse {
    /// A circle of `radius` metres around `center`.
    pub fn circle(center: Point2, radius: f64) -> Self {
        Self { shape: [[radius, 0.0], [0.0, radius]], center }
    }

    /// `det C`.
    pub fn determinant(&self) -> f64 {
        self.shape[0][0] * self.shape[1][1] - self.shape[0][1] * self.shape[1][0]
    }

    /// Area in square metres (`pi det C`).
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.determinant()
    }

    /// `C^-1`, or `None` when `C` is singular.
    pub fn inverse_shape(&self) -> Option<[[f64; 2]; 2]> {
        let det = self.determinant();
        if !(det.is_finite() && det > 0.0) {
            return None;
        }
        let c = self.shape;
        Some([[c[1][1] / det, -c[0][1] / det], [-c[1][0] / det, c[0][0] / det]])
    }

    /// The point `C u + d`.
    pub fn map(&self, u: Point2) -> Point2 {
        let c = self.shape;
        [c[0][0] * u[0] + c[0][1] * u[1] + self.center[0], c[1][0] * u[0] + c[1][1] * u[1] + self.center[1]]
    }

    /// Support value `max_{x in E} a . x = |C a| + a . d`.
    pub fn support(&self, a: Point2) -> f64 {
        let c = self.shape;
        let ca = [c[0][0] * a[0] + c[0][1] * a[1], c[1][0] * a[0] + c[1][1] * a[1]];
        ca[0].hypot(ca[1]) + a[0] * self.center[0] + a[1] * self.center[1]
    }
}

/// The outcome of inflating one seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Inflation {
    /// Half-planes of the region (unit normals), redundant ones removed.
    pub half_planes: Vec<HalfPlane>,
    /// Counter-clockwise vertices.
    pub vertices: Vec<Point2>,
    /// The maximum-area inscribed ellipse of the final polygon.
    pub ellipse: Ellipse,
    /// Iterations done.
    pub iterations: usize,
}

/// Reusable scratch space for [`inflate`], so repeated inflations do not reallocate.
#[derive(Debug, Default)]
pub struct IrisWorkspace {
    order: Vec<(f64, usize)>,
    transformed: Vec<Point2>,
    half_planes: Vec<HalfPlane>,
}

/// Grows an obstacle-free convex polygon around `seed` inside `bounds`
/// (`[xmin, ymin, xmax, ymax]`), away from `obstacles` (counter-clockwise convex vertex lists).
///
/// The seed must be strictly inside the bounds and outside every obstacle.
pub fn inflate(
    seed: Point2,
    obstacles: &[&[Point2]],
    bounds: [f64; 4],
    settings: &IrisSettings,
    workspace: &mut IrisWorkspace,
) -> Result<Inflation, RegionError> {
    let bound_planes = [
        HalfPlane { normal: [-1.0, 0.0], offset: -bounds[0] },
        HalfPlane { normal: [0.0, -1.0], offset: -bounds[1] },
        HalfPlane { normal: [1.0, 0.0], offset: bounds[2] },
        HalfPlane { normal: [0.0, 1.0], offset: bounds[3] },
    ];
    let mut ellipse = Ellipse::circle(seed, settings.initial_radius_m);
    let mut iterations = 0;
    loop {
        iterations += 1;
        separating_lines(seed, &ellipse, obstacles, &bound_planes, workspace)?;
        let next = maximum_inscribed_ellipse(&workspace.half_planes, seed)?;
        let gain = (next.determinant() - ellipse.determinant()) / ellipse.determinant();
        ellipse = next;
        if gain < settings.relative_area_tolerance || iterations >= settings.max_iterations {
            break;
        }
    }
    let pad = 1.0 + (bounds[2] - bounds[0]).max(bounds[3] - bounds[1]);
    let big = [bounds[0] - pad, bounds[1] - pad, bounds[2] + pad, bounds[3] + pad];
    let vertices = vertices_of(&workspace.half_planes, big);
    let half_planes = supporting_half_planes(&workspace.half_planes, &vertices);
    Ok(Inflation { half_planes, vertices, ellipse, iterations })
}

/// Step 1: the lines separating every obstacle from `conv(ellipse ∪ {seed})`.
fn separating_lines(
    seed: Point2,
    ellipse: &Ellipse,
    obstacles: &[&[Point2]],
    bound_planes: &[HalfPlane; 4],
    ws: &mut IrisWorkspace,
) -> Result<(), RegionError> {
    let inv = ellipse.inverse_shape().ok_or(RegionError::DegenerateEllipse { seed })?;
    let to_frame = |x: Point2| {
        let v = [x[0] - ellipse.center[0], x[1] - ellipse.center[1]];
        [inv[0][0] * v[0] + inv[0][1] * v[1], inv[1][0] * v[0] + inv[1][1] * v[1]]
    };
    let seed_u = to_frame(seed);
    ws.half_planes.clear();
    ws.half_planes.extend_from_slice(bound_planes);
    ws.order.clear();
    for (k, obstacle) in obstacles.iter().enumerate() {
        ws.transformed.clear();
        ws.transformed.extend(obstacle.iter().map(|&v| to_frame(v)));
        let x = closest_to_origin(&ws.transformed);
        ws.order.push((x[0].hypot(x[1]), k));
    }
    ws.order.sort_by(|a, b| a.0.total_cmp(&b.0));
    for idx in 0..ws.order.len() {
        let k = ws.order[idx].1;
        let obstacle = obstacles[k];
        if ws.half_planes.iter().any(|h| obstacle.iter().all(|&v| h.violation(v) >= 0.0)) {
            continue;
        }
        ws.transformed.clear();
        ws.transformed.extend(obstacle.iter().map(|&v| to_frame(v)));
        let (on_obstacle, normal_u) = separating_point(&ws.transformed, seed_u);
        // Line n . u <= n . o in the ellipse frame, mapped to the world frame.
        let a = [inv[0][0] * normal_u[0] + inv[1][0] * normal_u[1], inv[0][1] * normal_u[0] + inv[1][1] * normal_u[1]];
        let beta = normal_u[0] * on_obstacle[0] + normal_u[1] * on_obstacle[1];
        let offset = beta + a[0] * ellipse.center[0] + a[1] * ellipse.center[1];
        let mut h = HalfPlane::new(a, offset).ok_or(RegionError::DegenerateEllipse { seed })?;
        if h.violation(seed) > 0.0 {
            // Numerically touching sets: fall back to the line separating the obstacle from
            // the seed alone (it may trim the ellipse; the next ellipse respects it).
            let o = closest_to_point(obstacle, seed);
            let n = [o[0] - seed[0], o[1] - seed[1]];
            h = HalfPlane::new(n, n[0] * o[0] + n[1] * o[1]).ok_or(RegionError::SeedNotFree { seed })?;
        }
        ws.half_planes.push(h);
    }
    Ok(())
}

/// In the ellipse frame: the point of the obstacle `poly` nearest to `K = conv(unit disk ∪ {s})`
/// and the direction from `K` to it (the separating line's normal).
fn separating_point(poly: &[Point2], s: Point2) -> (Point2, Point2) {
    let x = closest_to_origin(poly);
    let rx = x[0].hypot(x[1]);
    let disk_distance = rx - 1.0;
    let rs = s[0].hypot(s[1]);
    if rs > 1.0 + 1e-12 {
        // K = disk ∪ triangle(s, t1, t2), with t1, t2 the tangent points seen from s.
        let c = 1.0 / rs;
        let h = (1.0 - c * c).max(0.0).sqrt();
        let e = [s[0] / rs, s[1] / rs];
        let t1 = [c * e[0] - h * e[1], c * e[1] + h * e[0]];
        let t2 = [c * e[0] + h * e[1], c * e[1] - h * e[0]];
        let tri = if crate::geometry::cross([t1[0] - s[0], t1[1] - s[1]], [t2[0] - s[0], t2[1] - s[1]]) > 0.0 {
            [s, t1, t2]
        } else {
            [s, t2, t1]
        };
        let (o, k, d) = crate::geometry::closest_points(poly, &tri);
        if d < disk_distance && d > 1e-12 {
            return (o, [o[0] - k[0], o[1] - k[1]]);
        }
    }
    if rx > 1e-15 {
        (x, x)
    } else {
        (x, [1.0, 0.0])
    }
}

/// Closest point of a convex polygon to `p` (world frame).
fn closest_to_point(poly: &[Point2], p: Point2) -> Point2 {
    let shifted: Vec<Point2> = poly.iter().map(|v| [v[0] - p[0], v[1] - p[1]]).collect();
    let q = closest_to_origin(&shifted);
    [q[0] + p[0], q[1] + p[1]]
}

/// Exact closest point of a convex polygon to the origin (the origin itself if inside).
fn closest_to_origin(poly: &[Point2]) -> Point2 {
    let n = poly.len();
    let mut inside = true;
    let mut best = poly[0];
    let mut best_d2 = f64::INFINITY;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        if crate::geometry::cross([b[0] - a[0], b[1] - a[1]], [-a[0], -a[1]]) < 0.0 {
            inside = false;
        }
        let q = crate::geometry::polygon::closest_point_on_segment([0.0, 0.0], a, b);
        let d2 = q[0] * q[0] + q[1] * q[1];
        if d2 < best_d2 {
            best_d2 = d2;
            best = q;
        }
    }
    if inside {
        [0.0, 0.0]
    } else {
        best
    }
}

/// Keeps only the half-planes that carry an edge of the polygon.
fn supporting_half_planes(planes: &[HalfPlane], vertices: &[Point2]) -> Vec<HalfPlane> {
    let mut kept: Vec<HalfPlane> = Vec::new();
    for h in planes {
        let on = vertices.iter().filter(|&&v| h.violation(v).abs() <= 1e-9).count();
        let duplicate = kept.iter().any(|k| {
            (k.normal[0] - h.normal[0]).abs() < 1e-12 && (k.normal[1] - h.normal[1]).abs() < 1e-12 && (k.offset - h.offset).abs() < 1e-12
        });
        if on >= 2 && !duplicate {
            kept.push(*h);
        }
    }
    kept
}

/// Step 2: the maximum-area ellipse inscribed in `{x : a_i . x <= b_i}` (a Clarabel SOCP,
/// solved in coordinates centred at `origin` for conditioning).
pub fn maximum_inscribed_ellipse(planes: &[HalfPlane], origin: Point2) -> Result<Ellipse, RegionError> {
    let m = planes.len();
    let rows = 3 * m + 4;
    let n = 6; // c11, c12, c22, d1, d2, t
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(6 * m + 8);
    let mut nzval = Vec::with_capacity(6 * m + 8);
    let det_row = 3 * m;
    // column c11
    colptr.push(0);
    for (i, h) in planes.iter().enumerate() {
        rowval.push(3 * i + 1);
        nzval.push(-h.normal[0]);
    }
    rowval.extend([det_row, det_row + 3]);
    nzval.extend([-0.5, -0.5]);
    // column c12
    colptr.push(rowval.len());
    for (i, h) in planes.iter().enumerate() {
        rowval.extend([3 * i + 1, 3 * i + 2]);
        nzval.extend([-h.normal[1], -h.normal[0]]);
    }
    rowval.push(det_row + 1);
    nzval.push(-1.0);
    // column c22
    colptr.push(rowval.len());
    for (i, h) in planes.iter().enumerate() {
        rowval.push(3 * i + 2);
        nzval.push(-h.normal[1]);
    }
    rowval.extend([det_row, det_row + 3]);
    nzval.extend([-0.5, 0.5]);
    // columns d1, d2
    for k in 0..2 {
        colptr.push(rowval.len());
        for (i, h) in planes.iter().enumerate() {
            rowval.push(3 * i);
            nzval.push(h.normal[k]);
        }
    }
    // column t
    colptr.push(rowval.len());
    rowval.push(det_row + 2);
    nzval.push(-1.0);
    colptr.push(rowval.len());
    let a = CscMatrix::new(rows, n, colptr, rowval, nzval);
    let p = CscMatrix::zeros((n, n));
    let q = [0.0, 0.0, 0.0, 0.0, 0.0, -1.0];
    let mut b = vec![0.0; rows];
    for (i, h) in planes.iter().enumerate() {
        b[3 * i] = h.offset - (h.normal[0] * origin[0] + h.normal[1] * origin[1]);
    }
    let mut cones: Vec<SupportedConeT<f64>> = vec![SupportedConeT::SecondOrderConeT(3); m];
    cones.push(SupportedConeT::SecondOrderConeT(4));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .max_iter(100)
        .build()
        .map_err(|e| RegionError::Solver { origin, status: format!("settings: {e:?}") })?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| RegionError::Solver { origin, status: format!("{e:?}") })?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(RegionError::Solver { origin, status: format!("{status:?}") });
    }
    let x = &solver.solution.x;
    let e = Ellipse { shape: [[x[0], x[1]], [x[1], x[2]]], center: [x[3] + origin[0], x[4] + origin[1]] };
    if !(e.determinant() > 0.0) {
        return Err(RegionError::DegenerateEllipse { seed: origin });
    }
    Ok(e)
}
