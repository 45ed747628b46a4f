//! Obstacle-free convex regions in position-time space `(x, y, tau)`, `tau = s t` with a
//! speed scale `s` (m/s), grown around a seed by IRIS (Deits and Tedrake) in three
//! dimensions, as Alonso-Mora et al. (2017) use it for a formation among moving
//! obstacles.
//!
//! * **Obstacles** are convex point sets in `(x, y, tau)` over the horizon `[0, T]`: a
//!   static polygon extruded in time (its vertices at `tau = 0` and `tau = s T`); a moving
//!   circle as the volume it sweeps at constant velocity (a circumscribed regular polygon
//!   at its position now and at `p + v T`; the hull of the two is the swept slanted prism).
//! * **Separating planes**: in the frame of the current ellipsoid `E = {C u + d : |u| <= 1}`
//!   each obstacle's closest point to the centre is a small Clarabel QP over the convex
//!   combinations of its vertices; obstacles are taken nearest first, the plane is the one
//!   tangent to the grown ellipsoid at that point, and an obstacle whose every vertex lies
//!   beyond a chosen plane is pruned.
//! * **Ellipsoid**: the largest axis-aligned ellipsoid (`C` diagonal) in the polytope, a
//!   Clarabel problem with one second-order cone per plane and one exponential cone per
//!   axis (maximise `sum log c_i`). The axis-aligned shape keeps the problem free of
//!   semidefinite cones.
//!
//! The bounds of the world and `0 <= tau <= s T` close the region.

use crate::geometry::{vertices_of, HalfPlane, Point2};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// A point `(x, y, tau)` (m).
pub type Point3 = [f64; 3];

/// The half-space `normal . z <= offset` with a unit `normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Halfspace3 {
    /// Unit outward normal.
    pub normal: Point3,
    /// Offset (m).
    pub offset: f64,
}

impl Halfspace3 {
    /// From any non-zero finite normal (normalised); `None` otherwise.
    pub fn new(normal: Point3, offset: f64) -> Option<Self> {
        let len = dot(normal, normal).sqrt();
        if !(len.is_finite() && len > 0.0 && offset.is_finite()) {
            return None;
        }
        Some(Self {
            normal: [normal[0] / len, normal[1] / len, normal[2] / len],
            offset: offset / len,
        })
    }

    /// How far `z` lies inside (negative: outside), m.
    pub fn slack(&self, z: Point3) -> f64 {
        self.offset - dot(self.normal, z)
    }
}

/// A convex polytope `{z : a_j . z <= b_j}` in position-time space.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Region {
    /// Its half-spaces.
    pub halfspaces: Vec<Halfspace3>,
}

impl Region {
    /// The smallest slack of the disc of `radius` about `centre` at `tau` (m): the disc
    /// lies in the region where it is `>= 0`.
    pub fn disc_slack(&self, centre: [f64; 2], radius: f64, tau: f64) -> f64 {
        self.halfspaces
            .iter()
            .map(|h| h.slack([centre[0], centre[1], tau]) - h.normal[0].hypot(h.normal[1]) * radius)
            .fold(f64::INFINITY, f64::min)
    }

    /// The region's cross-section at time coordinate `s` (m: `v_op` times the time after
    /// the horizon's start), clipped to `bounds` `[xmin, ymin, xmax, ymax]`: the free area
    /// around the formation at that instant, counter-clockwise (empty where the section
    /// is). Half-spaces of time alone (`0 <= s <= v_op Th`) do not cut it.
    pub fn section(&self, s: f64, bounds: [f64; 4]) -> Vec<Point2> {
        let planes: Vec<HalfPlane> = self
            .halfspaces
            .iter()
            .filter_map(|h| HalfPlane::new([h.normal[0], h.normal[1]], h.offset - h.normal[2] * s))
            .collect();
        vertices_of(&planes, bounds)
    }

    /// Whether `z` lies in the region within `tolerance` (m).
    pub fn contains(&self, z: Point3, tolerance: f64) -> bool {
        self.halfspaces.iter().all(|h| h.slack(z) >= -tolerance)
    }
}

/// An axis-aligned ellipsoid `{d + diag(c) u : |u| <= 1}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Semi-axes `c` (m).
    pub axes: Point3,
    /// Centre `d`.
    pub centre: Point3,
}

impl Ellipsoid {
    /// `c1 c2 c3` (the volume over `4 pi / 3`).
    pub fn volume_factor(&self) -> f64 {
        self.axes[0] * self.axes[1] * self.axes[2]
    }
}

/// Why a region could not be computed (solver trouble, not an obstacle in the way).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegionError3 {
    /// Clarabel did not solve a subproblem.
    #[error("position-time region: {what}: {status}")]
    Solver {
        /// Which subproblem.
        what: &'static str,
        /// The solver's status.
        status: String,
    },
}

/// What [`inflate`] gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Inflation3 {
    /// The region.
    pub region: Region,
    /// Its largest axis-aligned inscribed ellipsoid.
    pub ellipsoid: Ellipsoid,
    /// Iterations done.
    pub iterations: usize,
    /// An obstacle contained the ellipsoid's centre: no plane separates it, the region
    /// is not obstacle-free there.
    pub seed_in_obstacle: bool,
}

/// Grows a region from the ball of `seed_radius` about `seed`, inside `bounds` (the
/// planes of the world and the time interval), away from `obstacles` (convex vertex
/// sets), for at most `max_iterations` or until the ellipsoid's volume grows by less
/// than `relative_tolerance`.
pub fn inflate(
    seed: Point3,
    seed_radius: f64,
    bounds: &[Halfspace3],
    obstacles: &[Vec<Point3>],
    max_iterations: usize,
    relative_tolerance: f64,
) -> Result<Inflation3, RegionError3> {
    let mut e = Ellipsoid {
        axes: [seed_radius; 3],
        centre: seed,
    };
    let mut region = Region::default();
    let mut iterations = 0;
    let mut seed_in_obstacle = false;
    while iterations < max_iterations {
        iterations += 1;
        let (planes, inside) = separating_planes(&e, obstacles)?;
        seed_in_obstacle = inside;
        region = Region {
            halfspaces: bounds.iter().copied().chain(planes).collect(),
        };
        // a later ellipsoid the solver cannot settle ends the growth: the region of the
        // last planes stands (only the first must succeed)
        let next = match maximum_inscribed_ellipsoid(&region.halfspaces, e.centre) {
            Ok(next) => next,
            Err(_) if iterations > 1 => break,
            Err(err) => return Err(err),
        };
        let grown = next.volume_factor() / e.volume_factor().max(f64::MIN_POSITIVE);
        e = next;
        if inside || grown < 1.0 + relative_tolerance {
            break;
        }
    }
    Ok(Inflation3 {
        region,
        ellipsoid: e,
        iterations,
        seed_in_obstacle,
    })
}

fn dot(a: Point3, b: Point3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// IRIS's separating planes of the ellipsoid `e` from `obstacles`, and whether an
/// obstacle contains its centre.
fn separating_planes(
    e: &Ellipsoid,
    obstacles: &[Vec<Point3>],
) -> Result<(Vec<Halfspace3>, bool), RegionError3> {
    let to_u = |z: Point3| -> Point3 {
        [
            (z[0] - e.centre[0]) / e.axes[0],
            (z[1] - e.centre[1]) / e.axes[1],
            (z[2] - e.centre[2]) / e.axes[2],
        ]
    };
    let mut closest: Vec<(f64, usize, Point3)> = Vec::with_capacity(obstacles.len());
    for (j, o) in obstacles.iter().enumerate() {
        let u: Vec<Point3> = o.iter().map(|&z| to_u(z)).collect();
        let y = closest_to_origin(&u)?;
        closest.push((dot(y, y).sqrt(), j, y));
    }
    closest.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut planes: Vec<Halfspace3> = Vec::new();
    let mut inside = false;
    for (distance, j, y) in closest {
        let pruned = planes
            .iter()
            .any(|h| obstacles[j].iter().all(|&z| h.slack(z) <= 1e-12));
        if pruned {
            continue;
        }
        if distance < 1e-9 {
            inside = true;
            continue;
        }
        // the plane n . u <= |y| in the ellipsoid's frame, u = C^-1 (z - d)
        let n = [y[0] / distance, y[1] / distance, y[2] / distance];
        let a = [n[0] / e.axes[0], n[1] / e.axes[1], n[2] / e.axes[2]];
        if let Some(h) = Halfspace3::new(a, distance + dot(a, e.centre)) {
            planes.push(h);
        }
    }
    Ok((planes, inside))
}

/// Clarabel's settings for the small problems here.
fn settings() -> Result<clarabel::solver::DefaultSettings<f64>, RegionError3> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .max_iter(100)
        .tol_gap_abs(1e-8)
        .tol_gap_rel(1e-8)
        .tol_feas(1e-8)
        .build()
        .map_err(|e| RegionError3::Solver {
            what: "settings",
            status: format!("{e:?}"),
        })
}

/// A compressed-column matrix of `rows x cols` from `(row, col, value)` triplets
/// (duplicates summed).
pub(crate) fn csc(rows: usize, cols: usize, mut t: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    t.sort_by_key(|e| (e.1, e.0));
    let mut colptr = vec![0; cols + 1];
    let mut rowval: Vec<usize> = Vec::with_capacity(t.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(t.len());
    let mut last: Option<(usize, usize)> = None;
    for (r, c, v) in t {
        if last == Some((r, c)) {
            if let Some(x) = nzval.last_mut() {
                *x += v;
            }
            continue;
        }
        rowval.push(r);
        nzval.push(v);
        colptr[c + 1] += 1;
        last = Some((r, c));
    }
    for c in 0..cols {
        colptr[c + 1] += colptr[c];
    }
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}

/// Runs Clarabel; the primal solution, or why not.
pub(crate) fn solve(
    what: &'static str,
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Result<Option<Vec<f64>>, RegionError3> {
    let mut solver =
        DefaultSolver::new(p, q, a, b, cones, settings()?).map_err(|e| RegionError3::Solver {
            what,
            status: format!("{e:?}"),
        })?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Some(solver.solution.x.clone())),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Ok(None),
        status => Err(RegionError3::Solver {
            what,
            status: format!("{status:?}"),
        }),
    }
}

/// The point of `conv(points)` closest to the origin: `min |y|^2`, `y = V lambda`,
/// `lambda >= 0`, `sum lambda = 1`.
fn closest_to_origin(points: &[Point3]) -> Result<Point3, RegionError3> {
    let m = points.len();
    if m == 0 {
        return Ok([f64::INFINITY; 3]);
    }
    // variables y (3), lambda (m)
    let n = 3 + m;
    let p = csc(n, n, (0..3).map(|k| (k, k, 2.0)).collect());
    let q = vec![0.0; n];
    let mut t = Vec::with_capacity(4 * m + 3 + m);
    // y - V lambda = 0 (3 rows), sum lambda = 1 (1 row): zero cone
    for k in 0..3 {
        t.push((k, k, 1.0));
    }
    for (i, v) in points.iter().enumerate() {
        for k in 0..3 {
            t.push((k, 3 + i, -v[k]));
        }
        t.push((3, 3 + i, 1.0));
        // -lambda + s = 0, s >= 0
        t.push((4 + i, 3 + i, -1.0));
    }
    let a = csc(4 + m, n, t);
    let mut b = vec![0.0; 4 + m];
    b[3] = 1.0;
    let cones = [
        SupportedConeT::ZeroConeT(4),
        SupportedConeT::NonnegativeConeT(m),
    ];
    match solve("closest point", &p, &q, &a, &b, &cones)? {
        Some(x) => Ok([x[0], x[1], x[2]]),
        None => Err(RegionError3::Solver {
            what: "closest point",
            status: "infeasible".into(),
        }),
    }
}

/// The largest axis-aligned ellipsoid in `{z : a_j . z <= b_j}` (solved about `origin`).
pub fn maximum_inscribed_ellipsoid(
    planes: &[Halfspace3],
    origin: Point3,
) -> Result<Ellipsoid, RegionError3> {
    let m = planes.len();
    // variables c (3), d (3), s (3); maximise sum s, exp(s_k) <= c_k
    let n = 9;
    let mut t = Vec::new();
    let mut b = vec![0.0; 4 * m + 9];
    for (j, h) in planes.iter().enumerate() {
        // (b_j - a_j . d, a_j1 c1, a_j2 c2, a_j3 c3) in SOC(4)
        for k in 0..3 {
            t.push((4 * j, 3 + k, h.normal[k]));
            t.push((4 * j + 1 + k, k, -h.normal[k]));
        }
        b[4 * j] = h.offset - dot(h.normal, origin);
    }
    for k in 0..3 {
        // (s_k, 1, c_k) in K_exp
        let r = 4 * m + 3 * k;
        t.push((r, 6 + k, -1.0));
        b[r + 1] = 1.0;
        t.push((r + 2, k, -1.0));
    }
    let a = csc(4 * m + 9, n, t);
    let p = csc(n, n, Vec::new());
    let mut q = vec![0.0; n];
    q[6..9].fill(-1.0);
    let mut cones: Vec<SupportedConeT<f64>> = vec![SupportedConeT::SecondOrderConeT(4); m];
    cones.extend((0..3).map(|_| SupportedConeT::ExponentialConeT()));
    match solve("inscribed ellipsoid", &p, &q, &a, &b, &cones)? {
        Some(x) if x[0] > 0.0 && x[1] > 0.0 && x[2] > 0.0 => Ok(Ellipsoid {
            axes: [x[0], x[1], x[2]],
            centre: [x[3] + origin[0], x[4] + origin[1], x[5] + origin[2]],
        }),
        _ => Err(RegionError3::Solver {
            what: "inscribed ellipsoid",
            status: "empty or degenerate region".into(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(lo: f64, hi: f64) -> Vec<Halfspace3> {
        let mut v = Vec::new();
        for k in 0..3 {
            let mut n = [0.0; 3];
            n[k] = 1.0;
            v.extend(Halfspace3::new(n, hi));
            n[k] = -1.0;
            v.extend(Halfspace3::new(n, -lo));
        }
        v
    }

    #[test]
    fn the_ellipsoid_of_a_cube_is_its_inscribed_ball() {
        let e = maximum_inscribed_ellipsoid(&cube(0.0, 2.0), [0.5, 0.5, 0.5]).unwrap();
        for k in 0..3 {
            assert!((e.axes[k] - 1.0).abs() < 1e-5, "{e:?}");
            assert!((e.centre[k] - 1.0).abs() < 1e-5, "{e:?}");
        }
    }

    #[test]
    fn a_box_obstacle_is_cut_off_and_the_seed_kept() {
        let obstacle: Vec<Point3> = [[3.0, 0.0], [4.0, 0.0], [4.0, 10.0], [3.0, 10.0]]
            .iter()
            .flat_map(|p| [[p[0], p[1], 0.0], [p[0], p[1], 10.0]])
            .collect();
        let r = inflate(
            [1.0, 5.0, 5.0],
            0.1,
            &cube(0.0, 10.0),
            std::slice::from_ref(&obstacle),
            10,
            0.01,
        )
        .unwrap();
        assert!(!r.seed_in_obstacle);
        assert!(r.region.contains([1.0, 5.0, 5.0], 1e-9));
        // one plane leaves every vertex of the obstacle outside (or on it)
        assert!(r
            .region
            .halfspaces
            .iter()
            .any(|h| obstacle.iter().all(|z| h.slack(*z) <= 1e-6)));
        // the obstacle's near face bounds the region
        assert!(!r.region.contains([3.1, 5.0, 5.0], 0.0));
        assert!(r.region.contains([2.9, 5.0, 5.0], 1e-6));
    }
}
