//! IRIS region inflation in the plane (Deits and Tedrake, as used in the paper's section
//! "Static Obstacle-free Region"), with the seed kept inside by construction.
//!
//! One iteration alternates two steps, starting from a small circle at the seed:
//! 1. **Separating lines.** Map every obstacle into the frame of the current ellipse
//!    `E = {C u + d : |u| <= 1}` (`u = C^-1 (x - d)`), where distance to the ellipse becomes
//!    Euclidean distance to the unit disk. Obstacles are taken nearest first; one whose every
//!    vertex already lies beyond a chosen line is pruned. The seed is a point or a segment
//!    (a targeted seed keeps its whole connecting edge, so a door region spans the door).
//!    While the seed lies inside `E`, the line is IRIS's: tangent to the grown ellipse at
//!    the obstacle's exact closest point. Otherwise the line passes through the obstacle's
//!    exact closest point to `K = conv(P ∪ seed)`, `P` the regular 32-gon inscribed in `E`,
//!    perpendicular to the closest-pair segment; it keeps the whole seed (and all of `E` but
//!    slivers of at most 0.5 % of its radius) on the free side: restrictive inflation in the
//!    manner of FIRI, so the seed ends inside its region by construction, without stopping
//!    early. Every line is checked to keep the seed and to leave the obstacle on its far
//!    side; a line that fails (sets that touch numerically) is replaced by the line through
//!    the obstacle's closest point to the seed segment. No solver is needed.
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
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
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
        Self {
            shape: [[radius, 0.0], [0.0, radius]],
            center,
        }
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
        Some([
            [c[1][1] / det, -c[0][1] / det],
            [-c[1][0] / det, c[0][0] / det],
        ])
    }

    /// The point `C u + d`.
    pub fn map(&self, u: Point2) -> Point2 {
        let c = self.shape;
        [
            c[0][0] * u[0] + c[0][1] * u[1] + self.center[0],
            c[1][0] * u[0] + c[1][1] * u[1] + self.center[1],
        ]
    }

    /// Support value `max_{x in E} a . x = |C a| + a . d`.
    pub fn support(&self, a: Point2) -> f64 {
        let c = self.shape;
        let ca = [
            c[0][0] * a[0] + c[0][1] * a[1],
            c[1][0] * a[0] + c[1][1] * a[1],
        ];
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

/// Grows an obstacle-free convex polygon around the seed segment `seed` (both ends equal
/// for a point seed) inside `bounds` (`[xmin, ymin, xmax, ymax]`), away from `obstacles`
/// (counter-clockwise convex vertex lists). The region contains the whole seed segment.
///
/// The seed must be strictly inside the bounds and off every obstacle.
pub fn inflate(
    seed: [Point2; 2],
    obstacles: &[&[Point2]],
    bounds: [f64; 4],
    settings: &IrisSettings,
    workspace: &mut IrisWorkspace,
) -> Result<Inflation, RegionError> {
    let bound_planes = bound_planes(bounds);
    let middle = [
        (seed[0][0] + seed[1][0]) / 2.0,
        (seed[0][1] + seed[1][1]) / 2.0,
    ];
    let inside_bounds =
        |p: Point2| p[0] > bounds[0] && p[0] < bounds[2] && p[1] > bounds[1] && p[1] < bounds[3];
    if !(inside_bounds(seed[0]) && inside_bounds(seed[1]))
        || obstacles
            .iter()
            .any(|o| crate::geometry::convex_polygons_intersect(o, &seed))
    {
        return Err(RegionError::SeedNotFree { seed: middle });
    }
    let mut ellipse = Ellipse::circle(middle, settings.initial_radius_m);
    let mut iterations = 0;
    loop {
        iterations += 1;
        separating_lines(seed, &ellipse, obstacles, &bound_planes, workspace)?;
        let next = maximum_inscribed_ellipse(&workspace.half_planes, middle)?;
        let gain = (next.determinant() - ellipse.determinant()) / ellipse.determinant();
        ellipse = next;
        if gain < settings.relative_area_tolerance || iterations >= settings.max_iterations {
            break;
        }
    }
    let (half_planes, vertices) = polygon_of(&workspace.half_planes, bounds);
    Ok(Inflation {
        half_planes,
        vertices,
        ellipse,
        iterations,
    })
}

/// The obstacle-free polygon of one separating step around the disc of `radius` metres
/// about `centre` (IRIS's first step with that disc as its ellipse): for every obstacle,
/// nearest first and unless already cut off, the line through its closest point to
/// `centre`, perpendicular to the segment between the two. The polygon holds the whole
/// disc when `radius` is at most the distance from `centre` to every obstacle and side of
/// the bounds (every line is at least that far from `centre`). The corridor regions of
/// [`super::decompose`] fall back on it where a grown region would not hold their disc.
pub fn disc_polygon(
    centre: Point2,
    radius: f64,
    obstacles: &[&[Point2]],
    bounds: [f64; 4],
    workspace: &mut IrisWorkspace,
) -> Result<Inflation, RegionError> {
    let bound_planes = bound_planes(bounds);
    if !(radius.is_finite() && radius > 0.0) {
        return Err(RegionError::DegenerateEllipse { seed: centre });
    }
    let ellipse = Ellipse::circle(centre, radius);
    separating_lines(
        [centre, centre],
        &ellipse,
        obstacles,
        &bound_planes,
        workspace,
    )?;
    let (half_planes, vertices) = polygon_of(&workspace.half_planes, bounds);
    Ok(Inflation {
        half_planes,
        vertices,
        ellipse,
        iterations: 0,
    })
}

/// The four sides of the bounds `[xmin, ymin, xmax, ymax]` as outward half-planes.
fn bound_planes(bounds: [f64; 4]) -> [HalfPlane; 4] {
    [
        HalfPlane {
            normal: [-1.0, 0.0],
            offset: -bounds[0],
        },
        HalfPlane {
            normal: [0.0, -1.0],
            offset: -bounds[1],
        },
        HalfPlane {
            normal: [1.0, 0.0],
            offset: bounds[2],
        },
        HalfPlane {
            normal: [0.0, 1.0],
            offset: bounds[3],
        },
    ]
}

/// The polygon of `lines` (they include the bounds): its supporting half-planes and its
/// counter-clockwise vertices.
fn polygon_of(lines: &[HalfPlane], bounds: [f64; 4]) -> (Vec<HalfPlane>, Vec<Point2>) {
    let pad = 1.0 + (bounds[2] - bounds[0]).max(bounds[3] - bounds[1]);
    let big = [
        bounds[0] - pad,
        bounds[1] - pad,
        bounds[2] + pad,
        bounds[3] + pad,
    ];
    let vertices = vertices_of(lines, big);
    (supporting_half_planes(lines, &vertices), vertices)
}

/// Step 1: the lines separating every obstacle from the ellipse and the seed segment.
fn separating_lines(
    seed: [Point2; 2],
    ellipse: &Ellipse,
    obstacles: &[&[Point2]],
    bound_planes: &[HalfPlane; 4],
    ws: &mut IrisWorkspace,
) -> Result<(), RegionError> {
    let middle = [
        (seed[0][0] + seed[1][0]) / 2.0,
        (seed[0][1] + seed[1][1]) / 2.0,
    ];
    let inv = ellipse
        .inverse_shape()
        .ok_or(RegionError::DegenerateEllipse { seed: middle })?;
    let to_frame = |x: Point2| {
        let v = [x[0] - ellipse.center[0], x[1] - ellipse.center[1]];
        [
            inv[0][0] * v[0] + inv[0][1] * v[1],
            inv[1][0] * v[0] + inv[1][1] * v[1],
        ]
    };
    let seed_u = [to_frame(seed[0]), to_frame(seed[1])];
    let seed_in_ellipse = seed_u.iter().all(|u| u[0].hypot(u[1]) <= 1.0);
    let hull = if seed_in_ellipse {
        Vec::new()
    } else {
        inscribed_hull(seed_u)
    };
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
        if ws
            .half_planes
            .iter()
            .any(|h| obstacle.iter().all(|&v| h.violation(v) >= 0.0))
        {
            continue;
        }
        ws.transformed.clear();
        ws.transformed.extend(obstacle.iter().map(|&v| to_frame(v)));
        let (on_obstacle, normal_u) = if seed_in_ellipse {
            let x = closest_to_origin(&ws.transformed);
            (
                x,
                if x[0].hypot(x[1]) > 1e-15 {
                    x
                } else {
                    [1.0, 0.0]
                },
            )
        } else {
            let (o, k, d) = crate::geometry::closest_points(&ws.transformed, &hull);
            if d > 1e-12 && !crate::geometry::convex_polygons_intersect(&ws.transformed, &hull) {
                (o, [o[0] - k[0], o[1] - k[1]])
            } else {
                (o, [0.0, 0.0]) // rejected below: falls back to the seed-segment line
            }
        };
        // Line n . u <= n . o in the ellipse frame, mapped to the world frame.
        let a = [
            inv[0][0] * normal_u[0] + inv[1][0] * normal_u[1],
            inv[0][1] * normal_u[0] + inv[1][1] * normal_u[1],
        ];
        let beta = normal_u[0] * on_obstacle[0] + normal_u[1] * on_obstacle[1];
        let offset = beta + a[0] * ellipse.center[0] + a[1] * ellipse.center[1];
        let line = HalfPlane::new(a, offset).filter(|h| {
            h.violation(seed[0]) <= 0.0
                && h.violation(seed[1]) <= 0.0
                && obstacle.iter().all(|&v| h.violation(v) >= -1e-9)
        });
        let h = match line {
            Some(h) => h,
            // Numerically touching sets: fall back to the line separating the obstacle from
            // the seed segment alone (it may trim the ellipse; the next ellipse respects it).
            None => {
                let (o, k, _) = crate::geometry::closest_points(obstacle, &seed);
                let n = [o[0] - k[0], o[1] - k[1]];
                HalfPlane::new(n, n[0] * o[0] + n[1] * o[1])
                    .ok_or(RegionError::SeedNotFree { seed: middle })?
            }
        };
        ws.half_planes.push(h);
    }
    Ok(())
}

/// Number of sides of the polygon inscribed in the unit disk in restrictive steps.
const HULL_SIDES: usize = 32;

/// In the ellipse frame: the convex hull (counter-clockwise) of the regular polygon
/// inscribed in the unit disk and the seed segment's ends.
fn inscribed_hull(seed_u: [Point2; 2]) -> Vec<Point2> {
    let r = 1.0;
    let mut pts: Vec<Point2> = (0..HULL_SIDES)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / HULL_SIDES as f64;
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    pts.extend(seed_u);
    convex_hull(pts)
}

/// Andrew's monotone chain; counter-clockwise, collinear points dropped.
fn convex_hull(mut pts: Vec<Point2>) -> Vec<Point2> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let turn = |o: Point2, a: Point2, b: Point2| {
        crate::geometry::cross([a[0] - o[0], a[1] - o[1]], [b[0] - o[0], b[1] - o[1]])
    };
    let mut hull: Vec<Point2> = Vec::with_capacity(pts.len() + 1);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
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
        let on = vertices
            .iter()
            .filter(|&&v| h.violation(v).abs() <= 1e-9)
            .count();
        let duplicate = kept.iter().any(|k| {
            (k.normal[0] - h.normal[0]).abs() < 1e-12
                && (k.normal[1] - h.normal[1]).abs() < 1e-12
                && (k.offset - h.offset).abs() < 1e-12
        });
        if on >= 2 && !duplicate {
            kept.push(*h);
        }
    }
    kept
}

/// Step 2: the maximum-area ellipse inscribed in `{x : a_i . x <= b_i}` (a Clarabel SOCP,
/// solved in coordinates centred at `origin` for conditioning).
pub fn maximum_inscribed_ellipse(
    planes: &[HalfPlane],
    origin: Point2,
) -> Result<Ellipse, RegionError> {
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
        .tol_gap_abs(1e-6)
        .tol_gap_rel(1e-6)
        .tol_feas(1e-6)
        .equilibrate_enable(false)
        .build()
        .map_err(|e| RegionError::Solver {
            origin,
            status: format!("settings: {e:?}"),
        })?;
    let mut solver =
        DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| RegionError::Solver {
            origin,
            status: format!("{e:?}"),
        })?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(RegionError::Solver {
            origin,
            status: format!("{status:?}"),
        });
    }
    let x = &solver.solution.x;
    let e = Ellipse {
        shape: [[x[0], x[1]], [x[1], x[2]]],
        center: [x[3] + origin[0], x[4] + origin[1]],
    };
    if !(e.determinant() > 0.0) {
        return Err(RegionError::DegenerateEllipse { seed: origin });
    }
    Ok(e)
}
