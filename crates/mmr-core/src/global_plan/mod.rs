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
use crate::regions::{FreeRegion, FreeRegions, SeedKind};
use crate::scenario::Scenario;
use crate::sqp::{SqpError, SqpSettings, SqpSolver, SqpStatus};
use formation_pose::FormationPoseProblem;
use serde::Serialize;
use std::time::Instant;
use thiserror::Error;

/// Spacing of the samples along an edge at which the interpolated formation is checked (m
/// of object travel; at least 8 samples per edge).
pub const EDGE_SAMPLE_SPACING_M: f64 = 0.05;

/// Tolerance of the node and edge checks: a circle may cross a face by at most this (m).
pub const CLEARANCE_TOLERANCE_M: f64 = 1e-7;

/// Why the global planner failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The team could not be modelled.
    #[error("team: {0}")]
    Formation(#[from] FormationError),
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
    },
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
    /// Stage timings.
    pub timings: PlanTimings,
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

struct Planner<'a> {
    scenario: &'a Scenario,
    regions: &'a [FreeRegion],
    model: FormationModel,
    settings: SqpSettings,
}

impl Planner<'_> {
    /// Optimises a formation inside the polygon `faces`, trying a few object headings.
    fn optimise(&self, faces: Vec<HalfPlane>, centre: Point2, fixed: Option<[f64; 3]>) -> Result<Result<(Vec<f64>, usize), String>, PlanError> {
        let s = self.scenario.task.start;
        let g = self.scenario.task.goal;
        let n = self.model.n_robots();
        let sector = std::f64::consts::TAU / n.max(1) as f64;
        let headings: Vec<f64> = match fixed {
            Some(pose) => vec![pose[2]],
            None => (0..4).map(|k| s[2] + sector * k as f64 / 4.0).collect(),
        };
        let mut reasons = Vec::new();
        for psi in headings {
            let problem = FormationPoseProblem::new(&self.model, faces.clone(), [s[0], s[1]], [g[0], g[1]], psi, self.scenario.planner.d_safe_m, fixed);
            let pose = fixed.unwrap_or([centre[0], centre[1], psi]);
            let x0 = self.model.formation_from_object_pose(pose, problem.nominal_joints())?;
            let mut solver = SqpSolver::new(&problem, self.settings.clone())?;
            let result = solver.solve(&problem, &x0)?;
            if result.status == SqpStatus::Converged {
                return Ok(Ok((result.x, result.iterations)));
            }
            reasons.push(format!("heading {psi:.3} rad: {:?} after {} iterations (violation {:.2e} m)", result.status, result.iterations, result.residuals.feasibility));
        }
        Ok(Err(reasons.join("; ")))
    }

    /// Regions that contain every circle of the formation `x` with `d_safe`.
    fn member_of(&self, x: &[f64]) -> Vec<usize> {
        (0..self.regions.len()).filter(|&k| self.inside(x, &self.regions[k])).collect()
    }

    fn inside(&self, x: &[f64], region: &FreeRegion) -> bool {
        let l = self.model.layout();
        let d = self.scenario.planner.d_safe_m;
        let mut ok = region.clearance([x[l.px()], x[l.py()]]) >= self.model.r_obj() + d - CLEARANCE_TOLERANCE_M;
        for i in 0..self.model.n_robots() {
            ok &= region.clearance([x[l.x(i)], x[l.y(i)]]) >= self.model.r_base() + d - CLEARANCE_TOLERANCE_M;
        }
        ok
    }

    /// The grasp-consistent interpolation of an edge stays inside `region` (see module docs).
    fn edge_stays_inside(&self, a: &[f64], b: &[f64], region: &FreeRegion) -> Result<bool, PlanError> {
        let l = self.model.layout();
        let n = self.model.n_robots();
        let dist = (b[l.px()] - a[l.px()]).hypot(b[l.py()] - a[l.py()]);
        let samples = ((dist / EDGE_SAMPLE_SPACING_M).ceil() as usize).max(8);
        let mut arms = vec![[0.0; 3]; n];
        for k in 0..=samples {
            let t = k as f64 / samples as f64;
            let lerp = |c: usize| a[c] + t * (b[c] - a[c]);
            for (i, arm) in arms.iter_mut().enumerate() {
                *arm = [lerp(l.q1(i)), lerp(l.q2(i)), lerp(l.q3(i))];
            }
            let x = self.model.formation_from_object_pose([lerp(l.px()), lerp(l.py()), lerp(l.psi())], &arms)?;
            if !self.inside(&x, region) {
                return Ok(false);
            }
        }
        Ok(true)
    }

    fn node(&self, x: Vec<f64>, regions: Vec<usize>, sqp_iterations: usize) -> PlanNode {
        let l = self.model.layout();
        let robots = (0..self.model.n_robots()).filter_map(|i| l.robot_states(&x, i)).collect();
        let member_of = self.member_of(&x);
        PlanNode { object: [x[l.px()], x[l.py()], x[l.psi()]], robots, regions, member_of, sqp_iterations }
    }

    fn endpoint(&self, which: &'static str, pose: [f64; 3]) -> Result<PlanNode, PlanError> {
        let mut reasons = Vec::new();
        let candidates: Vec<usize> =
            (0..self.regions.len()).filter(|&k| self.regions[k].clearance([pose[0], pose[1]]) >= self.model.r_obj() + self.scenario.planner.d_safe_m).collect();
        if candidates.is_empty() {
            return Err(PlanError::EndpointInfeasible { which, pose, reason: "no free region holds the object circle there with d_safe".into() });
        }
        for k in candidates {
            let faces: Vec<HalfPlane> = self.regions[k].half_planes().collect();
            match self.optimise(faces, [pose[0], pose[1]], Some(pose))? {
                Ok((x, it)) => return Ok(self.node(x, vec![k], it)),
                Err(r) => reasons.push(format!("region {k}: {r}")),
            }
        }
        Err(PlanError::EndpointInfeasible { which, pose, reason: reasons.join(" | ") })
    }
}

/// Plans the global path of the scenario's formation through the free regions.
pub fn plan(scenario: &Scenario, free: &FreeRegions) -> Result<GlobalPlan, PlanError> {
    let started = Instant::now();
    let model = FormationModel::new(&scenario.team)?;
    let settings = SqpSettings { max_iterations: 60, tol_stationarity: 1e-7, tol_feasibility: 1e-9, tol_complementarity: 1e-7, ..SqpSettings::default() };
    let planner = Planner { scenario, regions: &free.regions, model, settings };

    let mut nodes = vec![planner.endpoint("start", scenario.task.start)?, planner.endpoint("goal", scenario.task.goal)?];
    let mut dropped = Vec::new();
    let mut intersections = 0;
    let r = &free.regions;
    for i in 0..r.len() {
        for j in (i + 1)..r.len() {
            let poly = intersection_vertices(&r[i], &r[j]);
            if poly.is_empty() {
                continue;
            }
            intersections += 1;
            let faces: Vec<HalfPlane> = r[i].half_planes().chain(r[j].half_planes()).collect();
            let centre = {
                let k = poly.len() as f64;
                let (sx, sy) = poly.iter().fold((0.0, 0.0), |(a, b), v| (a + v[0], b + v[1]));
                [sx / k, sy / k]
            };
            match planner.optimise(faces, centre, None)? {
                Ok((x, it)) => nodes.push(planner.node(x, vec![i, j], it)),
                Err(reason) => dropped.push(DroppedIntersection { regions: [i, j], reason: format!("no formation fits: {reason}") }),
            }
        }
    }
    let formations_s = started.elapsed().as_secs_f64();

    // Graph: an edge where two nodes share a region and the edge check passes there.
    let graph_started = Instant::now();
    let configs: Vec<Vec<f64>> = nodes.iter().map(PlanNode::configuration).collect();
    let m = nodes.len();
    let mut adjacency: Vec<Vec<(usize, f64, usize)>> = vec![Vec::new(); m];
    for u in 0..m {
        for v in (u + 1)..m {
            let shared = nodes[u].member_of.iter().copied().find(|k| nodes[v].member_of.contains(k) && planner.edge_stays_inside(&configs[u], &configs[v], &r[*k]).unwrap_or(false));
            if let Some(k) = shared {
                let w = (nodes[u].object[0] - nodes[v].object[0]).hypot(nodes[u].object[1] - nodes[v].object[1]);
                adjacency[u].push((v, w, k));
                adjacency[v].push((u, w, k));
            }
        }
    }
    let search = dijkstra(&adjacency, 0, 1);
    let graph_s = graph_started.elapsed().as_secs_f64();
    let Some((path, path_regions, path_length_m)) = search else {
        return Err(PlanError::NoPath { reason: no_path_reason(free, &nodes, &dropped), dropped });
    };
    Ok(GlobalPlan { nodes, path, path_regions, path_length_m, dropped, intersections, timings: PlanTimings { formations_s, graph_s } })
}

/// Shortest path by Dijkstra: `(nodes, region of each edge, length)`.
fn dijkstra(adjacency: &[Vec<(usize, f64, usize)>], from: usize, to: usize) -> Option<(Vec<usize>, Vec<usize>, f64)> {
    let m = adjacency.len();
    let mut dist = vec![f64::INFINITY; m];
    let mut prev: Vec<Option<(usize, usize)>> = vec![None; m];
    let mut done = vec![false; m];
    dist[from] = 0.0;
    loop {
        let u = (0..m).filter(|&u| !done[u] && dist[u].is_finite()).min_by(|&a, &b| dist[a].total_cmp(&dist[b]))?;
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

/// Names the narrow gaps (targeted regions) that got no node, the likely reason a path is
/// missing.
fn no_path_reason(free: &FreeRegions, nodes: &[PlanNode], dropped: &[DroppedIntersection]) -> String {
    let mut gaps = Vec::new();
    for seed in &free.targeted_seeds {
        let Some(k) = seed.region else { continue };
        if free.regions[k].kind != SeedKind::Targeted {
            continue;
        }
        let has_node = nodes.iter().skip(2).any(|n| n.regions.contains(&k));
        if !has_node {
            let tried = dropped.iter().filter(|d| d.regions.contains(&k)).count();
            gaps.push(format!(
                "no formation fits through the gap between obstacles {} and {} ({:.2} m wide, region {k} seeded at [{:.2}, {:.2}]; {tried} intersections tried)",
                seed.edge.obstacles[0], seed.edge.obstacles[1], seed.edge.length_m, seed.point[0], seed.point[1]
            ));
        }
    }
    if gaps.is_empty() {
        format!("the start and goal formations are not connected through the {} feasible intersection formations", nodes.len().saturating_sub(2))
    } else {
        gaps.join("; ")
    }
}
