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

use crate::formation::{FormationError, FormationModel};
use crate::geometry::{clip_by_half_plane, HalfPlane, Point2};
use crate::regions::route::DiscRoute;
use crate::regions::{FreeRegion, FreeRegions, SeedKind};
use crate::scenario::Scenario;
use crate::sqp::{HessianMode, QpSettings, SqpError, SqpSettings, SqpSolver, SqpStatus};
use formation_pose::FormationPoseProblem;
use serde::Serialize;
use std::time::Instant;
use thiserror::Error;

/// Spacing of the samples along an edge at which the interpolated formation is checked (m
/// of object travel; at least 8 samples per edge).
pub const EDGE_SAMPLE_SPACING_M: f64 = 0.05;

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
#[derive(Debug, Clone, PartialEq, Serialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DroppedIntersection {
    /// The two regions.
    pub regions: [usize; 2],
    /// Why no formation was kept there.
    pub reason: String,
}

/// Wall time of each stage (seconds).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PlanTimings {
    /// Formation pose optimizations (all nodes).
    pub formations_s: f64,
    /// Edge checks and the shortest-path search.
    pub graph_s: f64,
}

/// The global plan: nodes, the shortest path through them, and why others were dropped.
#[derive(Debug, Clone, PartialEq, Serialize)]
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

/// The polygon `P_i ∩ P_j` as vertices (empty if they do not overlap with positive area).
pub fn intersection_vertices(a: &FreeRegion, b: &FreeRegion) -> Vec<Point2> {
    let mut poly = a.vertices.clone();
    for h in b.half_planes() {
        poly = clip_by_half_plane(&poly, &h);
        if poly.len() < 3 {
            return Vec::new();
        }
    }
    if crate::geometry::polygon::signed_area(&poly) <= 1e-9 {
        return Vec::new();
    }
    poly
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
}

/// Base offsets `r_i + q2 [cos(gamma_i - q3), sin(gamma_i - q3)]` over a `q2 x q3` grid of
/// each robot's admissible box, and the grid spacing (m).
fn reach_grid(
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
    /// arms started folded in and stretched out. `Err` carries the reasons when none
    /// converged.
    fn optimise(
        &self,
        faces: Vec<HalfPlane>,
        centre: Point2,
        fixed: Option<[f64; 3]>,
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
            Some(pose) => vec![Attempt { psi: pose[2], heading: None, arms: nominal.clone() }],
            None => (0..HEADINGS_PER_INTERSECTION)
                .map(|k| s[2] + sector * k as f64 / HEADINGS_PER_INTERSECTION as f64)
                .map(|psi| Attempt { psi, heading: Some(psi), arms: nominal.clone() })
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
            let violation = self.attempt(&faces, centre, fixed, attempt, &mut solver, &mut found, &mut reasons)?;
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
                    .map(|arms| Attempt { psi: pose[2], heading: None, arms })
                    .collect(),
                None => nearest.map(|(_, psi)| Attempt { psi, heading: None, arms: nominal.clone() }).into_iter().collect(),
            };
            for attempt in &more {
                self.attempt(&faces, centre, fixed, attempt, &mut solver, &mut found, &mut reasons)?;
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
        attempt: &Attempt,
        solver: &mut Option<SqpSolver>,
        found: &mut Vec<(Vec<f64>, usize)>,
        reasons: &mut Vec<String>,
    ) -> Result<f64, PlanError> {
        let s = self.scenario.task.start;
        let g = self.scenario.task.goal;
        let l = self.model.layout();
        let psi = attempt.psi;
        let problem = FormationPoseProblem::new(&self.model, faces.to_vec(), [s[0], s[1]], [g[0], g[1]], psi, self.scenario.planner.d_safe_m, fixed, attempt.heading);
        let pose = fixed.unwrap_or([centre[0], centre[1], psi]);
        let x0 = self.model.formation_from_object_pose(pose, &attempt.arms)?;
        // One solver (and Clarabel workspace) per polygon: the headings change only
        // bounds and data, not the pattern.
        let solver = match solver {
            Some(s) => s,
            None => solver.insert(SqpSolver::new(&problem, self.settings.clone())?),
        };
        let result = solver.solve(&problem, &x0)?;
        // A formation is a valid node once it is feasible; optimality only shortens the
        // path. So an iterate that stopped short of the KKT tolerances (iteration cap, no
        // merit decrease) with every constraint and joint limit met is kept too.
        let feasible_stop = matches!(result.status, SqpStatus::MaxIterations | SqpStatus::LineSearchFailed | SqpStatus::StepTooSmall)
            && result.residuals.feasibility <= self.settings.tol_feasibility
            && self.model.check_joint_limits(&result.x, 1e-9).is_ok();
        let what = match attempt.heading {
            Some(_) => format!("heading {psi:.3} rad"),
            None if fixed.is_none() => format!("heading free from {psi:.3} rad"),
            None => format!("arms from q2 = {:.3} m", attempt.arms.first().map_or(0.0, |q| q[1])),
        };
        if result.status == SqpStatus::Converged || feasible_stop {
            if !found.iter().any(|(x, _)| (x[l.psi()] - result.x[l.psi()]).abs() < DISTINCT_HEADING_RAD) {
                found.push((result.x, result.iterations));
            }
        } else {
            reasons.push(format!("{what}: {:?} after {} iterations (violation {:.2e} m)", result.status, result.iterations, result.residuals.feasibility));
        }
        Ok(result.residuals.feasibility)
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

    /// Regions that contain every circle of the formation `x` with `d_safe`.
    fn member_of(&self, x: &[f64]) -> Vec<usize> {
        (0..self.regions.len())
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

    /// The grasp-consistent interpolation of an edge stays inside `region` (see module docs).
    fn edge_stays_inside(
        &self,
        a: &[f64],
        b: &[f64],
        region: &FreeRegion,
    ) -> Result<bool, PlanError> {
        let l = self.model.layout();
        let n = self.model.n_robots();
        let dist = (b[l.px()] - a[l.px()]).hypot(b[l.py()] - a[l.py()]);
        let samples = ((dist / EDGE_SAMPLE_SPACING_M).ceil() as usize).max(8);
        let mut arms = vec![[0.0; 3]; n];
        // coarse to fine (the samples in bit-reversed order): an edge that leaves the
        // region is found out after a few samples, not after all those before the exit
        for k in coarse_to_fine(samples + 1) {
            let t = k as f64 / samples as f64;
            let lerp = |c: usize| a[c] + t * (b[c] - a[c]);
            for (i, arm) in arms.iter_mut().enumerate() {
                *arm = [lerp(l.q1(i)), lerp(l.q2(i)), lerp(l.q3(i))];
            }
            let x = self
                .model
                .formation_from_object_pose([lerp(l.px()), lerp(l.py()), lerp(l.psi())], &arms)?;
            if !self.inside(&x, region) {
                return Ok(false);
            }
        }
        Ok(true)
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
    /// hold the disc of `required_clearance_m` about every point ([`crate::regions`]'s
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
        let holding = |x: &[f64]| -> Vec<usize> {
            (0..self.regions.len())
                .filter(|&k| self.inside(x, &self.regions[k]))
                .collect()
        };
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
        let candidates: Vec<usize> = (0..self.regions.len())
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
            match self.optimise(faces, [pose[0], pose[1]], Some(pose))? {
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
pub fn plan_from(scenario: &Scenario, free: &FreeRegions, x: &[f64]) -> Result<GlobalPlan, PlanError> {
    scenario.check_key("regions", free.scenario_key)?;
    let model = FormationModel::new(&scenario.team)?;
    // (the length, and a NaN anywhere through the grasp residual)
    model.check_grasp(x, f64::INFINITY)?;
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(PlanError::Formation(FormationError::NonFinite { field: format!("replanning state X[{index}]"), value: x[index] }));
    }
    let mut from = scenario.clone();
    from.task.start = [x[0], x[1], x[2]];
    plan_with_start(&from, free, Some(x))
}

fn plan_with_start(scenario: &Scenario, free: &FreeRegions, start: Option<&[f64]>) -> Result<GlobalPlan, PlanError> {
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
    let planner = Planner {
        scenario,
        regions: &free.regions,
        model,
        settings,
        reach,
        reach_spacing,
    };

    let min_formation_width = minimum_formation_width(&planner.model, scenario.planner.d_safe_m);
    let start_node = match start.map(|x| (x, planner.member_of(x))) {
        Some((x, member_of)) if !member_of.is_empty() => planner.node(x.to_vec(), vec![member_of[0]], 0),
        _ => planner.endpoint("start", scenario.task.start)?,
    };
    let mut nodes = vec![start_node, planner.endpoint("goal", scenario.task.goal)?];
    let mut dropped = Vec::new();
    let mut intersections = 0;
    let r = &free.regions;
    let mut jobs: Vec<([usize; 2], Vec<HalfPlane>, Point2)> = Vec::new();
    // The corridor regions serve the second pass only (below): where the first finds a
    // path they would add intersections and edges for nothing.
    let first_pass: Vec<usize> = (0..r.len())
        .filter(|&k| r[k].kind != SeedKind::Corridor)
        .collect();
    for (a, &i) in first_pass.iter().enumerate() {
        for &j in &first_pass[a + 1..] {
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
            jobs.push(([i, j], faces, centre));
        }
    }
    // The optimizations are independent: spread them over the available cores (scoped
    // threads, results gathered in job order so the plan is deterministic).
    let workers = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, jobs.len().max(1));
    let mut outcomes: Vec<Option<OptimiseOutcome>> = (0..jobs.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let planner = &planner;
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let mine: Vec<(usize, &([usize; 2], Vec<HalfPlane>, Point2))> =
                    jobs.iter().enumerate().skip(w).step_by(workers).collect();
                scope.spawn(move || {
                    mine.into_iter()
                        .map(|(k, (_, faces, centre))| {
                            (k, planner.optimise(faces.clone(), *centre, None))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            if let Ok(results) = h.join() {
                for (k, r) in results {
                    outcomes[k] = Some(r);
                }
            }
        }
    });
    for ((pair, _, _), outcome) in jobs.iter().zip(outcomes) {
        let Some(outcome) = outcome else {
            dropped.push(DroppedIntersection {
                regions: *pair,
                reason: "its optimization thread failed".into(),
            });
            continue;
        };
        match outcome? {
            Ok(found) => nodes.extend(
                found
                    .into_iter()
                    .map(|(x, it)| planner.node(x, pair.to_vec(), it)),
            ),
            Err(reason) => dropped.push(DroppedIntersection {
                regions: *pair,
                reason: format!("no formation fits: {reason}"),
            }),
        }
    }
    let formations_s = started.elapsed().as_secs_f64();

    // Graph: an edge where two nodes share a region and the edge check passes there.
    let graph_started = Instant::now();
    for node in &mut nodes {
        node.member_of.retain(|&k| r[k].kind != SeedKind::Corridor);
    }
    let mut adjacency: Vec<Vec<(usize, f64, usize)>> = Vec::new();
    connect(&planner, &nodes, &mut adjacency, r);
    let mut search = dijkstra(&adjacency, 0, 1);
    if search.is_none() && !free.route.points.is_empty() {
        // Second pass: the formation's disc route. Nodes along it at nominal arms and the
        // start heading, one where the route leaves a polygon for the next, every one
        // inside both polygons by the route's construction (see `route_nodes`), joined to
        // each other by translations inside one convex polygon.
        for node in &mut nodes {
            node.member_of = planner.member_of(&node.configuration());
        }
        nodes.extend(planner.route_nodes(&free.route)?);
        connect(&planner, &nodes, &mut adjacency, r);
        search = dijkstra(&adjacency, 0, 1);
    }
    let graph_s = graph_started.elapsed().as_secs_f64();
    let Some((path, path_regions, path_length_m)) = search else {
        let certificate = no_path_certificate(&free.route, min_formation_width);
        let mut reason = no_path_reason(free, &nodes, &adjacency, &dropped);
        if let Some(c) = &certificate {
            reason = format!(
                "every route from the start to the goal passes within {:.3} m of an obstacle or the bounds (near [{:.2}, {:.2}]), and the formation is at least {:.3} m wide in every direction; {reason}",
                c.gap_half_width_upper_m, c.at[0], c.at[1], c.formation_width_m
            );
        }
        return Err(PlanError::NoPath {
            reason,
            dropped,
            certificate,
        });
    };
    let object_radius_m = planner.model.r_obj();
    Ok(GlobalPlan {
        nodes,
        path,
        path_regions,
        path_length_m,
        dropped,
        intersections,
        object_radius_m,
        timings: PlanTimings {
            formations_s,
            graph_s,
        },
        scenario_key: free.scenario_key,
    })
}

/// The indices `0..count` in coarse-to-fine order: both ends, then the points of ever
/// finer dyadic subdivisions (each index once).
fn coarse_to_fine(count: usize) -> impl Iterator<Item = usize> {
    let last = count.saturating_sub(1);
    let bits = usize::BITS - last.max(1).leading_zeros();
    let span = 1usize << bits;
    let ends = if count > 1 { vec![0, last] } else { vec![0] };
    ends.into_iter()
        .chain(
            (1..span)
                .map(move |k| k.reverse_bits() >> (usize::BITS - bits))
                .map(move |k| (k * last) / span)
                .filter(move |&k| k != 0 && k != last),
        )
        .scan(vec![false; count], |seen, k| {
            Some((!std::mem::replace(&mut seen[k], true)).then_some(k))
        })
        .flatten()
}

/// Adds to `adjacency` every edge of a node not yet in it: an edge where two nodes share a
/// region and the edge check passes there (nodes already in `adjacency` keep theirs).
fn connect(
    planner: &Planner<'_>,
    nodes: &[PlanNode],
    adjacency: &mut Vec<Vec<(usize, f64, usize)>>,
    r: &[FreeRegion],
) {
    let old = adjacency.len();
    let m = nodes.len();
    adjacency.resize(m, Vec::new());
    let configs: Vec<Vec<f64>> = nodes.iter().map(PlanNode::configuration).collect();
    for v in old..m {
        for u in 0..v {
            let shared = nodes[u].member_of.iter().copied().find(|k| {
                nodes[v].member_of.contains(k)
                    && planner
                        .edge_stays_inside(&configs[u], &configs[v], &r[*k])
                        .unwrap_or(false)
            });
            if let Some(k) = shared {
                let w = (nodes[u].object[0] - nodes[v].object[0])
                    .hypot(nodes[u].object[1] - nodes[v].object[1]);
                adjacency[u].push((v, w, k));
                adjacency[v].push((u, w, k));
            }
        }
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

/// Shortest path by Dijkstra: `(nodes, region of each edge, length)`.
fn dijkstra(
    adjacency: &[Vec<(usize, f64, usize)>],
    from: usize,
    to: usize,
) -> Option<(Vec<usize>, Vec<usize>, f64)> {
    let m = adjacency.len();
    let mut dist = vec![f64::INFINITY; m];
    let mut prev: Vec<Option<(usize, usize)>> = vec![None; m];
    let mut done = vec![false; m];
    dist[from] = 0.0;
    loop {
        let u = (0..m)
            .filter(|&u| !done[u] && dist[u].is_finite())
            .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))?;
        if u == to {
            break;
        }
        done[u] = true;
        for &(v, w, k) in &adjacency[u] {
            if dist[u] + w < dist[v] {
                dist[v] = dist[u] + w;
                prev[v] = Some((u, k));
            }
        }
    }
    let mut path = vec![to];
    let mut regions = Vec::new();
    let mut cur = to;
    while let Some((p, k)) = prev[cur] {
        path.push(p);
        regions.push(k);
        cur = p;
    }
    path.reverse();
    regions.reverse();
    Some((path, regions, dist[to]))
}

/// Names the narrow gaps (targeted regions) that got no node and would join the part of
/// the graph reachable from the start to the part that reaches the goal: the doorway no
/// formation fits through. Falls back to every node-less gap, then to a generic reason.
fn no_path_reason(
    free: &FreeRegions,
    nodes: &[PlanNode],
    adjacency: &[Vec<(usize, f64, usize)>],
    dropped: &[DroppedIntersection],
) -> String {
    let component = |from: usize| {
        let mut seen = vec![false; nodes.len()];
        let mut stack = vec![from];
        while let Some(u) = stack.pop() {
            if std::mem::replace(&mut seen[u], true) {
                continue;
            }
            stack.extend(adjacency[u].iter().map(|e| e.0).filter(|&v| !seen[v]));
        }
        let mut regions: Vec<usize> = (0..nodes.len())
            .filter(|&u| seen[u])
            .flat_map(|u| nodes[u].member_of.iter().copied())
            .collect();
        regions.sort_unstable();
        regions.dedup();
        regions
    };
    let (from_start, to_goal) = (component(0), component(1));
    let touches = |k: usize, set: &[usize]| {
        set.iter().any(|&r| {
            r == k || !intersection_vertices(&free.regions[k], &free.regions[r]).is_empty()
        })
    };
    let mut blocking = Vec::new();
    let mut others = Vec::new();
    for seed in &free.targeted_seeds {
        let Some(k) = seed.region else { continue };
        if free.regions[k].kind != SeedKind::Targeted
            || nodes.iter().skip(2).any(|n| n.regions.contains(&k))
        {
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
    use super::coarse_to_fine;

    #[test]
    fn coarse_to_fine_visits_every_sample_once_ends_first() {
        for count in [1, 2, 3, 9, 17, 64, 65, 200] {
            let order: Vec<usize> = coarse_to_fine(count).collect();
            let mut sorted = order.clone();
            sorted.sort_unstable();
            assert_eq!(
                sorted,
                (0..count).collect::<Vec<_>>(),
                "count {count}: {order:?}"
            );
            if count > 2 {
                assert_eq!(&order[..2], &[0, count - 1]);
                // the third sample is the middle one
                assert!(
                    (order[2] as f64 - (count - 1) as f64 / 2.0).abs() <= 1.0,
                    "count {count}: {order:?}"
                );
            }
        }
    }
}
