//! The centralized layer of Zhang et al. 2025 ("A Novel Semi-Coupled Hierarchical Motion
//! Planning Framework for Cooperative Transportation of Multiple Mobile Manipulators"), as
//! the paper's "Comparative Analysis" uses it: the object's path is planned offline in the
//! static world by a stochastic sampling-based planner, the team carried along as one
//! rigid body; the decentralized layer ([`super::zhang`]) resolves each robot's
//! redundancy online.
//!
//! The planner is RRT* over object poses `(x, y, psi)`:
//!
//! - **configuration**: the object pose with every arm at its straight nominal joints
//!   ([`nominal_joints`]) — the formation the online layer returns to; a pose is free when
//!   every circle of that formation (bases, arms, object) is at least `d_safe` from every
//!   static obstacle and inside the world bounds;
//! - **metric**: `sqrt(dx^2 + dy^2 + (r_obj dpsi)^2)`, the heading weighted by the
//!   object's circumradius (the distance its rim travels), `dpsi` the shortest turn;
//! - **sampling**: uniform over the bounds and a full turn of heading, the goal drawn
//!   with probability [`GOAL_BIAS`]; once a path exists, informed sampling (rejection to
//!   the prolate spheroid whose foci are start and goal and whose sum is the best cost);
//! - **steering**: at most [`STEER_M`] per edge; an edge is checked at samples no further
//!   than [`EDGE_CHECK_SPACING_M`] apart in how far any point of the formation moves;
//! - **rewiring**: the near set within `min(GAMMA_M (ln n / n)^(1/3), 2 STEER_M)`;
//! - **budget**: [`SAMPLES`] samples, seeded by the scenario's `random_seed` (ChaCha8), so a
//!   run is reproducible and the seed sweep gives ten different paths.
//!
//! Choices beyond what the paper states (it gives neither the sampler nor the formation
//! model of the centralized layer): RRT* with informed sampling, the rigid nominal
//! formation as the collision model (Zhang et al.'s centralized layer plans the object
//! with the robots' footprint, and leaves their redundancy to the decentralized layer),
//! the circles of [`FormationModel`] as the shapes, and the sample budget.

use crate::formation::extent::{disc_radius, nominal_joints};
use crate::formation::{Circle, FormationModel};
use crate::geometry::ConvexPolygon;
use crate::global_plan::{GlobalPlan, PlanError, PlanNode, PlanTimings};
use crate::regions::FreeRegions;
use crate::scenario::Scenario;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::time::Instant;

/// RRT* samples drawn.
pub const SAMPLES: usize = 2500;
/// Longest edge (in the pose metric, m).
pub const STEER_M: f64 = 0.5;
/// Largest motion of any point of the formation between two checked edge samples (m).
pub const EDGE_CHECK_SPACING_M: f64 = 0.02;
/// Probability of drawing the goal pose.
pub const GOAL_BIAS: f64 = 0.05;
/// The RRT* near-set constant `gamma` (m).
pub const GAMMA_M: f64 = 7.0;
/// Informed-sampling rejection tries per sample before a uniform one is taken.
pub const INFORMED_TRIES: usize = 200;

/// The object path of the centralized layer.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectPath {
    /// Object poses `[x, y, psi]` from start to goal (the headings unwrapped along the
    /// path: consecutive ones differ by the shortest turn).
    pub poses: Vec<[f64; 3]>,
    /// Per robot the arm joints `[q1, q2, q3]` the formation is carried with.
    pub arms: Vec<[f64; 3]>,
    /// Length of the object centre's polyline (m).
    pub length_m: f64,
    /// Nodes of the tree when the budget ran out.
    pub tree_nodes: usize,
    /// Edges checked.
    pub edges_checked: usize,
}

/// The static world of the centralized layer: the formation model and the obstacles.
#[derive(Debug, Clone)]
pub struct RigidWorld {
    model: FormationModel,
    arms: Vec<[f64; 3]>,
    obstacles: Vec<ConvexPolygon>,
    bounds: [f64; 4],
    d_safe: f64,
    /// Radius of the disc about the object centre holding the formation (m).
    reach_m: f64,
    /// The object's circumradius, the heading's weight in the metric (m).
    heading_scale_m: f64,
}

impl RigidWorld {
    /// The world of `scenario` with the team at its nominal arm joints.
    pub fn new(scenario: &Scenario) -> Result<Self, PlanError> {
        let model = FormationModel::new(&scenario.team)?;
        let arms = nominal_joints(&model);
        let x = model.formation_from_object_pose(scenario.task.start, &arms)?;
        let reach_m = disc_radius(&model, &x, 0.0)?;
        let heading_scale_m = model.r_obj();
        Ok(Self {
            arms,
            obstacles: scenario.obstacle_polygons()?,
            bounds: scenario.world.bounds,
            d_safe: scenario.planner.d_safe_m,
            reach_m,
            heading_scale_m,
            model,
        })
    }

    /// The formation's circles at the object pose `pose`.
    pub fn circles(&self, pose: [f64; 3]) -> Result<Vec<Circle>, PlanError> {
        let x = self.model.formation_from_object_pose(pose, &self.arms)?;
        let n = self.model.n_robots();
        let mut out = Vec::with_capacity(2 * n + 1);
        out.push(self.model.object_circle(&x)?);
        for i in 0..n {
            out.push(self.model.base_circle(&x, i)?);
            out.push(self.model.arm_circle(&x, i)?);
        }
        Ok(out)
    }

    /// The smallest clearance of the formation at `pose` (m): every circle's distance to
    /// every obstacle and to the bounds, less its radius. Obstacles farther from the
    /// object centre than the formation's disc plus `d_safe` are skipped.
    pub fn clearance(&self, pose: [f64; 3]) -> Result<f64, PlanError> {
        let circles = self.circles(pose)?;
        let [x0, y0, x1, y1] = self.bounds;
        let mut best = f64::INFINITY;
        for c in &circles {
            let p = c.centre;
            let inside = (p[0] - x0).min(x1 - p[0]).min(p[1] - y0).min(y1 - p[1]);
            best = best.min(inside - c.radius);
        }
        let far = self.reach_m + self.d_safe;
        for o in &self.obstacles {
            if o.distance_to_point([pose[0], pose[1]]) > far {
                continue;
            }
            for c in &circles {
                best = best.min(signed_distance(o, c.centre) - c.radius);
            }
        }
        Ok(best)
    }

    /// Whether the formation at `pose` keeps `d_safe` from the static world.
    pub fn free(&self, pose: [f64; 3]) -> Result<bool, PlanError> {
        Ok(self.clearance(pose)? >= self.d_safe)
    }

    /// The pose metric between `a` and `b` (m).
    pub fn distance(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        let dpsi = wrap(b[2] - a[2]);
        (b[0] - a[0])
            .hypot(b[1] - a[1])
            .hypot(self.heading_scale_m * dpsi)
    }

    /// Whether the straight motion from `a` to `b` (the shortest turn) keeps every
    /// checked sample free.
    pub fn edge_free(&self, a: [f64; 3], b: [f64; 3]) -> Result<bool, PlanError> {
        let dpsi = wrap(b[2] - a[2]);
        let sweep = (b[0] - a[0]).hypot(b[1] - a[1]) + self.reach_m * dpsi.abs();
        let steps = (sweep / EDGE_CHECK_SPACING_M).ceil().max(1.0) as usize;
        for k in 1..=steps {
            let f = k as f64 / steps as f64;
            let p = [
                a[0] + f * (b[0] - a[0]),
                a[1] + f * (b[1] - a[1]),
                a[2] + f * dpsi,
            ];
            if !self.free(p)? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// The arm joints the formation is carried with.
    pub fn arms(&self) -> &[[f64; 3]] {
        &self.arms
    }

    /// The formation model.
    pub fn model(&self) -> &FormationModel {
        &self.model
    }
}

/// Distance from `p` to the polygon, negative inside (by the depth to its boundary).
fn signed_distance(o: &ConvexPolygon, p: [f64; 2]) -> f64 {
    if o.contains(p, 0.0) {
        let q = o.closest_boundary_point(p);
        -(q[0] - p[0]).hypot(q[1] - p[1])
    } else {
        o.distance_to_point(p)
    }
}

/// `a` wrapped to `(-pi, pi]`.
pub fn wrap(a: f64) -> f64 {
    let two_pi = 2.0 * PI;
    let w = a - two_pi * ((a + PI) / two_pi).floor();
    if w <= -PI {
        w + two_pi
    } else {
        w
    }
}

struct Node {
    pose: [f64; 3],
    parent: Option<usize>,
    cost: f64,
}

/// The object path of `scenario` from its start to its goal pose, by RRT* with the
/// scenario's `random_seed`; [`PlanError::EndpointInfeasible`] where the rigid formation
/// does not fit at the start or goal, [`PlanError::NoPath`] where the budget finds none.
pub fn object_path(scenario: &Scenario) -> Result<ObjectPath, PlanError> {
    let world = RigidWorld::new(scenario)?;
    let start = scenario.task.start;
    let goal = scenario.task.goal;
    for (which, pose) in [("start", start), ("goal", goal)] {
        let c = world.clearance(pose)?;
        if c < world.d_safe {
            return Err(PlanError::EndpointInfeasible {
                which,
                pose,
                reason: format!(
                    "zhang: the formation at its nominal arm joints keeps {c:.3} m from the static world, below d_safe = {} m",
                    world.d_safe
                ),
            });
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(scenario.random_seed);
    let [bx0, by0, bx1, by1] = world.bounds;
    let mut nodes = vec![Node {
        pose: start,
        parent: None,
        cost: 0.0,
    }];
    let mut goal_node: Option<usize> = None;
    let mut edges_checked = 0usize;
    let uniform = |rng: &mut ChaCha8Rng| -> [f64; 3] {
        [
            rng.random_range(bx0..bx1),
            rng.random_range(by0..by1),
            start[2] + rng.random_range(-PI..PI),
        ]
    };
    for _ in 0..SAMPLES {
        let best = goal_node.map(|g| nodes[g].cost);
        let sample = if rng.random_bool(GOAL_BIAS) {
            goal
        } else {
            match best {
                None => uniform(&mut rng),
                Some(c) => {
                    let mut s = uniform(&mut rng);
                    for _ in 0..INFORMED_TRIES {
                        if world.distance(start, s) + world.distance(s, goal) <= c {
                            break;
                        }
                        s = uniform(&mut rng);
                    }
                    s
                }
            }
        };
        // nearest, then steer
        let Some((near_k, near_d)) = nodes
            .iter()
            .enumerate()
            .map(|(k, n)| (k, world.distance(n.pose, sample)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            break;
        };
        if near_d < 1e-9 {
            continue;
        }
        let from = nodes[near_k].pose;
        let f = (STEER_M / near_d).min(1.0);
        let dpsi = wrap(sample[2] - from[2]);
        let new = [
            from[0] + f * (sample[0] - from[0]),
            from[1] + f * (sample[1] - from[1]),
            from[2] + f * dpsi,
        ];
        if !world.free(new)? {
            continue;
        }
        let n = nodes.len() as f64 + 1.0;
        let radius = (GAMMA_M * (n.ln() / n).cbrt()).min(2.0 * STEER_M);
        let near: Vec<usize> = (0..nodes.len())
            .filter(|&k| k == near_k || world.distance(nodes[k].pose, new) <= radius)
            .collect();
        // the cheapest free parent among the near set
        let mut candidates: Vec<(f64, usize)> = near
            .iter()
            .map(|&k| (nodes[k].cost + world.distance(nodes[k].pose, new), k))
            .collect();
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut parent = None;
        for &(cost, k) in &candidates {
            edges_checked += 1;
            if world.edge_free(nodes[k].pose, new)? {
                parent = Some((cost, k));
                break;
            }
        }
        let Some((cost, p)) = parent else {
            continue;
        };
        // the heading unwrapped from the parent's
        let pose = {
            let pp = nodes[p].pose;
            [new[0], new[1], pp[2] + wrap(new[2] - pp[2])]
        };
        let id = nodes.len();
        nodes.push(Node {
            pose,
            parent: Some(p),
            cost,
        });
        // rewire the near set through the new node
        for &k in &near {
            if k == p {
                continue;
            }
            let via = cost + world.distance(pose, nodes[k].pose);
            if via + 1e-12 < nodes[k].cost {
                edges_checked += 1;
                if world.edge_free(pose, nodes[k].pose)? {
                    let delta = nodes[k].cost - via;
                    nodes[k].parent = Some(id);
                    // the subtree's costs drop by the same amount
                    let mut stack = vec![k];
                    while let Some(j) = stack.pop() {
                        nodes[j].cost -= delta;
                        stack.extend((0..nodes.len()).filter(|&c| nodes[c].parent == Some(j)));
                    }
                    nodes[k].cost = via;
                }
            }
        }
        // connect to the goal
        let to_goal = world.distance(pose, goal);
        let reached = goal_node.map_or(f64::INFINITY, |g| nodes[g].cost);
        if to_goal <= STEER_M && cost + to_goal < reached {
            edges_checked += 1;
            if world.edge_free(pose, goal)? {
                match goal_node {
                    Some(g) => {
                        nodes[g].parent = Some(id);
                        nodes[g].cost = cost + to_goal;
                    }
                    None => {
                        goal_node = Some(nodes.len());
                        nodes.push(Node {
                            pose: goal,
                            parent: Some(id),
                            cost: cost + to_goal,
                        });
                    }
                }
            }
        }
    }
    let Some(g) = goal_node else {
        return Err(PlanError::NoPath {
            reason: format!(
                "zhang: RRT* found no path for the rigid formation in {SAMPLES} samples (seed {})",
                scenario.random_seed
            ),
            dropped: Vec::new(),
            certificate: None,
        });
    };
    // the goal node's cost is kept current by the rewiring above only for its own
    // parent link; walk the tree for the path
    let mut chain = vec![g];
    while let Some(p) = nodes[*chain.last().unwrap_or(&g)].parent {
        if chain.len() > nodes.len() {
            break;
        }
        chain.push(p);
    }
    chain.reverse();
    let mut poses: Vec<[f64; 3]> = Vec::with_capacity(chain.len());
    for &k in &chain {
        let p = nodes[k].pose;
        let pose = match poses.last() {
            Some(prev) => [p[0], p[1], prev[2] + wrap(p[2] - prev[2])],
            None => p,
        };
        poses.push(pose);
    }
    let length_m = poses
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    Ok(ObjectPath {
        poses,
        arms: world.arms.clone(),
        length_m,
        tree_nodes: nodes.len(),
        edges_checked,
    })
}

/// The centralized layer's path as a [`GlobalPlan`] (what plan.json and run.json hold):
/// node 0 the start formation, node 1 the goal formation, the path's other poses after
/// them; each edge's region is the free polygon with the most clearance at the edge's
/// midpoint (the path does not follow the polygons; the regions only tell the simulator's
/// fallback where the team is).
pub fn plan(scenario: &Scenario, free: &FreeRegions) -> Result<GlobalPlan, PlanError> {
    let started = Instant::now();
    if free.regions.is_empty() {
        return Err(PlanError::NoPath {
            reason: "zhang: the free space has no region".into(),
            dropped: Vec::new(),
            certificate: None,
        });
    }
    let path = object_path(scenario)?;
    let model = FormationModel::new(&scenario.team)?;
    let node = |pose: [f64; 3]| -> Result<PlanNode, PlanError> {
        let x = model.formation_from_object_pose(pose, &path.arms)?;
        let l = model.layout();
        Ok(PlanNode {
            object: pose,
            robots: (0..model.n_robots())
                .filter_map(|i| l.robot_states(&x, i))
                .collect(),
            regions: Vec::new(),
            member_of: Vec::new(),
            sqp_iterations: 0,
        })
    };
    let m = path.poses.len();
    let mut nodes = Vec::with_capacity(m);
    let mut order = Vec::with_capacity(m);
    if let (Some(first), Some(last)) = (path.poses.first(), path.poses.last()) {
        nodes.push(node(*first)?);
        nodes.push(node(*last)?);
    }
    order.push(0);
    for p in path.poses.iter().take(m.saturating_sub(1)).skip(1) {
        order.push(nodes.len());
        nodes.push(node(*p)?);
    }
    order.push(1);
    let path_regions = path
        .poses
        .windows(2)
        .map(|w| {
            let mid = [0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][1] + w[1][1])];
            free.regions
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.clearance(mid).total_cmp(&b.1.clearance(mid)))
                .map_or(0, |(k, _)| k)
        })
        .collect();
    Ok(GlobalPlan {
        nodes,
        path: order,
        path_regions,
        path_length_m: path.length_m,
        dropped: Vec::new(),
        intersections: 0,
        evaluated_intersections: 0,
        edges_checked: path.edges_checked,
        sqp_solves: 0,
        object_radius_m: model.r_obj(),
        timings: PlanTimings {
            formations_s: 0.0,
            graph_s: started.elapsed().as_secs_f64(),
        },
        scenario_key: scenario.world_key(),
    })
}
