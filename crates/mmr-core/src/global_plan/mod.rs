//! The offline global planner (section "Offline Path Planning"): a feasible formation at
//! every pairwise intersection of free polygons (formation pose optimization, Eqn. go), a
//! graph whose edges join nodes that share a polygon, and the shortest path from the start
//! formation to the goal formation.
//!
//! **Why an edge is safe.** Two node formations inside one convex polygon `P`: moving the
//! object pose and the arm joints linearly between them keeps the joints inside the
//! admissible box (a box is convex) and the object circle inside `P` (its centre moves on
//! a segment between two points of the shrunk polygon). The bases, however, follow from
//! the grasp kinematics and move along curves, so their circles are not inside `P` by
//! convexity alone: every edge is sampled ([`EDGE_SAMPLE_SPACING_M`]) with the
//! grasp-consistent interpolation, and an edge whose samples leave `P` is dropped.

pub mod formation_pose;

pub use crate::formation::extent::minimum_formation_width;
use crate::formation::extent::reach_grid;
use crate::formation::{FormationError, FormationModel};
use crate::geometry::{clip_by_half_plane, HalfPlane, Point2};
use crate::optim::{HessianMode, QpSettings, SqpError, SqpSettings, SqpSolver, SqpStatus};
pub use crate::regions::intersection_vertices;
use crate::regions::route::DiscRoute;
use crate::regions::{FreeRegion, FreeRegions, SeedKind};
use crate::scenario::Scenario;
use crate::spatial::{aabb_of, BoxIndex};
use formation_pose::FormationPoseProblem;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;
use thiserror::Error;

/// Most formations an edge check evaluates before it gives up on proving the edge inside
/// its region (and rejects it).
pub const EDGE_MAX_SAMPLES: usize = 512;

/// Object headings tried at every intersection, spread over one symmetry sector.
pub const HEADINGS_PER_INTERSECTION: usize = 4;

/// Two formations of one intersection count as distinct when their headings differ by
/// more than this (rad).
pub const DISTINCT_HEADING_RAD: f64 = 0.05;

/// Tolerance of the node and edge checks: a circle may cross a face by at most this (m).
pub const CLEARANCE_TOLERANCE_M: f64 = 1e-7;

/// Why the global planner failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The team could not be modelled.
    #[error("team: {0}")]
    Formation(#[from] FormationError),
    /// The regions belong to another scenario ([`ScenarioError::Mismatch`](crate::scenario::ScenarioError::Mismatch)).
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The SQP rejected the problem data (a bug or bad input, not non-convergence).
    #[error("formation pose optimization: {0}")]
    Solver(#[from] SqpError),
    /// No formation fits around the start or goal pose.
    #[error("no feasible formation at the {which} pose [{:.3}, {:.3}, {:.3}]: {reason}", pose[0], pose[1], pose[2])]
    EndpointInfeasible {
        /// `start` or `goal`.
        which: &'static str,
        /// The object pose.
        pose: [f64; 3],
        /// Why (per region tried).
        reason: String,
    },
    /// The graph has no path from the start to the goal.
    #[error("no path from start to goal: {reason}")]
    NoPath {
        /// Which narrow gap no formation fits through, or what else disconnects the graph.
        reason: String,
        /// Every intersection that was dropped, with its reason.
        dropped: Vec<DroppedIntersection>,
        /// Proof that no formation passes, where there is one: every route is narrower
        /// than the formation's smallest width. `None`: the planner found no path within
        /// its model, but one may exist.
        certificate: Option<NoPathCertificate>,
    },
}

/// Why no formation of the team can pass from the start to the goal: every continuous
/// route between the two object centres comes within `gap_half_width_upper_m` of an
/// obstacle or the bounds (the widest route's bound,
/// [`DiscRoute::bottleneck_upper_m`](crate::regions::route::DiscRoute::bottleneck_upper_m)),
/// so no set wider than twice that passes, and the formation is at least
/// `formation_width_m` wide in every direction at every admissible configuration
/// ([`minimum_formation_width`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NoPathCertificate {
    /// Upper bound on the half width of the widest route (m).
    pub gap_half_width_upper_m: f64,
    /// Where the widest route is narrowest (m).
    pub at: Point2,
    /// Lower bound on the formation's width in its narrowest direction, `d_safe` included
    /// (m).
    pub formation_width_m: f64,
}

/// A node of the graph: a feasible formation.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct PlanNode {
    /// Object pose `[x, y, psi]` (m, m, rad).
    pub object: [f64; 3],
    /// Per robot `[x, y, phi, q1, q2, q3]`.
    pub robots: Vec<[f64; 6]>,
    /// The polygons whose intersection it was optimised in (one for start and goal).
    pub regions: Vec<usize>,
    /// Every region that contains the whole formation (circles with `d_safe`).
    pub member_of: Vec<usize>,
    /// SQP iterations of its formation pose optimization.
    pub sqp_iterations: usize,
}

impl PlanNode {
    /// The flat configuration `X = [p, psi, q_1 .. q_n]`.
    pub fn configuration(&self) -> Vec<f64> {
        let mut x = self.object.to_vec();
        for r in &self.robots {
            x.extend_from_slice(r);
        }
        x
    }
}

/// An intersection of two regions that yielded no node, and why.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct DroppedIntersection {
    /// The two regions.
    pub regions: [usize; 2],
    /// Why no formation was kept there.
    pub reason: String,
}

/// Wall time of each stage (seconds).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct PlanTimings {
    /// Formation pose optimizations (the endpoints and every intersection the search
    /// reached).
    pub formations_s: f64,
    /// Everything else: the intersections, edge checks and the search.
    pub graph_s: f64,
}

/// The global plan: nodes, the shortest path through them, and why others were dropped.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct GlobalPlan {
    /// Node 0 is the start formation, node 1 the goal formation, then the intersections.
    pub nodes: Vec<PlanNode>,
    /// Node indices from start to goal.
    pub path: Vec<usize>,
    /// For each path edge `path[k] -> path[k+1]`, the region it runs in.
    pub path_regions: Vec<usize>,
    /// Length of the object centre's piecewise-linear path (m).
    pub path_length_m: f64,
    /// Intersections without a node.
    pub dropped: Vec<DroppedIntersection>,
    /// Number of region pairs that intersect.
    pub intersections: usize,
    /// How many of them the search optimised formations at (the others it never needed:
    /// they passed the cheap checks but lie off the search's way).
    pub evaluated_intersections: usize,
    /// Edge checks done (one per node pair and shared region the search tried).
    pub edges_checked: usize,
    /// Formation pose optimizations the SQP ran at the evaluated intersections and the
    /// endpoints (the other headings took the rigid formation's optimum in closed form, or
    /// were ruled out by the relaxation without a solve): what the formations stage's time
    /// is mostly made of.
    pub sqp_solves: usize,
    /// Radius of the object's circumscribing circle `r_obj` (m), for the reference's
    /// clearance check.
    pub object_radius_m: f64,
    /// Stage timings.
    pub timings: PlanTimings,
    /// The [`Scenario::world_key`](crate::scenario::Scenario::world_key) of the scenario
    /// (and regions) planned in: the online planner refuses this plan with another one.
    #[serde(skip)]
    pub scenario_key: u64,
}

/// One start of a formation pose optimization: the heading the regulariser pulls towards
/// (and the start's heading), whether it is held, and the arms' start joints.
struct Attempt {
    psi: f64,
    heading: Option<f64>,
    arms: Vec<[f64; 3]>,
}

/// Formations found in one polygon (configuration, SQP iterations), or why none.
type OptimiseOutcome = Result<Result<Vec<(Vec<f64>, usize)>, String>, PlanError>;

struct Planner<'a> {
    scenario: &'a Scenario,
    regions: &'a [FreeRegion],
    model: FormationModel,
    settings: SqpSettings,
    /// Per robot, base offsets from the object centre (object frame) over a grid of its
    /// admissible `(q2, q3)` box.
    reach: Vec<Vec<Point2>>,
    /// Largest distance between neighbouring grid offsets (m).
    reach_spacing: f64,
    /// The regions' bounding boxes.
    index: BoxIndex,
    /// SQP runs so far ([`GlobalPlan::sqp_solves`]; the optimizations run on rayon's pool).
    sqp_solves: std::sync::atomic::AtomicUsize,
}

impl Planner<'_> {
    /// Optimises formations inside the polygon `faces`, one per object heading of a grid of
    /// [`HEADINGS_PER_INTERSECTION`] headings over one symmetry sector of the team
    /// (`2 pi / n`, from the start heading), the heading held fixed, keeping every one that
    /// converges. Nodes of neighbouring intersections then share headings, and an edge
    /// between two of them translates the formation without rotating it, which is what
    /// fits through a narrow region. Where none of the grid headings gives a formation,
    /// the heading is freed (started at the grid heading that came nearest to feasible), so
    /// an intersection that holds the formation only at a heading between the grid's still
    /// gets its node; a start or goal pose whose nominal arms give none is tried with the
    /// arms started folded in and stretched out. Every attempt with the heading held and
    /// the arms nominal first tries the rigid formation ([`Self::rigid_optimum`]): where it
    /// fits, its optimum is found in closed form and the SQP is not run. `Err` carries the
    /// reasons when none converged.
    fn optimise(
        &self,
        faces: Vec<HalfPlane>,
        centre: Point2,
        fixed: Option<[f64; 3]>,
        rigid_first: bool,
    ) -> OptimiseOutcome {
        let s = self.scenario.task.start;
        let n = self.model.n_robots();
        let sector = std::f64::consts::TAU / n.max(1) as f64;
        let nominal = formation_pose::nominal_joints(&self.model);
        // first the heading grid (intersections) or the given pose (start, goal), arms
        // nominal; only where none of those converges, further candidates: the heading
        // free, started at the grid heading that came nearest to feasible (intersections),
        // or the arms started folded in and stretched out (start, goal)
        let first: Vec<Attempt> = match fixed {
            Some(pose) => vec![Attempt {
                psi: pose[2],
                heading: None,
                arms: nominal.clone(),
            }],
            None => (0..HEADINGS_PER_INTERSECTION)
                .map(|k| s[2] + sector * k as f64 / HEADINGS_PER_INTERSECTION as f64)
                .map(|psi| Attempt {
                    psi,
                    heading: Some(psi),
                    arms: nominal.clone(),
                })
                .collect(),
        };
        let mut found: Vec<(Vec<f64>, usize)> = Vec::new();
        let mut reasons = Vec::new();
        let mut solver: Option<SqpSolver> = None;
        let mut nearest: Option<(f64, f64)> = None;
        for attempt in &first {
            if fixed.is_none() && !self.heading_may_fit(&faces, attempt.psi) {
                reasons.push(format!("heading {:.3} rad: the formation cannot fit at this heading (relaxation empty)", attempt.psi));
                continue;
            }
            let violation = self.attempt(
                &faces,
                centre,
                fixed,
                rigid_first,
                attempt,
                &mut solver,
                &mut found,
                &mut reasons,
            )?;
            if nearest.is_none_or(|(v, _)| violation < v) {
                nearest = Some((violation, attempt.psi));
            }
        }
        if found.is_empty() {
            let more: Vec<Attempt> = match fixed {
                Some(pose) => self
                    .model
                    .admissible_boxes()
                    .iter()
                    .zip(&nominal)
                    .map(|(b, q)| {
                        let reach = |f: f64| b.q2.lower + f * (b.q2.upper - b.q2.lower);
                        [[q[0], reach(0.1), q[2]], [q[0], reach(0.9), q[2]]]
                    })
                    .fold(vec![Vec::new(), Vec::new()], |mut acc, pair| {
                        acc[0].push(pair[0]);
                        acc[1].push(pair[1]);
                        acc
                    })
                    .into_iter()
                    .map(|arms| Attempt {
                        psi: pose[2],
                        heading: None,
                        arms,
                    })
                    .collect(),
                None => nearest
                    .map(|(_, psi)| Attempt {
                        psi,
                        heading: None,
                        arms: nominal.clone(),
                    })
                    .into_iter()
                    .collect(),
            };
            for attempt in &more {
                self.attempt(
                    &faces,
                    centre,
                    fixed,
                    rigid_first,
                    attempt,
                    &mut solver,
                    &mut found,
                    &mut reasons,
                )?;
                if !found.is_empty() {
                    break;
                }
            }
        }
        Ok(if found.is_empty() {
            Err(reasons.join("; "))
        } else {
            Ok(found)
        })
    }

    /// One formation pose optimization of [`Self::optimise`]: keeps the formation in
    /// `found` when it converges (or stops feasible), else notes why in `reasons`; returns
    /// the final constraint violation (m).
    #[allow(clippy::too_many_arguments)]
    fn attempt(
        &self,
        faces: &[HalfPlane],
        centre: Point2,
        fixed: Option<[f64; 3]>,
        rigid_first: bool,
        attempt: &Attempt,
        solver: &mut Option<SqpSolver>,
        found: &mut Vec<(Vec<f64>, usize)>,
        reasons: &mut Vec<String>,
    ) -> Result<f64, PlanError> {
        let s = self.scenario.task.start;
        let g = self.scenario.task.goal;
        let l = self.model.layout();
        let psi = attempt.psi;
        if rigid_first && (attempt.heading.is_some() || fixed.is_some()) {
            if let Some(x) = self.rigid_optimum(faces, fixed, psi, &attempt.arms)? {
                if !found
                    .iter()
                    .any(|(y, _)| (y[l.psi()] - psi).abs() < DISTINCT_HEADING_RAD)
                {
                    found.push((x, 0));
                }
                return Ok(0.0);
            }
        }
        let problem = FormationPoseProblem::new(
            &self.model,
            faces.to_vec(),
            [s[0], s[1]],
            [g[0], g[1]],
            psi,
            self.scenario.planner.d_safe_m,
            fixed,
            attempt.heading,
        );
        let pose = fixed.unwrap_or([centre[0], centre[1], psi]);
        let x0 = self.model.formation_from_object_pose(pose, &attempt.arms)?;
        // One solver (and Clarabel workspace) per polygon: the headings change only
        // bounds and data, not the pattern.
        let solver = match solver {
            Some(s) => s,
            None => solver.insert(SqpSolver::new(&problem, self.settings.clone())?),
        };
        let result = solver.solve(&problem, &x0)?;
        self.sqp_solves
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // A formation is a valid node once it is feasible; optimality only shortens the
        // path. So an iterate that stopped short of the KKT tolerances (iteration cap, no
        // merit decrease) with every constraint and joint limit met is kept too.
        let feasible_stop = matches!(
            result.status,
            SqpStatus::MaxIterations | SqpStatus::LineSearchFailed | SqpStatus::StepTooSmall
        ) && result.residuals.feasibility <= self.settings.tol_feasibility
            && self.model.check_joint_limits(&result.x, 1e-9).is_ok();
        let what = match attempt.heading {
            Some(_) => format!("heading {psi:.3} rad"),
            None if fixed.is_none() => format!("heading free from {psi:.3} rad"),
            None => format!(
                "arms from q2 = {:.3} m",
                attempt.arms.first().map_or(0.0, |q| q[1])
            ),
        };
        if result.status == SqpStatus::Converged || feasible_stop {
            if !found
                .iter()
                .any(|(x, _)| (x[l.psi()] - result.x[l.psi()]).abs() < DISTINCT_HEADING_RAD)
            {
                found.push((result.x, result.sqp_iterations));
            }
        } else {
            reasons.push(format!(
                "{what}: {:?} after {} iterations (violation {:.2e} m)",
                result.status, result.sqp_iterations, result.residuals.feasibility
            ));
        }
        Ok(result.residuals.feasibility)
    }

    /// The optimum of the formation pose optimization with the heading held at `psi` and
    /// the arms held at `arms` when these are the nominal joints (the regulariser's
    /// minimum), found without the SQP: the formation is then rigid, the object centres at
    /// which all its circles keep `d_safe` inside `faces` form a convex polygon (every face
    /// moved in by the circle that reaches furthest across it), and the cost is
    /// `2 |p - m|^2` plus a constant (`m` the midpoint of the start and goal centres), so
    /// the optimum is the point of that polygon nearest to `m`. With `fixed` the object
    /// pose is held, and the optimum is the rigid formation there where it fits. `None`
    /// where the arms are not nominal or the rigid formation fits nowhere (then the SQP,
    /// free to bend the arms, decides); every formation returned is checked against the
    /// faces like the SQP's.
    fn rigid_optimum(
        &self,
        faces: &[HalfPlane],
        fixed: Option<[f64; 3]>,
        psi: f64,
        arms: &[[f64; 3]],
    ) -> Result<Option<Vec<f64>>, PlanError> {
        if arms != formation_pose::nominal_joints(&self.model).as_slice() {
            return Ok(None);
        }
        let l = self.model.layout();
        let n = self.model.n_robots();
        let d = self.scenario.planner.d_safe_m;
        let p = match fixed {
            Some(pose) => [pose[0], pose[1]],
            None => {
                // the bodies' offsets from the object centre at this heading
                let x0 = self
                    .model
                    .formation_from_object_pose([0.0, 0.0, psi], arms)?;
                let bodies: Vec<(Point2, f64)> = std::iter::once(([0.0, 0.0], self.model.r_obj()))
                    .chain((0..n).map(|i| ([x0[l.x(i)], x0[l.y(i)]], self.model.r_base())))
                    .collect();
                let shrunk: Vec<HalfPlane> = faces
                    .iter()
                    .map(|f| HalfPlane {
                        normal: f.normal,
                        offset: bodies
                            .iter()
                            .map(|(o, r)| {
                                f.offset - r - d - (f.normal[0] * o[0] + f.normal[1] * o[1])
                            })
                            .fold(f64::INFINITY, f64::min),
                    })
                    .collect();
                let (s, g) = (self.scenario.task.start, self.scenario.task.goal);
                let m = [0.5 * (s[0] + g[0]), 0.5 * (s[1] + g[1])];
                if shrunk.iter().all(|h| h.violation(m) <= 0.0) {
                    m
                } else {
                    let b = self.scenario.world.bounds;
                    let pad = 1.0
                        + (b[2] - b[0]).max(b[3] - b[1])
                        + (m[0] - b[0]).abs().max((m[1] - b[1]).abs());
                    let poly = crate::geometry::vertices_of(
                        &shrunk,
                        [b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad],
                    );
                    // a shrunk region too thin to be a polygon holds no formation
                    match crate::geometry::ConvexPolygon::new(&poly) {
                        Ok(shape) => shape.closest_boundary_point(m),
                        Err(_) => return Ok(None),
                    }
                }
            }
        };
        let x = self
            .model
            .formation_from_object_pose([p[0], p[1], psi], arms)?;
        let circles = std::iter::once(([x[l.px()], x[l.py()]], self.model.r_obj()))
            .chain((0..n).map(|i| ([x[l.x(i)], x[l.y(i)]], self.model.r_base())));
        let mut fits = self.model.check_joint_limits(&x, 1e-9).is_ok();
        for (c, r) in circles {
            fits &= faces
                .iter()
                .all(|f| -f.violation(c) - r - d >= -CLEARANCE_TOLERANCE_M);
        }
        Ok(fits.then_some(x))
    }

    /// A necessary condition for a formation of heading `psi` to fit in `faces`: with each
    /// robot's reachable base offsets (a grid of its admissible `(q2, q3)` box, less the
    /// grid spacing) chosen separately for every face, the object centres allowed by all
    /// faces must form a non-empty polygon. When it is empty no formation of that heading
    /// fits, and the SQP (which would take long to prove it) is skipped.
    fn heading_may_fit(&self, faces: &[HalfPlane], psi: f64) -> bool {
        let d = self.scenario.planner.d_safe_m;
        let (sn, cs) = psi.sin_cos();
        let shrink: Vec<HalfPlane> = faces
            .iter()
            .map(|f| {
                // In the object frame the face normal is R(psi)^T a.
                let a = [
                    cs * f.normal[0] + sn * f.normal[1],
                    -sn * f.normal[0] + cs * f.normal[1],
                ];
                let mut offset = f.offset - (self.model.r_obj() + d);
                for pts in &self.reach {
                    let least = pts
                        .iter()
                        .map(|o| a[0] * o[0] + a[1] * o[1])
                        .fold(f64::INFINITY, f64::min)
                        - self.reach_spacing;
                    offset = offset.min(f.offset - (self.model.r_base() + d) - least);
                }
                HalfPlane {
                    normal: f.normal,
                    offset,
                }
            })
            .collect();
        let b = self.scenario.world.bounds;
        let pad = 1.0 + (b[2] - b[0]).max(b[3] - b[1]);
        crate::geometry::vertices_of(&shrink, [b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad])
            .len()
            >= 3
    }

    /// Regions that contain every circle of the formation `x` with `d_safe`, in increasing
    /// order (only the regions whose box overlaps the circles' box are tested: see
    /// [`crate::spatial`]).
    fn member_of(&self, x: &[f64]) -> Vec<usize> {
        let l = self.model.layout();
        let mut centres = vec![[x[l.px()], x[l.py()]]];
        centres.extend((0..self.model.n_robots()).map(|i| [x[l.x(i)], x[l.y(i)]]));
        let Some(b) = aabb_of(&centres) else {
            return Vec::new();
        };
        self.index
            .query(&b)
            .into_iter()
            .filter(|&k| self.inside(x, &self.regions[k]))
            .collect()
    }

    fn inside(&self, x: &[f64], region: &FreeRegion) -> bool {
        let l = self.model.layout();
        let d = self.scenario.planner.d_safe_m;
        let mut ok = region.clearance([x[l.px()], x[l.py()]])
            >= self.model.r_obj() + d - CLEARANCE_TOLERANCE_M;
        for i in 0..self.model.n_robots() {
            ok &= region.clearance([x[l.x(i)], x[l.y(i)]])
                >= self.model.r_base() + d - CLEARANCE_TOLERANCE_M;
        }
        ok
    }

    /// Clearance slacks of the formation of the edge `a -> b` at `t` in `[0, 1]`: for every
    /// circle (object first, then the bases) and face of `faces`, `b_f - a_f . c - r - d`
    /// (m; `>= -CLEARANCE_TOLERANCE_M` is inside).
    fn edge_slacks(
        &self,
        a: &[f64],
        b: &[f64],
        t: f64,
        faces: &[HalfPlane],
        out: &mut Vec<f64>,
    ) -> Result<(), PlanError> {
        let l = self.model.layout();
        let n = self.model.n_robots();
        let d = self.scenario.planner.d_safe_m;
        let lerp = |c: usize| a[c] + t * (b[c] - a[c]);
        let arms: Vec<[f64; 3]> = (0..n)
            .map(|i| [lerp(l.q1(i)), lerp(l.q2(i)), lerp(l.q3(i))])
            .collect();
        let x = self
            .model
            .formation_from_object_pose([lerp(l.px()), lerp(l.py()), lerp(l.psi())], &arms)?;
        out.clear();
        let circles = std::iter::once(([x[l.px()], x[l.py()]], self.model.r_obj()))
            .chain((0..n).map(|i| ([x[l.x(i)], x[l.y(i)]], self.model.r_base())));
        for (c, r) in circles {
            out.extend(faces.iter().map(|f| -f.violation(c) - r - d));
        }
        Ok(())
    }

    /// Whether the grasp-consistent interpolation of the edge `a -> b` (object pose and arm
    /// joints linear in `t`) keeps every circle inside the region of `faces` with `d_safe`,
    /// proven, not sampled (see the module docs): each circle centre `c_i(t)` has a bounded second
    /// derivative `|c_i''| <= M_i` ([`Self::curvature_bounds`]), so on an interval
    /// `[t0, t1]` every face slack `g(t) = b - a . c_i(t) - r` is at least its chord less
    /// `M_i (t - t0) (t1 - t) / 2`. Intervals are halved (coarse to fine, so an exit is
    /// found after few samples) until that bound certifies every one, a sample is outside
    /// (`false`), or [`EDGE_MAX_SAMPLES`] samples did not settle it (`false`: the check
    /// never accepts an edge it has not proven). A pure translation has `M_i = 0`: its two
    /// end formations decide it, by convexity of the region.
    fn edge_stays_inside(
        &self,
        a: &[f64],
        b: &[f64],
        faces: &[HalfPlane],
    ) -> Result<bool, PlanError> {
        let m_faces = faces.len();
        let bounds = self.curvature_bounds(a, b);
        let mut samples = 2usize;
        let mut g0 = Vec::new();
        let mut g1 = Vec::new();
        self.edge_slacks(a, b, 0.0, faces, &mut g0)?;
        self.edge_slacks(a, b, 1.0, faces, &mut g1)?;
        if g0.iter().chain(&g1).any(|&g| g < -CLEARANCE_TOLERANCE_M) {
            return Ok(false);
        }
        let mut queue = std::collections::VecDeque::from([(0.0, g0, 1.0, g1)]);
        while let Some((t0, ga, t1, gb)) = queue.pop_front() {
            let tau = t1 - t0;
            let certified = ga.iter().zip(&gb).enumerate().all(|(k, (&u, &v))| {
                chord_lower_bound(u, v, 0.5 * bounds[k / m_faces] * tau * tau)
                    >= -CLEARANCE_TOLERANCE_M
            });
            if certified {
                continue;
            }
            if samples >= EDGE_MAX_SAMPLES {
                return Ok(false);
            }
            let tm = 0.5 * (t0 + t1);
            let mut gm = Vec::new();
            self.edge_slacks(a, b, tm, faces, &mut gm)?;
            samples += 1;
            if gm.iter().any(|&g| g < -CLEARANCE_TOLERANCE_M) {
                return Ok(false);
            }
            queue.push_back((t0, ga, tm, gm.clone()));
            queue.push_back((tm, gm, t1, gb));
        }
        Ok(true)
    }

    /// Upper bounds `M_i` on `|c_i''(t)|` (m per unit `t`, squared) along the edge
    /// `a -> b`, object circle first: its centre moves linearly (`M = 0`); base `i` sits at
    /// `p + R(psi) g_i + q2 u(psi + gamma_i - q3)` (`u` the unit vector at that angle), so
    /// with `omega = dpsi - dq3` its second derivative is at most
    /// `dpsi^2 |g_i| + 2 |dq2| |omega| + max(q2) omega^2`.
    fn curvature_bounds(&self, a: &[f64], b: &[f64]) -> Vec<f64> {
        let l = self.model.layout();
        let dpsi = b[l.psi()] - a[l.psi()];
        let mut out = vec![0.0];
        for (i, g) in self.model.config().object.grasps.iter().enumerate() {
            let dq2 = b[l.q2(i)] - a[l.q2(i)];
            let omega = dpsi - (b[l.q3(i)] - a[l.q3(i)]);
            let q2max = a[l.q2(i)].abs().max(b[l.q2(i)].abs());
            out.push(
                dpsi * dpsi * g.point[0].hypot(g.point[1])
                    + 2.0 * dq2.abs() * omega.abs()
                    + q2max * omega * omega,
            );
        }
        out
    }

    fn node(&self, x: Vec<f64>, regions: Vec<usize>, sqp_iterations: usize) -> PlanNode {
        let l = self.model.layout();
        let robots = (0..self.model.n_robots())
            .filter_map(|i| l.robot_states(&x, i))
            .collect();
        let member_of = self.member_of(&x);
        PlanNode {
            object: [x[l.px()], x[l.py()], x[l.psi()]],
            robots,
            regions,
            member_of,
            sqp_iterations,
        }
    }

    /// The nodes of the second pass along the formation's disc route: the formation at
    /// nominal arms and the start heading at the route point before every place where it
    /// leaves the current polygon for one that holds it at both points, and at the goal
    /// position (from where the goal node turns it in place). Where the route's regions
    /// hold the disc the route keeps about every point ([`crate::regions`]'s
    /// corridor step), each of these nodes fits both its polygons, and consecutive ones
    /// differ by a translation inside one convex polygon: an edge by convexity.
    fn route_nodes(&self, route: &DiscRoute) -> Result<Vec<PlanNode>, PlanError> {
        let psi = self.scenario.task.start[2];
        let arms = formation_pose::nominal_joints(&self.model);
        let formations: Vec<Vec<f64>> = route
            .points
            .iter()
            .map(|p| {
                self.model
                    .formation_from_object_pose([p[0], p[1], psi], &arms)
            })
            .collect::<Result<_, _>>()?;
        let holding = |x: &[f64]| -> Vec<usize> { self.member_of(x) };
        let mut out = Vec::new();
        let Some(first) = formations.first() else {
            return Ok(out);
        };
        let mut current = holding(first).first().copied();
        for k in 1..formations.len() {
            let here = holding(&formations[k]);
            if current.is_some_and(|c| here.contains(&c)) {
                continue;
            }
            let before = holding(&formations[k - 1]);
            let next = here
                .iter()
                .copied()
                .find(|j| before.contains(j))
                .or(here.first().copied());
            out.push(self.node(
                formations[k - 1].clone(),
                current.into_iter().chain(next).collect(),
                0,
            ));
            current = next;
        }
        if let Some(last) = formations.last() {
            out.push(self.node(last.clone(), current.into_iter().collect(), 0));
        }
        Ok(out)
    }

    fn endpoint(&self, which: &'static str, pose: [f64; 3]) -> Result<PlanNode, PlanError> {
        let mut reasons = Vec::new();
        let candidates: Vec<usize> = self
            .index
            .query(&[pose[0], pose[1], pose[0], pose[1]])
            .into_iter()
            .filter(|&k| {
                self.regions[k].clearance([pose[0], pose[1]])
                    >= self.model.r_obj() + self.scenario.planner.d_safe_m
            })
            .collect();
        if candidates.is_empty() {
            return Err(PlanError::EndpointInfeasible {
                which,
                pose,
                reason: "no free region holds the object circle there with d_safe".into(),
            });
        }
        for k in candidates {
            let faces: Vec<HalfPlane> = self.regions[k].half_planes().collect();
            match self.optimise(faces, [pose[0], pose[1]], Some(pose), true)? {
                Ok(mut found) => {
                    let (x, it) = found.swap_remove(0);
                    return Ok(self.node(x, vec![k], it));
                }
                Err(r) => reasons.push(format!("region {k}: {r}")),
            }
        }
        Err(PlanError::EndpointInfeasible {
            which,
            pose,
            reason: reasons.join(" | "),
        })
    }
}

/// Plans the global path of the scenario's formation through the free regions.
pub fn plan(scenario: &Scenario, free: &FreeRegions) -> Result<GlobalPlan, PlanError> {
    plan_with_start(scenario, free, None)
}

/// Plans anew from where the team is (the replanning of the online stage): the global
/// path from the formation `x` (the flat configuration `[p, psi, q_1 .. q_n]`) to the
/// scenario's goal through the same free regions. Node 0 is `x` itself where the whole
/// formation lies in some region (with `d_safe`), else the formation pose optimization at
/// its object pose (the arms re-optimised), as for a start pose. Errors as [`plan`]; a
/// configuration of the wrong length or with a non-finite value is
/// [`PlanError::Formation`].
pub fn plan_from(
    scenario: &Scenario,
    free: &FreeRegions,
    x: &[f64],
) -> Result<GlobalPlan, PlanError> {
    scenario.check_key("regions", free.scenario_key)?;
    let model = FormationModel::new(&scenario.team)?;
    // (the length, and a NaN anywhere through the grasp residual)
    model.check_grasp(x, f64::INFINITY)?;
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(PlanError::Formation(FormationError::NonFinite {
            field: format!("replanning state X[{index}]"),
            value: x[index],
        }));
    }
    let mut from = scenario.clone();
    from.task.start = [x[0], x[1], x[2]];
    plan_with_start(&from, free, Some(x))
}

fn plan_with_start(
    scenario: &Scenario,
    free: &FreeRegions,
    start: Option<&[f64]>,
) -> Result<GlobalPlan, PlanError> {
    plan_in_mode(scenario, free, start, SearchMode::Lazy)
}

/// [`plan`] with the graph searched in `mode`: [`SearchMode::Lazy`] is what [`plan`] does;
/// [`SearchMode::Exhaustive`] optimises every intersection and checks every edge first,
/// and finds a path of the same length (see [`SearchMode`]) at a cost that grows with the
/// map. For tests and benches.
pub fn plan_with_mode(
    scenario: &Scenario,
    free: &FreeRegions,
    mode: SearchMode,
) -> Result<GlobalPlan, PlanError> {
    plan_in_mode(scenario, free, None, mode)
}

fn plan_in_mode(
    scenario: &Scenario,
    free: &FreeRegions,
    start: Option<&[f64]>,
    mode: SearchMode,
) -> Result<GlobalPlan, PlanError> {
    scenario.check_key("regions", free.scenario_key)?;
    let started = Instant::now();
    let model = FormationModel::new(&scenario.team)?;
    // At most 12 iterations: feasible polygons converge in under 10 (Gauss-Newton, linear
    // cost residuals), and the cap bounds the time spent proving a polygon too small.
    // Gauss-Newton: the cost is a sum of squares of linear residuals, so its Hessian is
    // exact; the grasp constraints' curvature is left out, which keeps every QP convex
    // without a diagonal shift (with it, the exact Hessian is indefinite along the
    // rotation directions and the shifted steps crawl).
    let settings = SqpSettings {
        max_iterations: 12,
        tol_stationarity: 1e-7,
        tol_feasibility: 1e-9,
        tol_complementarity: 1e-7,
        hessian: HessianMode::GaussNewton {
            constraint_curvature: false,
        },
        // A modest penalty cap: a polygon too small for the formation is then proven
        // locally infeasible in a few elastic QPs instead of a long penalty escalation.
        penalty_max: 1e4,
        qp: QpSettings {
            iterative_refinement_enable: false,
            ..QpSettings::default()
        },
        ..SqpSettings::default()
    };
    let (reach, reach_spacing) = reach_grid(&model, 9, 17);
    let r = &free.regions;
    let index = BoxIndex::new(r.iter().map(|g| aabb_of(&g.vertices)).collect(), 0.0);
    let planner = Planner {
        scenario,
        regions: &free.regions,
        model,
        settings,
        reach,
        reach_spacing,
        index,
        sqp_solves: std::sync::atomic::AtomicUsize::new(0),
    };

    let min_formation_width = minimum_formation_width(&planner.model, scenario.planner.d_safe_m);
    let endpoints_started = Instant::now();
    let start_node = match start.map(|x| (x, planner.member_of(x))) {
        Some((x, member_of)) if !member_of.is_empty() => {
            planner.node(x.to_vec(), vec![member_of[0]], 0)
        }
        _ => planner.endpoint("start", scenario.task.start)?,
    };
    let goal_node = planner.endpoint("goal", scenario.task.goal)?;
    let endpoints_s = endpoints_started.elapsed().as_secs_f64();
    let mut dropped = Vec::new();
    let mut intersections = 0;
    let mut hubs: Vec<Hub> = Vec::new();
    // The corridor regions serve the second pass only (below): where the first finds a
    // path they would add intersections and edges for nothing. Pairs come from the
    // regions' boxes (the spatial index), not from all pairs.
    for i in (0..r.len()).filter(|&k| r[k].kind != SeedKind::Corridor) {
        let Some(bi) = planner.index.aabb(i) else {
            continue;
        };
        for j in planner
            .index
            .query(&bi)
            .into_iter()
            .filter(|&j| j > i && r[j].kind != SeedKind::Corridor)
        {
            let poly = intersection_vertices(&r[i], &r[j]);
            if poly.is_empty() {
                continue;
            }
            intersections += 1;
            // Only the faces that carry an edge of the intersection constrain a formation
            // inside it; the others are redundant rows of every QP.
            let faces: Vec<HalfPlane> = r[i]
                .half_planes()
                .chain(r[j].half_planes())
                .filter(|h| {
                    poly.iter()
                        .filter(|&&v| h.violation(v).abs() <= 1e-9)
                        .count()
                        >= 2
                })
                .collect();
            let needed = planner.model.r_obj() + scenario.planner.d_safe_m;
            let (_, inradius) = chebyshev_centre(&poly);
            if inradius < needed {
                dropped.push(DroppedIntersection {
                    regions: [i, j],
                    reason: format!("too small: its largest inscribed circle (radius {inradius:.3} m) cannot hold the object circle with d_safe ({needed:.3} m)"),
                });
                continue;
            }
            let width = minimum_width(&poly);
            if width < min_formation_width {
                dropped.push(DroppedIntersection {
                    regions: [i, j],
                    reason: format!("too narrow: {width:.3} m wide, the formation needs at least {min_formation_width:.3} m in every direction"),
                });
                continue;
            }
            let centre = {
                let k = poly.len() as f64;
                let (sx, sy) = poly
                    .iter()
                    .fold((0.0, 0.0), |(a, b), v| (a + v[0], b + v[1]));
                [sx / k, sy / k]
            };
            let shrunk: Vec<HalfPlane> = faces
                .iter()
                .map(|f| HalfPlane {
                    normal: f.normal,
                    offset: f.offset - needed,
                })
                .collect();
            let big = scenario.world.bounds;
            let pad = 1.0 + (big[2] - big[0]).max(big[3] - big[1]);
            let centres = crate::geometry::vertices_of(
                &shrunk,
                [big[0] - pad, big[1] - pad, big[2] + pad, big[3] + pad],
            );
            let centres = if centres.len() >= 3 {
                centres
            } else {
                poly.clone()
            };
            hubs.push(Hub {
                regions: [i, j],
                faces,
                centre,
                polygon: poly,
                centres,
            });
        }
    }
    // Per region, the hubs whose intersection overlaps it with positive area (the only
    // ones whose formations can belong to it; see `Graph`).
    let mut touching: Vec<Vec<usize>> = vec![Vec::new(); r.len()];
    for (h, hub) in hubs.iter().enumerate() {
        let poly = &hub.polygon;
        let Some(b) = aabb_of(poly) else { continue };
        for k in planner.index.query(&b) {
            if hubs[h].regions.contains(&k) || !clip_to_region(poly, &r[k]).is_empty() {
                touching[k].push(h);
            }
        }
    }
    let mut graph = Graph::new(&planner, hubs, touching, dropped);
    graph.add(start_node);
    graph.add(goal_node);
    let mut search = graph.search(mode, 0, 1)?;
    // Where the rigid nodes leave the start and goal apart, the free-arm nodes of the same
    // hubs join them (a search that reaches new hubs may give new rigid ones: until none),
    // unless the start or the goal is cut off from anything that pass can add.
    let cut_off = graph.cut_off(0) || graph.cut_off(1);
    while search.path.is_none() && !cut_off && graph.add_free_arm_nodes()? {
        search = graph.search(mode, 0, 1)?;
    }
    if search.path.is_none() && !free.route.points.is_empty() {
        // Second pass: the formation's disc route. Nodes along it at nominal arms and the
        // start heading, one where the route leaves a polygon for the next, every one
        // inside both polygons by the route's construction (see `route_nodes`), joined to
        // each other by translations inside one convex polygon.
        graph.include_corridors();
        for node in planner.route_nodes(&free.route)? {
            graph.add(node);
        }
        search = graph.search(mode, 0, 1)?;
    }
    let formations_s = endpoints_s + graph.formations_s;
    let graph_s = (started.elapsed().as_secs_f64() - formations_s).max(0.0);
    let Some((path, path_regions, path_length_m)) = search.path else {
        // the goal's side too, for the reason (what the start's search closed is all it
        // reaches)
        let from_start = search.closed;
        let from_goal = graph.search(mode, 1, 0)?.closed;
        let certificate = no_path_certificate(&free.route, min_formation_width);
        let mut reason =
            no_path_reason(free, &graph.nodes, &from_start, &from_goal, &graph.dropped);
        if let Some(c) = &certificate {
            reason = format!(
                "every route from the start to the goal passes within {:.3} m of an obstacle or the bounds (near [{:.2}, {:.2}]), and the formation is at least {:.3} m wide in every direction; {reason}",
                c.gap_half_width_upper_m, c.at[0], c.at[1], c.formation_width_m
            );
        }
        return Err(PlanError::NoPath {
            reason,
            dropped: graph.dropped,
            certificate,
        });
    };
    let object_radius_m = planner.model.r_obj();
    let evaluated_intersections = graph.hub_done.iter().filter(|&&d| d).count();
    Ok(GlobalPlan {
        nodes: graph.nodes,
        path,
        path_regions,
        path_length_m,
        dropped: graph.dropped,
        intersections,
        evaluated_intersections,
        edges_checked: graph.edges_checked,
        sqp_solves: planner
            .sqp_solves
            .load(std::sync::atomic::Ordering::Relaxed),
        object_radius_m,
        timings: PlanTimings {
            formations_s,
            graph_s,
        },
        scenario_key: free.scenario_key,
    })
}

/// A lower bound on `|a - p| + |p - b|` over the points `p` of the convex polygon `poly`
/// (counter-clockwise; m): `|a - b|` where the segment `a b` meets it, else the exact
/// minimum over its edges (on an edge's line the sum is smallest where the segment from
/// `a` to `b`, or to `b` mirrored in the line when both are on one side, crosses it; the
/// sum is convex along the edge, so the clamped point is the edge's minimum), less a
/// relative 1e-12 for rounding.
pub fn detour_lower_bound(a: Point2, poly: &[Point2], b: Point2) -> f64 {
    let direct = norm(a[0] - b[0], a[1] - b[1]);
    let n = poly.len();
    if n < 3 {
        return direct;
    }
    let inside = |p: Point2| {
        (0..n).all(|k| {
            crate::geometry::cross(sub(poly[(k + 1) % n], poly[k]), sub(p, poly[k])) >= 0.0
        })
    };
    if inside(a) || inside(b) {
        return direct;
    }
    let mut best = f64::INFINITY;
    for k in 0..n {
        let (p0, p1) = (poly[k], poly[(k + 1) % n]);
        let e = sub(p1, p0);
        let len2 = e[0] * e[0] + e[1] * e[1];
        if len2 <= 0.0 {
            continue;
        }
        let len = len2.sqrt();
        let nrm = [-e[1] / len, e[0] / len];
        let (da, db) = (dot(sub(a, p0), nrm), dot(sub(b, p0), nrm));
        // b mirrored into the other side of the line when a and b are on the same side
        let bm = if da * db > 0.0 {
            [b[0] - 2.0 * db * nrm[0], b[1] - 2.0 * db * nrm[1]]
        } else {
            b
        };
        let dbm = dot(sub(bm, p0), nrm);
        let s = if (da - dbm).abs() > 1e-15 {
            // the point of the segment a-bm on the line, as a parameter along the edge
            let t = da / (da - dbm);
            let q = [a[0] + t * (bm[0] - a[0]), a[1] + t * (bm[1] - a[1])];
            (dot(sub(q, p0), e) / len2).clamp(0.0, 1.0)
        } else {
            // both on the line: the triangle inequality's bound is all we claim
            return direct;
        };
        let p = [p0[0] + s * e[0], p0[1] + s * e[1]];
        let sum = norm(a[0] - p[0], a[1] - p[1]) + norm(p[0] - b[0], p[1] - b[1]);
        best = best.min(sum);
    }
    (best.max(direct)) * (1.0 - 1e-12)
}

/// The vertex centroid of `poly` and the largest distance from it to a vertex (m): a disc
/// that holds the polygon.
fn disc_about(poly: &[Point2]) -> (Point2, f64) {
    let k = poly.len().max(1) as f64;
    let c = poly
        .iter()
        .fold([0.0, 0.0], |c, p| [c[0] + p[0] / k, c[1] + p[1] / k]);
    let rho = poly
        .iter()
        .map(|p| (p[0] - c[0]).hypot(p[1] - c[1]))
        .fold(0.0, f64::max);
    (c, rho)
}

/// The length of `(dx, dy)` (m): the square root of the sum of squares, not `hypot`, which
/// is several times slower in the search's inner loops (no overflow at map scale).
fn norm(dx: f64, dy: f64) -> f64 {
    (dx * dx + dy * dy).sqrt()
}

fn sub(a: Point2, b: Point2) -> Point2 {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: Point2, b: Point2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The part of `poly` inside `region` (empty when it has no positive area).
fn clip_to_region(poly: &[Point2], region: &FreeRegion) -> Vec<Point2> {
    let mut out = poly.to_vec();
    for h in region.half_planes() {
        out = clip_by_half_plane(&out, &h);
        if out.len() < 3 {
            return Vec::new();
        }
    }
    if crate::geometry::polygon::signed_area(&out) <= 1e-9 {
        return Vec::new();
    }
    out
}

/// How the graph is searched: lazily (the planner's way) or with every intersection
/// optimised and every edge checked first (the reference it is tested against).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchMode {
    /// A* from the start with the straight-line distance to the goal as heuristic; an
    /// intersection's formations are optimised when the search first reaches a region it
    /// overlaps, an edge is checked when the search takes it (lazy edge validation).
    Lazy,
    /// Every intersection optimised, every edge between two nodes sharing a region checked,
    /// then Dijkstra: the same node set and edges, in full.
    Exhaustive,
}

/// An intersection of two regions that passed the cheap checks, with its optimization data.
struct Hub {
    regions: [usize; 2],
    faces: Vec<HalfPlane>,
    centre: Point2,
    /// The intersection polygon (counter-clockwise).
    polygon: Vec<Point2>,
    /// Where a node's object centre can be: the polygon shrunk by `r_obj + d_safe` (the
    /// object circle is inside it with `d_safe`), or the polygon itself where the shrunk
    /// one is degenerate.
    centres: Vec<Point2>,
}

/// One entry of the A* open list: node `v` reached from `u` at cost `g`, priority `f`;
/// or, with `hub` set, an intersection not optimised yet whose nodes cannot have a
/// priority below `f` (then `v` and `u` are unused).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    g: f64,
    v: usize,
    u: usize,
    hub: Option<usize>,
}

impl Eq for Open {}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Open {
    // reversed: BinaryHeap is a max-heap, the smallest f comes first; among equal f the
    // largest g (the entry furthest along, so ties follow one path), then v, u, hub
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then(self.g.total_cmp(&other.g))
            .then(other.v.cmp(&self.v))
            .then(other.u.cmp(&self.u))
            .then(other.hub.cmp(&self.hub))
    }
}

/// The lazy A*'s open list: candidate lists (each sorted so that its best entry, in
/// [`Open`]'s order, is last) and a heap with one entry per non-empty list, its best
/// entry. Popping takes the best entry of all, then drops the entries of that list that
/// went stale (a closed node, an optimised intersection) before the list goes back on the
/// heap under its next live entry. Stale entries thus never cost a heap operation, and the
/// entries leave in the order one heap of them all would give, less the stale ones.
#[derive(Default)]
struct OpenLists {
    lists: Vec<Vec<Open>>,
    heap: std::collections::BinaryHeap<(Open, usize)>,
}

impl OpenLists {
    fn stale(entry: &Open, closed: &[Option<(usize, usize, f64)>], hub_done: &[bool]) -> bool {
        match entry.hub {
            Some(hb) => hub_done.get(hb).copied().unwrap_or(false),
            None => closed.get(entry.v).is_some_and(|c| c.is_some()),
        }
    }

    /// Drops list `k`'s stale entries from its end and puts it on the heap under its best
    /// live entry (if it has one).
    fn requeue(&mut self, k: usize, closed: &[Option<(usize, usize, f64)>], hub_done: &[bool]) {
        let list = &mut self.lists[k];
        while list
            .last()
            .is_some_and(|e| Self::stale(e, closed, hub_done))
        {
            list.pop();
        }
        if let Some(&best) = list.last() {
            self.heap.push((best, k));
        }
    }

    fn push_list(
        &mut self,
        mut list: Vec<Open>,
        closed: &[Option<(usize, usize, f64)>],
        hub_done: &[bool],
    ) {
        if list.is_empty() {
            return;
        }
        list.sort_unstable();
        self.lists.push(list);
        self.requeue(self.lists.len() - 1, closed, hub_done);
    }

    /// The best entry, without taking it.
    fn peek(&self) -> Option<&Open> {
        self.heap.peek().map(|(e, _)| e)
    }

    /// Takes the best entry.
    fn pop(&mut self, closed: &[Option<(usize, usize, f64)>], hub_done: &[bool]) -> Option<Open> {
        let (best, k) = self.heap.pop()?;
        self.lists[k].pop();
        self.requeue(k, closed, hub_done);
        Some(best)
    }
}

/// A search's result: the path `(nodes, region of each edge, length)` if one was found, and
/// the nodes it closed (everything reachable from its start when there is no path).
struct SearchOutcome {
    path: Option<(Vec<usize>, Vec<usize>, f64)>,
    closed: Vec<usize>,
}

/// The graph, built as far as a search needs it. Nodes are formations; two nodes are
/// joined where they share a region and the edge check passes there.
///
/// **Why the lazy search finds the exhaustive graph's shortest path.** A node of the
/// intersection `P_i ∩ P_j` has its object circle (radius `r_obj + d_safe > 0`) inside
/// both, so it can belong to a region `P_k` only if `P_i ∩ P_j ∩ P_k` has positive area:
/// those are the intersections listed in `touching[k]`. When the search closes a node,
/// every intersection touching a region the node belongs to and not optimised yet gets a
/// placeholder whose priority bounds those of its nodes from below, so every node the
/// exhaustive graph joins to it exists before an entry of higher priority is taken (see
/// [`Graph::astar`]). Edge lengths are the object
/// centres' distance, so the straight-line distance to the goal is a consistent
/// heuristic, and checking an edge only when its entry leaves the open list (an edge is
/// either of its length or absent) keeps A* exact: the first time a node is closed, it is
/// at its shortest distance in the exhaustive graph.
struct Graph<'p, 'a> {
    planner: &'p Planner<'a>,
    hubs: Vec<Hub>,
    /// Per region, the hubs whose intersection overlaps it with positive area.
    touching: Vec<Vec<usize>>,
    hub_done: Vec<bool>,
    /// Hubs with a rigid node whose free-arm formations were not optimised yet.
    rigid_hubs: Vec<usize>,
    nodes: Vec<PlanNode>,
    configs: Vec<Vec<f64>>,
    /// Per region, the nodes that belong to it.
    by_region: Vec<Vec<usize>>,
    /// Whether corridor regions count as regions of a node (the second pass).
    corridors: bool,
    dropped: Vec<DroppedIntersection>,
    formations_s: f64,
    edges_checked: usize,
    /// Every edge the searches accepted: `(u, v, region)`.
    accepted: Vec<(usize, usize, usize)>,
    /// Per region, its faces ([`FreeRegion::half_planes`]), collected once for the edge
    /// checks and midpoint tests.
    region_faces: Vec<Vec<HalfPlane>>,
}

impl<'p, 'a> Graph<'p, 'a> {
    fn new(
        planner: &'p Planner<'a>,
        hubs: Vec<Hub>,
        touching: Vec<Vec<usize>>,
        dropped: Vec<DroppedIntersection>,
    ) -> Self {
        let r = planner.regions.len();
        Graph {
            planner,
            hub_done: vec![false; hubs.len()],
            rigid_hubs: Vec::new(),
            hubs,
            touching,
            nodes: Vec::new(),
            configs: Vec::new(),
            by_region: vec![Vec::new(); r],
            corridors: false,
            dropped,
            formations_s: 0.0,
            edges_checked: 0,
            accepted: Vec::new(),
            region_faces: planner
                .regions
                .iter()
                .map(|r| r.half_planes().collect())
                .collect(),
        }
    }

    fn keep_region(&self, k: usize) -> bool {
        self.corridors || self.planner.regions[k].kind != SeedKind::Corridor
    }

    /// Adds a node (its `member_of` filtered to the pass's regions).
    fn add(&mut self, mut node: PlanNode) -> usize {
        let id = self.nodes.len();
        let keep: Vec<usize> = node
            .member_of
            .iter()
            .copied()
            .filter(|&k| self.keep_region(k))
            .collect();
        node.member_of = keep;
        for &k in &node.member_of {
            self.by_region[k].push(id);
        }
        self.configs.push(node.configuration());
        self.nodes.push(node);
        id
    }

    /// The second pass: corridor regions count, every node's regions recomputed.
    /// Adds the formation pose optimization's own nodes (the SQP at every held heading,
    /// arms free) at every hub that got rigid nodes, beside those; returns whether there
    /// were any. A rigid node with nominal arms can sit where no edge joins it to a
    /// neighbour's bent-arm node (the arms' change along the edge leaves the polygon);
    /// with these nodes the graph holds every node the optimization alone would give at
    /// the hubs evaluated, so a path through them is not lost.
    fn add_free_arm_nodes(&mut self) -> Result<bool, PlanError> {
        let hubs = std::mem::take(&mut self.rigid_hubs);
        if hubs.is_empty() {
            return Ok(false);
        }
        self.optimise_hubs(hubs, false)?;
        Ok(true)
    }

    /// Whether node `e` (the start or the goal) can get no neighbour from
    /// [`Self::add_free_arm_nodes`] or the searches after it: every region it belongs to
    /// holds no other node, and every hub touching such a region is optimised and got no
    /// rigid node (the free-arm pass adds formations only at hubs that got rigid ones, and
    /// a node can belong to a region only through a hub touching it). On a large map an
    /// endpoint in a corner can sit in a region too small for any other formation; the
    /// free-arm pass would then run the SQP at every evaluated hub and still find no path,
    /// and the corridor pass is what joins it.
    fn cut_off(&self, e: usize) -> bool {
        self.nodes[e].member_of.iter().all(|&k| {
            self.by_region[k].iter().all(|&w| w == e)
                && self.touching[k]
                    .iter()
                    .all(|&h| self.hub_done[h] && !self.rigid_hubs.contains(&h))
        })
    }

    fn include_corridors(&mut self) {
        self.corridors = true;
        self.by_region.iter_mut().for_each(Vec::clear);
        for id in 0..self.nodes.len() {
            let member_of = self.planner.member_of(&self.configs[id]);
            for &k in &member_of {
                self.by_region[k].push(id);
            }
            self.nodes[id].member_of = member_of;
        }
    }

    /// Optimises the formations of the given hubs (in parallel on rayon's pool, results
    /// taken in hub order so the plan is deterministic) and adds their nodes; with
    /// `rigid_first` each held heading tries the rigid formation first
    /// ([`Planner::rigid_optimum`]), and a hub that got a rigid node is noted in
    /// `rigid_hubs` for [`Self::add_free_arm_nodes`].
    fn optimise_hubs(&mut self, hubs: Vec<usize>, rigid_first: bool) -> Result<(), PlanError> {
        if hubs.is_empty() {
            return Ok(());
        }
        let started = Instant::now();
        let planner = self.planner;
        let all = &self.hubs;
        // rayon's pool lives for the process, so a batch of a few hubs costs no thread
        // start; a panic in one optimization drops that hub with a reason instead of
        // unwinding through the planner
        let outcomes: Vec<Option<OptimiseOutcome>> = hubs
            .par_iter()
            .map(|&h| {
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    planner.optimise(all[h].faces.clone(), all[h].centre, None, rigid_first)
                }))
                .ok()
            })
            .collect();
        for (&h, outcome) in hubs.iter().zip(outcomes) {
            self.hub_done[h] = true;
            let pair = self.hubs[h].regions;
            match outcome {
                None => self.dropped.push(DroppedIntersection {
                    regions: pair,
                    reason: "its optimization thread failed".into(),
                }),
                Some(outcome) => match outcome? {
                    Ok(found) => {
                        if rigid_first && found.iter().any(|(_, it)| *it == 0) {
                            self.rigid_hubs.push(h);
                        }
                        for (x, it) in found {
                            let node = planner.node(x, pair.to_vec(), it);
                            self.add(node);
                        }
                    }
                    Err(reason) => self.dropped.push(DroppedIntersection {
                        regions: pair,
                        reason: format!("no formation fits: {reason}"),
                    }),
                },
            }
        }
        self.formations_s += started.elapsed().as_secs_f64();
        Ok(())
    }

    /// The object centres' distance (m, [`norm`]).
    fn distance(&self, u: usize, v: usize) -> f64 {
        let (a, b) = (&self.nodes[u].object, &self.nodes[v].object);
        norm(a[0] - b[0], a[1] - b[1])
    }

    /// The region the edge `u -> v` runs in: the first region of `u` (in its `member_of`
    /// order) that `v` also belongs to and in which the edge check passes.
    fn check_edge(&mut self, u: usize, v: usize) -> Result<Option<usize>, PlanError> {
        let shared: Vec<usize> = self.nodes[u]
            .member_of
            .iter()
            .copied()
            .filter(|k| self.nodes[v].member_of.contains(k))
            .collect();
        for k in shared {
            self.edges_checked += 1;
            if self.planner.edge_stays_inside(
                &self.configs[u],
                &self.configs[v],
                &self.region_faces[k],
            )? {
                return Ok(Some(k));
            }
        }
        Ok(None)
    }

    /// A necessary condition for [`Self::check_edge`] to pass: in some region both nodes
    /// belong to, the edge's formation at its midpoint `t = 1/2` keeps every circle inside
    /// with `d_safe` (the slacks and tolerance of the check). Where the check's bound
    /// certifies an interval it certifies that point too, and where it samples the point
    /// outside it fails; so an edge whose midpoint is outside every shared region fails
    /// its check. It costs one formation and its face slacks, against the check's end
    /// formations, curvature bounds and interval halving: the search leaves entries that
    /// fail it out of the open list (most are long edges that turn the formation in a
    /// region too narrow for the turn).
    fn midpoint_inside(&self, u: usize, v: usize, buf: &mut Vec<f64>) -> Result<bool, PlanError> {
        for &k in &self.nodes[u].member_of {
            if !self.nodes[v].member_of.contains(&k) {
                continue;
            }
            self.planner.edge_slacks(
                &self.configs[u],
                &self.configs[v],
                0.5,
                &self.region_faces[k],
                buf,
            )?;
            // (1 nm looser than the check: rounding cannot make the test the stricter)
            if buf.iter().all(|&g| g >= -CLEARANCE_TOLERANCE_M - 1e-9) {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// The nodes known so far that share a region with `u` (each once, in increasing
    /// order).
    fn neighbours(&mut self, u: usize) -> Result<Vec<usize>, PlanError> {
        let regions = self.nodes[u].member_of.clone();
        let mut out: Vec<usize> = regions
            .iter()
            .flat_map(|&k| self.by_region[k].iter().copied())
            .filter(|&v| v != u)
            .collect();
        out.sort_unstable();
        out.dedup();
        Ok(out)
    }

    /// Lazy A* from `from` to `to` (see [`Graph`]). Closing a node pushes its known
    /// neighbours and, for every intersection touching one of its regions that is not
    /// optimised yet, a placeholder whose priority is a lower bound on that of any of its
    /// nodes through this node (`g` plus the shortest way from the node's object centre
    /// through the intersection polygon to the goal, [`detour_lower_bound`]). An
    /// intersection is optimised when its placeholder leaves the open list (with the other
    /// placeholders right behind it, up to one per core, optimised in parallel), and each
    /// new node gets its entry from the closed node it shares a region with that reaches
    /// it at the lowest cost. Every node's best entry is thus in the open list before any
    /// entry of higher priority leaves it, which is all A*'s exactness needs.
    ///
    /// Only entries that improve on what the open list holds are pushed: a neighbour's
    /// entry when it lowers the neighbour's best `g` so far, a placeholder when it lowers
    /// the intersection's best priority so far (a disc about the intersection's centre
    /// polygon gives a cheap bound that rules most out before [`detour_lower_bound`] is
    /// computed). So a region of `m` nodes costs `m` distance comparisons per closed node,
    /// but heap work only for the entries that can matter. Only the edge check tells a
    /// node's best entry from the ones it made redundant: when the best one fails its
    /// check, the node's next best entry from the closed nodes is pushed in its place (the
    /// failed edges left out), at no lower priority than the one leaving.
    fn astar(&mut self, from: usize, to: usize) -> Result<SearchOutcome, PlanError> {
        let goal = self.nodes[to].object;
        let goal_xy = [goal[0], goal[1]];
        let h = |node: &PlanNode| (node.object[0] - goal[0]).hypot(node.object[1] - goal[1]);
        let workers = rayon::current_num_threads().max(1);
        let mut closed: Vec<Option<(usize, usize, f64)>> = vec![None; self.nodes.len()];
        let mut heuristic: Vec<f64> = self.nodes.iter().map(h).collect();
        let mut order = Vec::new();
        let mut open = OpenLists::default();
        // Per node, the lowest `g` of the entries pushed for it whose edge has not failed
        // its check; per hub, the lowest priority of its placeholders, and a disc about
        // its object-centre polygon for a cheap bound below `detour_lower_bound`.
        let mut best_g: Vec<f64> = vec![f64::INFINITY; self.nodes.len()];
        let mut failed: std::collections::HashSet<(usize, usize)> = Default::default();
        let mut best_hub: Vec<f64> = vec![f64::INFINITY; self.hubs.len()];
        let discs: Vec<(Point2, f64)> = self
            .hubs
            .iter()
            .map(|hub| disc_about(&hub.centres))
            .collect();
        best_g[from] = 0.0;
        open.push_list(
            vec![Open {
                f: heuristic[from],
                g: 0.0,
                v: from,
                u: usize::MAX,
                hub: None,
            }],
            &closed,
            &self.hub_done,
        );
        while let Some(entry) = open.pop(&closed, &self.hub_done) {
            if let Some(first) = entry.hub {
                if self.hub_done[first] {
                    continue;
                }
                let mut batch = vec![first];
                while batch.len() < workers {
                    match open.peek() {
                        Some(Open {
                            hub: Some(next), ..
                        }) => {
                            let next = *next;
                            open.pop(&closed, &self.hub_done);
                            if !self.hub_done[next] && !batch.contains(&next) {
                                batch.push(next);
                            }
                        }
                        _ => break,
                    }
                }
                let before = self.nodes.len();
                self.optimise_hubs(batch, true)?;
                closed.resize(self.nodes.len(), None);
                best_g.resize(self.nodes.len(), f64::INFINITY);
                heuristic.extend(self.nodes[before..].iter().map(h));
                for w in before..self.nodes.len() {
                    if let Some(e) = self.best_entry(w, &closed, &mut failed, heuristic[w])? {
                        best_g[w] = e.g;
                        open.push_list(vec![e], &closed, &self.hub_done);
                    }
                }
                continue;
            }
            let Open { g, v, u, .. } = entry;
            if closed[v].is_some() {
                continue;
            }
            let region = if u == usize::MAX {
                usize::MAX
            } else {
                match self.check_edge(u, v)? {
                    Some(k) => {
                        self.accepted.push((u, v, k));
                        k
                    }
                    None => {
                        // where the failed entry was the best one, the next best of the
                        // candidates left out takes its place
                        failed.insert((u, v));
                        if g <= best_g[v] {
                            best_g[v] = f64::INFINITY;
                            if let Some(e) =
                                self.best_entry(v, &closed, &mut failed, heuristic[v])?
                            {
                                best_g[v] = e.g;
                                open.push_list(vec![e], &closed, &self.hub_done);
                            }
                        }
                        continue;
                    }
                }
            };
            closed[v] = Some((u, region, g));
            order.push(v);
            if v == to {
                return Ok(SearchOutcome {
                    path: Some(walk_back(&closed, to)),
                    closed: order,
                });
            }
            let at = [self.nodes[v].object[0], self.nodes[v].object[1]];
            let mut list: Vec<Open> = Vec::new();
            let mut slacks = Vec::new();
            for &k in &self.nodes[v].member_of {
                // Reached from `u` along a straight edge in region `k` (g = g_u + |u v|),
                // `v` bounds no intersection of `k` below what `u` did: by the triangle
                // inequality g_u + |u x| + |x goal| <= g + |v x| + |x goal| for every point
                // x. So the intersections of the edge's own region are left out.
                let hubs: &[usize] = if k == region { &[] } else { &self.touching[k] };
                for &hb in hubs {
                    if self.hub_done[hb] {
                        continue;
                    }
                    // |v x| + |x goal| over the polygon is at least the distances to and
                    // from its disc
                    let (c, rho) = discs[hb];
                    let cheap = (norm(at[0] - c[0], at[1] - c[1]) - rho).max(0.0)
                        + (norm(c[0] - goal_xy[0], c[1] - goal_xy[1]) - rho).max(0.0);
                    if g + cheap >= best_hub[hb] {
                        continue;
                    }
                    let f = g + detour_lower_bound(at, &self.hubs[hb].centres, goal_xy);
                    if f < best_hub[hb] {
                        best_hub[hb] = f;
                        list.push(Open {
                            f,
                            g,
                            v,
                            u: v,
                            hub: Some(hb),
                        });
                    }
                }
                for &w in &self.by_region[k] {
                    if w == v || closed[w].is_some() {
                        continue;
                    }
                    let gw = g + self.distance(v, w);
                    if gw < best_g[w] && self.midpoint_inside(v, w, &mut slacks)? {
                        best_g[w] = gw;
                        list.push(Open {
                            f: gw + heuristic[w],
                            g: gw,
                            v: w,
                            u: v,
                            hub: None,
                        });
                    }
                }
            }
            open.push_list(list, &closed, &self.hub_done);
        }
        Ok(SearchOutcome {
            path: None,
            closed: order,
        })
    }

    /// The entry of `w` from the closed node it shares a region with that gives it the
    /// lowest `g`, leaving out the edges that failed their check or fail
    /// [`Self::midpoint_inside`] (those are added to `failed`; `None` when there is
    /// none); `hw` is `w`'s heuristic.
    fn best_entry(
        &self,
        w: usize,
        closed: &[Option<(usize, usize, f64)>],
        failed: &mut std::collections::HashSet<(usize, usize)>,
        hw: f64,
    ) -> Result<Option<Open>, PlanError> {
        let mut slacks = Vec::new();
        loop {
            let mut best: Option<Open> = None;
            for &k in &self.nodes[w].member_of {
                for &c in &self.by_region[k] {
                    let Some((_, _, gc)) = closed[c] else {
                        continue;
                    };
                    let gw = gc + self.distance(c, w);
                    if best.is_none_or(|b| gw < b.g) && !failed.contains(&(c, w)) {
                        best = Some(Open {
                            f: gw + hw,
                            g: gw,
                            v: w,
                            u: c,
                            hub: None,
                        });
                    }
                }
            }
            let Some(entry) = best else {
                return Ok(None);
            };
            if self.midpoint_inside(entry.u, w, &mut slacks)? {
                return Ok(Some(entry));
            }
            failed.insert((entry.u, w));
        }
    }

    /// Every hub optimised, every edge checked, then Dijkstra from `from` to `to`.
    fn exhaustive(&mut self, from: usize, to: usize) -> Result<SearchOutcome, PlanError> {
        let todo: Vec<usize> = (0..self.hubs.len())
            .filter(|&h| !self.hub_done[h])
            .collect();
        self.optimise_hubs(todo, true)?;
        let m = self.nodes.len();
        let mut adjacency: Vec<Vec<(usize, f64, usize)>> = vec![Vec::new(); m];
        for u in 0..m {
            for v in self.neighbours(u)?.into_iter().filter(|&v| v > u) {
                if let Some(k) = self.check_edge(u, v)? {
                    let w = self.distance(u, v);
                    adjacency[u].push((v, w, k));
                    adjacency[v].push((u, w, k));
                    self.accepted.push((u, v, k));
                }
            }
        }
        let mut closed: Vec<Option<(usize, usize, f64)>> = vec![None; m];
        let mut order = Vec::new();
        let mut open = std::collections::BinaryHeap::new();
        open.push(Open {
            f: 0.0,
            g: 0.0,
            v: from,
            u: usize::MAX,
            hub: None,
        });
        while let Some(Open { g, v, u, .. }) = open.pop() {
            if closed[v].is_some() {
                continue;
            }
            let region = if u == usize::MAX {
                usize::MAX
            } else {
                adjacency[u]
                    .iter()
                    .find(|e| e.0 == v)
                    .map_or(usize::MAX, |e| e.2)
            };
            closed[v] = Some((u, region, g));
            order.push(v);
            if v == to {
                return Ok(SearchOutcome {
                    path: Some(walk_back(&closed, to)),
                    closed: order,
                });
            }
            for &(w, len, _) in &adjacency[v] {
                if closed[w].is_none() {
                    open.push(Open {
                        f: g + len,
                        g: g + len,
                        v: w,
                        u: v,
                        hub: None,
                    });
                }
            }
        }
        Ok(SearchOutcome {
            path: None,
            closed: order,
        })
    }

    fn search(
        &mut self,
        mode: SearchMode,
        from: usize,
        to: usize,
    ) -> Result<SearchOutcome, PlanError> {
        match mode {
            SearchMode::Lazy => self.astar(from, to),
            SearchMode::Exhaustive => self.exhaustive(from, to),
        }
    }
}

/// The path to `to` from the search's parents: `(nodes, region of each edge, length)`.
fn walk_back(closed: &[Option<(usize, usize, f64)>], to: usize) -> (Vec<usize>, Vec<usize>, f64) {
    let mut path = vec![to];
    let mut regions = Vec::new();
    let mut cur = to;
    while let Some(Some((p, k, _))) = closed.get(cur) {
        if *p == usize::MAX {
            break;
        }
        path.push(*p);
        regions.push(*k);
        cur = *p;
    }
    path.reverse();
    regions.reverse();
    let length = closed.get(to).copied().flatten().map_or(0.0, |c| c.2);
    (path, regions, length)
}

/// The smallest value on `s in [0, 1]` of `u + s (v - u) - k s (1 - s)` (`k >= 0`): the
/// lower bound of a function with end values `u`, `v` whose second derivative is at most
/// `2 k` in magnitude over the interval.
fn chord_lower_bound(u: f64, v: f64, k: f64) -> f64 {
    let ends = u.min(v);
    if k <= 0.0 {
        return ends;
    }
    let s = (k - (v - u)) / (2.0 * k);
    if (0.0..=1.0).contains(&s) {
        ends.min(u + s * (v - u) - k * s * (1.0 - s))
    } else {
        ends
    }
}

/// The certificate of [`PlanError::NoPath`], where the widest route is narrower than the
/// formation's smallest width.
fn no_path_certificate(route: &DiscRoute, formation_width_m: f64) -> Option<NoPathCertificate> {
    (2.0 * route.bottleneck_upper_m < formation_width_m).then_some(NoPathCertificate {
        gap_half_width_upper_m: route.bottleneck_upper_m,
        at: route.bottleneck_point,
        formation_width_m,
    })
}

/// Width of a convex polygon (counter-clockwise vertices): the smallest distance between
/// two parallel supporting lines, attained with one line through an edge (m).
pub fn minimum_width(poly: &[Point2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % n]);
            let e = [b[0] - a[0], b[1] - a[1]];
            let len = e[0].hypot(e[1]).max(1e-300);
            poly.iter()
                .map(|v| crate::geometry::cross(e, [v[0] - a[0], v[1] - a[1]]) / len)
                .fold(0.0, f64::max)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The centre and radius of the largest circle inside a convex polygon (counter-clockwise
/// vertices), exactly: the maximum over the polygon of the smallest distance to an edge
/// line is attained at a vertex of the arrangement of the bisectors, and in 2-D it is enough
/// to try every point equidistant from three edge lines.
pub fn chebyshev_centre(poly: &[Point2]) -> (Point2, f64) {
    let n = poly.len();
    let lines: Vec<HalfPlane> = (0..n)
        .filter_map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % n]);
            let normal = [b[1] - a[1], -(b[0] - a[0])];
            HalfPlane::new(normal, normal[0] * a[0] + normal[1] * a[1])
        })
        .collect();
    let depth = |p: Point2| {
        lines
            .iter()
            .map(|h| -h.violation(p))
            .fold(f64::INFINITY, f64::min)
    };
    let mut best = (poly[0], 0.0);
    let m = lines.len();
    for i in 0..m {
        for j in (i + 1)..m {
            for k in (j + 1)..m {
                // Solve a_l . x + r = b_l for l in {i, j, k}.
                let rows = [lines[i], lines[j], lines[k]];
                let det3 = |m: [[f64; 3]; 3]| {
                    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
                };
                let a: [[f64; 3]; 3] =
                    [0, 1, 2].map(|q| [rows[q].normal[0], rows[q].normal[1], 1.0]);
                let d = det3(a);
                if d.abs() < 1e-12 {
                    continue;
                }
                let rhs = [rows[0].offset, rows[1].offset, rows[2].offset];
                let mut sol = [0.0; 3];
                for (c, s) in sol.iter_mut().enumerate() {
                    let mut mc = a;
                    for q in 0..3 {
                        mc[q][c] = rhs[q];
                    }
                    *s = det3(mc) / d;
                }
                let p = [sol[0], sol[1]];
                let r = depth(p);
                if r > best.1 {
                    best = (p, r);
                }
            }
        }
    }
    best
}

/// Names the narrow gaps (targeted regions) that got no node and would join the part of
/// the graph reachable from the start to the part that reaches the goal: the doorway no
/// formation fits through. Falls back to every node-less gap, then to a generic reason.
fn no_path_reason(
    free: &FreeRegions,
    nodes: &[PlanNode],
    reached_from_start: &[usize],
    reached_from_goal: &[usize],
    dropped: &[DroppedIntersection],
) -> String {
    let component = |reached: &[usize]| {
        let mut regions: Vec<usize> = reached
            .iter()
            .flat_map(|&u| nodes[u].member_of.iter().copied())
            .collect();
        regions.sort_unstable();
        regions.dedup();
        regions
    };
    let (from_start, to_goal) = (component(reached_from_start), component(reached_from_goal));
    let mut with_node = vec![false; free.regions.len()];
    for n in nodes.iter().skip(2) {
        for &k in &n.regions {
            if let Some(w) = with_node.get_mut(k) {
                *w = true;
            }
        }
    }
    let touches = |k: usize, set: &[usize]| {
        set.iter().any(|&r| {
            r == k || !intersection_vertices(&free.regions[k], &free.regions[r]).is_empty()
        })
    };
    let mut blocking = Vec::new();
    let mut others = Vec::new();
    for seed in &free.targeted_seeds {
        let Some(k) = seed.region else { continue };
        if free.regions[k].kind != SeedKind::Targeted || with_node[k] {
            continue;
        }
        let tried = dropped.iter().filter(|d| d.regions.contains(&k)).count();
        let text = format!(
            "no formation fits through the gap between obstacles {} and {} ({:.2} m wide, region {k} seeded at [{:.2}, {:.2}]; {tried} intersections tried)",
            seed.edge.obstacles[0], seed.edge.obstacles[1], seed.edge.length_m, seed.point[0], seed.point[1]
        );
        if touches(k, &from_start) && touches(k, &to_goal) {
            blocking.push((seed.edge.length_m, text));
        } else {
            others.push((seed.edge.length_m, text));
        }
    }
    // Widest first: the widest gap that still holds no formation is the telling one.
    let joined = |mut v: Vec<(f64, String)>| {
        v.sort_by(|a, b| b.0.total_cmp(&a.0));
        v.into_iter().map(|(_, t)| t).collect::<Vec<_>>().join("; ")
    };
    if !blocking.is_empty() {
        joined(blocking)
    } else if !others.is_empty() {
        joined(others)
    } else {
        format!("the start and goal formations are not connected through the {} feasible intersection formations", nodes.len().saturating_sub(2))
    }
}

#[cfg(test)]
mod tests {
    use super::{chord_lower_bound, Open, OpenLists};
    use rand::{Rng, SeedableRng};

    /// The lists leave their live entries in the order of one heap of them all: every
    /// entry taken is the best live entry left, none is lost, and no stale one comes out
    /// (entries of a node go stale when it is closed, as in the search).
    #[test]
    fn open_lists_give_the_entries_of_one_heap_less_the_stale_ones() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..50 {
            let nodes = rng.random_range(2..40);
            let mut closed: Vec<Option<(usize, usize, f64)>> = vec![None; nodes];
            let hub_done = vec![false; 4];
            let mut open = OpenLists::default();
            let mut all: Vec<Open> = Vec::new();
            let entry = |rng: &mut rand_chacha::ChaCha8Rng| Open {
                f: f64::from(rng.random_range(0..20)),
                g: f64::from(rng.random_range(0..5)),
                v: rng.random_range(0..nodes),
                u: rng.random_range(0..nodes),
                hub: None,
            };
            for _ in 0..rng.random_range(1..8) {
                let list: Vec<Open> = (0..rng.random_range(0..12))
                    .map(|_| entry(&mut rng))
                    .collect();
                all.extend(&list);
                open.push_list(list, &closed, &hub_done);
            }
            while let Some(e) = open.pop(&closed, &hub_done) {
                let live = |o: &&Open| closed[o.v].is_none();
                // the best live entry left, in `Open`'s order (greater is better)
                let best = all.iter().filter(live).max().copied();
                if closed[e.v].is_some() {
                    // stale when taken: it went stale after its list was queued, which the
                    // search skips; it still has to be a list's head, so nothing better
                    // was left behind it
                    assert!(best.is_none_or(|b| b <= e), "{e:?} came before {best:?}");
                } else {
                    assert_eq!(Some(e), best);
                }
                let k = all
                    .iter()
                    .position(|o| *o == e)
                    .expect("taken entry was pushed");
                all.swap_remove(k);
                if closed[e.v].is_none() && rng.random_bool(0.5) {
                    closed[e.v] = Some((e.u, 0, e.g));
                    // sometimes a new list arrives, as a node's candidates do
                    if rng.random_bool(0.3) {
                        let list: Vec<Open> = (0..rng.random_range(0..6))
                            .map(|_| entry(&mut rng))
                            .collect();
                        all.extend(&list);
                        open.push_list(list, &closed, &hub_done);
                    }
                }
            }
            assert!(
                all.iter().all(|o| closed[o.v].is_some()),
                "a live entry was lost"
            );
        }
    }

    #[test]
    fn chord_lower_bound_bounds_every_function_of_bounded_curvature() {
        // g(s) = u + s (v - u) - k s (1 - s) itself attains the bound, and parabolas of
        // smaller curvature stay above it
        for (u, v, k) in [
            (0.0, 1.0, 0.2),
            (0.0, 0.0, 1.0),
            (1.0, -0.5, 3.0),
            (0.3, 0.3, 0.0),
            (0.0, 0.1, 10.0),
        ] {
            let bound = chord_lower_bound(u, v, k);
            for c in [0.0, 0.5 * k, k] {
                for j in 0..=1000 {
                    let s = j as f64 / 1000.0;
                    let g = u + s * (v - u) - c * s * (1.0 - s);
                    assert!(
                        g >= bound - 1e-12,
                        "u {u} v {v} k {k} c {c} s {s}: {g} < {bound}"
                    );
                }
            }
            let attained = (0..=10000)
                .map(|j| j as f64 / 1e4)
                .map(|s| u + s * (v - u) - k * s * (1.0 - s))
                .fold(f64::INFINITY, f64::min);
            assert!(
                (attained - bound).abs() < 1e-6,
                "u {u} v {v} k {k}: {attained} vs {bound}"
            );
        }
    }
}
