//! The decentralized layer of Zhang et al. 2025 (the centralized layer:
//! [`super::zhang_path`]): the object follows the offline path, timed at `v_op`, and every
//! robot resolves its own redundancy online — its arm joints `(q1, q2, q3)`, from which its
//! base pose follows by the grasp (Eqn. gpco) — to hold its grasp point while keeping its
//! base and arm clear of the obstacles near it. No robot knows another's choice.
//!
//! Every horizon `[t, t + Th]`:
//!
//! 1. the path time `tau` of the object's pose now (the nearest pose of the timed path
//!    within `Th` of the last one), and the object's poses every `Tc` toward the path's
//!    poses at `tau + k Tc`, moving at most `1.2 v_op` and [`ZhangPlanner::turn_rate`];
//! 2. per robot and step, the joints among a 5 x 5 x 5 grid of rate-limited steps from the
//!    previous ones that minimise the scaled distance to the nominal joints plus a penalty
//!    on clearances from the moving obstacles (at their constant-velocity estimate) below
//!    [`AVOIDANCE_BUFFER_M`] beyond `d_safe,dyn`, subject to the admissible joint box,
//!    every input within its limit, `d_safe` from the static obstacles and the bounds and
//!    `d_safe,dyn` from the moving ones. The static obstacles are a constraint, not a
//!    penalty: the offline path keeps the nominal formation `d_safe` clear, so the robots
//!    stay nearest to it (pushed off the nominal joints by walls on both sides of a door,
//!    a robot ends at its joint limits and cannot follow the path);
//! 3. a step where some robot finds no such joints, or the object circle is too close:
//!    the object is held at its previous pose from there on (the robots still resolving
//!    their redundancy, [`ZhangStatus::Holding`]); a held step that is still not clear
//!    ends the horizon [`ZhangStatus::Blocked`], which the simulator treats as a failed
//!    horizon (the same fallback rules as mmr's).
//!
//! Choices beyond what the paper states (it plans the decentralized layer in a static
//! world and does not say how a robot avoids a moving obstacle): the moving obstacles in
//! the robots' clearance, the hold of the object where no robot can resolve a step, the
//! grid search as each robot's local optimiser, the weights and buffers below. The team
//! does not replan its object path when it is held: the centralized layer plans once.

use super::zhang_path::wrap;
use crate::formation::{FormationError, FormationModel, GraspConfig, JointBox};
use crate::geometry::ConvexPolygon;
use crate::global_plan::GlobalPlan;
use crate::nmpc::{HorizonSolution, ObstacleEstimate};
use crate::scenario::Scenario;
use serde::Serialize;
use std::time::Instant;

/// Clearance beyond `d_safe,dyn` from a moving obstacle below which a robot moves its
/// joints away (m).
pub const AVOIDANCE_BUFFER_M: f64 = 0.1;
/// Weight of a clearance shortfall against the scaled joint deviation (1 / m^2).
pub const AVOIDANCE_WEIGHT: f64 = 1e4;
/// The joint steps tried per joint and step, as fractions of its rate limit times `Tc`.
pub const STEP_FRACTIONS: [f64; 5] = [-0.9, -0.45, 0.0, 0.45, 0.9];
/// The object's fastest speed, as a multiple of `v_op` (catching up with the path).
pub const SPEED_FACTOR: f64 = 1.2;
/// Inputs are kept within this fraction of their limits.
pub const INPUT_MARGIN: f64 = 0.98;

/// How a horizon of the decentralized layer ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ZhangStatus {
    /// Every step follows the path with every robot clear.
    Tracking,
    /// From some step on the object waits at its pose (a robot could not keep clear
    /// moving on); every step is clear.
    Holding,
    /// A step is not clear even with the object held: the horizon failed.
    Blocked,
}

impl ZhangStatus {
    /// The snake-case name written to run.json.
    pub fn as_str(&self) -> &'static str {
        match self {
            ZhangStatus::Tracking => "tracking",
            ZhangStatus::Holding => "holding",
            ZhangStatus::Blocked => "blocked",
        }
    }
}

/// Errors of the decentralized layer (bad input; never a planning failure, which is a
/// [`ZhangStatus`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZhangError {
    /// The formation model rejected a vector.
    #[error("formation model: {0}")]
    Formation(#[from] FormationError),
    /// The scenario's obstacles could not be read.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The global plan has no path.
    #[error("global plan unusable: {0}")]
    Plan(String),
}

/// One horizon of the decentralized layer.
#[derive(Debug, Clone)]
pub struct ZhangHorizon {
    /// How it ended.
    pub status: ZhangStatus,
    /// The plan (states every `Tc`, the current one first); `Failed` with the current
    /// state held where `status` is `Blocked`.
    pub solution: HorizonSolution,
}

/// The decentralized layer of one run: the timed object path, the robots' models and the
/// static world.
#[derive(Debug, Clone)]
pub struct ZhangPlanner {
    model: FormationModel,
    grasps: Vec<GraspConfig>,
    boxes: Vec<JointBox>,
    nominal: Vec<[f64; 3]>,
    /// Path poses (headings unwrapped) and the path time at each (s).
    poses: Vec<[f64; 3]>,
    times: Vec<f64>,
    tau: f64,
    static_obstacles: Vec<ConvexPolygon>,
    bounds: [f64; 4],
    d_safe: f64,
    d_safe_dyn: f64,
    speed: f64,
    turn_rate: f64,
    lo: [f64; 6],
    hi: [f64; 6],
    horizon_steps: usize,
    step_s: f64,
    previous: Option<HorizonSolution>,
}

impl ZhangPlanner {
    /// The layer of `scenario` following `plan`'s path (the centralized layer's, from
    /// [`super::zhang_path::plan`]) with the arm joints of its start node as the nominal
    /// ones.
    pub fn new(scenario: &Scenario, plan: &GlobalPlan) -> Result<Self, ZhangError> {
        let model = FormationModel::new(&scenario.team)?;
        let start = plan
            .path
            .first()
            .and_then(|&k| plan.nodes.get(k))
            .ok_or_else(|| ZhangError::Plan("the plan has no path".into()))?;
        let nominal: Vec<[f64; 3]> = start.robots.iter().map(|r| [r[3], r[4], r[5]]).collect();
        if nominal.len() != model.n_robots() || scenario.team.object.grasps.len() != nominal.len() {
            return Err(ZhangError::Plan(format!(
                "the start node has {} robots, the team {}",
                nominal.len(),
                model.n_robots()
            )));
        }
        let x = model.formation_from_object_pose(start.object, &nominal)?;
        let reach = crate::formation::extent::disc_radius(&model, &x, 0.0)?;
        let (lo, hi) = scenario.team.robot.input_bounds();
        let base_speed = lo[0].abs().min(hi[0]).min(lo[1].abs()).min(hi[1]);
        let speed = scenario.planner.operating_speed_mps;
        // the bases' speed budget: the object's speed plus the turn at the disc radius
        let turn_rate = ((INPUT_MARGIN * base_speed - SPEED_FACTOR * speed) / reach.max(1e-3))
            .min(0.5 * lo[2].abs().min(hi[2]))
            .max(1e-3);
        let mut planner = Self {
            grasps: scenario.team.object.grasps.clone(),
            boxes: model.admissible_boxes().to_vec(),
            nominal,
            poses: Vec::new(),
            times: Vec::new(),
            tau: 0.0,
            static_obstacles: scenario.obstacle_polygons()?,
            bounds: scenario.world.bounds,
            d_safe: scenario.planner.d_safe_m,
            d_safe_dyn: scenario.planner.d_safe_dyn_m,
            speed,
            turn_rate,
            lo,
            hi,
            horizon_steps: scenario.nmpc.steps(scenario.planner.step_s),
            step_s: scenario.planner.step_s,
            previous: None,
            model,
        };
        planner.follow(plan)?;
        Ok(planner)
    }

    /// Follows `plan`'s path from its first node, timed at `v_op` and the turn rate.
    pub fn follow(&mut self, plan: &GlobalPlan) -> Result<(), ZhangError> {
        let mut poses: Vec<[f64; 3]> = Vec::new();
        for p in plan
            .path
            .iter()
            .filter_map(|&k| plan.nodes.get(k).map(|n| n.object))
        {
            let pose = match poses.last() {
                Some(q) => [p[0], p[1], q[2] + wrap(p[2] - q[2])],
                None => p,
            };
            poses.push(pose);
        }
        if poses.is_empty() {
            return Err(ZhangError::Plan("the plan has no path".into()));
        }
        let mut times = vec![0.0];
        for w in poses.windows(2) {
            let d = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) / self.speed;
            let r = (w[1][2] - w[0][2]).abs() / self.turn_rate;
            times.push(times.last().copied().unwrap_or(0.0) + d.max(r));
        }
        self.poses = poses;
        self.times = times;
        self.tau = 0.0;
        Ok(())
    }

    /// The object's fastest turn (rad/s): what the bases' speed limit leaves beyond the
    /// object's speed at the formation's disc radius.
    pub fn turn_rate(&self) -> f64 {
        self.turn_rate
    }

    /// Duration of the timed path (s).
    pub fn duration_s(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The timed path's pose at path time `tau` (held at the ends).
    pub fn pose_at(&self, tau: f64) -> [f64; 3] {
        let last = self.poses.len() - 1;
        if tau <= 0.0 || last == 0 {
            return self.poses[0];
        }
        let k = self.times.partition_point(|&s| s <= tau);
        if k > last {
            return self.poses[last];
        }
        let (a, b) = (self.poses[k - 1], self.poses[k]);
        let span = (self.times[k] - self.times[k - 1]).max(1e-12);
        let f = ((tau - self.times[k - 1]) / span).clamp(0.0, 1.0);
        [
            a[0] + f * (b[0] - a[0]),
            a[1] + f * (b[1] - a[1]),
            a[2] + f * (b[2] - a[2]),
        ]
    }

    /// The last usable plan.
    pub fn previous(&self) -> Option<&HorizonSolution> {
        self.previous.as_ref()
    }

    /// Drops the last plan: the executed motion has left it (an evasion or a stop).
    pub fn forget_plan(&mut self) {
        self.previous = None;
    }

    fn horizon_s(&self) -> f64 {
        self.horizon_steps as f64 * self.step_s
    }

    /// The path time nearest to the object pose `p` within `Th` of the last one.
    fn progress(&self, p: [f64; 3]) -> f64 {
        let h = self.horizon_s();
        let (a, b) = (
            (self.tau - h).max(0.0),
            (self.tau + h).min(self.duration_s()),
        );
        let n = ((b - a) / (0.5 * self.step_s)).ceil().max(1.0) as usize;
        let r = self.model.r_obj();
        (0..=n)
            .map(|k| a + (b - a) * k as f64 / n as f64)
            .map(|s| {
                let q = self.pose_at(s);
                let d = (q[0] - p[0])
                    .hypot(q[1] - p[1])
                    .hypot(r * wrap(q[2] - p[2]));
                (s, d)
            })
            .min_by(|x, y| x.1.total_cmp(&y.1).then(y.0.total_cmp(&x.0)))
            .map_or(self.tau, |(s, _)| s)
    }

    /// Robot `i`'s states `[x, y, phi, q1, q2, q3]` holding its grasp on the object at
    /// `pose` with the joints `q` (Eqn. gpco).
    fn robot_states(&self, pose: [f64; 3], i: usize, q: [f64; 3]) -> [f64; 6] {
        let g = &self.grasps[i];
        let (s, c) = pose[2].sin_cos();
        let ee = [
            pose[0] + c * g.point[0] - s * g.point[1],
            pose[1] + s * g.point[0] + c * g.point[1],
        ];
        let b = pose[2] + g.angle - q[2];
        [
            ee[0] + q[1] * b.cos(),
            ee[1] + q[1] * b.sin(),
            pose[2] + g.angle + std::f64::consts::PI - q[0] - q[2],
            q[0],
            q[1],
            q[2],
        ]
    }

    /// The static clearance of a circle (m): to the obstacles in `near` and the bounds.
    fn static_clearance(&self, near: &[usize], centre: [f64; 2], radius: f64) -> f64 {
        let [x0, y0, x1, y1] = self.bounds;
        let mut d = (centre[0] - x0)
            .min(x1 - centre[0])
            .min(centre[1] - y0)
            .min(y1 - centre[1]);
        for &k in near {
            let o = &self.static_obstacles[k];
            let s = if o.contains(centre, 0.0) {
                let q = o.closest_boundary_point(centre);
                -(q[0] - centre[0]).hypot(q[1] - centre[1])
            } else {
                o.distance_to_point(centre)
            };
            d = d.min(s);
        }
        d - radius
    }

    /// The clearance of a circle from the moving obstacles `at` (m), `INFINITY` without.
    fn dynamic_clearance(at: &[ObstacleEstimate], centre: [f64; 2], radius: f64) -> f64 {
        at.iter()
            .map(|o| (o.position[0] - centre[0]).hypot(o.position[1] - centre[1]) - o.radius)
            .fold(f64::INFINITY, f64::min)
            - radius
    }

    /// Robot `i`'s best joints at the object pose `pose` from the previous states `prev`,
    /// with the moving obstacles `at`; `None` where no candidate keeps every clearance and
    /// input limit.
    fn resolve(
        &self,
        x: &mut [f64],
        i: usize,
        pose: [f64; 3],
        prev: [f64; 6],
        near: &[usize],
        at: &[ObstacleEstimate],
    ) -> Result<Option<[f64; 6]>, ZhangError> {
        let l = self.model.layout();
        let b = self.boxes[i];
        let (blo, bhi) = b.bounds();
        let rates = [
            self.lo[3].abs().min(self.hi[3]),
            self.lo[4].abs().min(self.hi[4]),
            self.lo[5].abs().min(self.hi[5]),
        ];
        let tc = self.step_s;
        let mut best: Option<(f64, [f64; 6])> = None;
        for f1 in STEP_FRACTIONS {
            for f2 in STEP_FRACTIONS {
                for f3 in STEP_FRACTIONS {
                    let q = [
                        prev[3] + f1 * rates[0] * tc,
                        prev[4] + f2 * rates[1] * tc,
                        prev[5] + f3 * rates[2] * tc,
                    ];
                    if (0..3).any(|j| q[j] < blo[j] - 1e-9 || q[j] > bhi[j] + 1e-9) {
                        continue;
                    }
                    let s = self.robot_states(pose, i, q);
                    let inputs_ok = (0..6).all(|j| {
                        let u = (s[j] - prev[j]) / tc;
                        u >= INPUT_MARGIN * self.lo[j] && u <= INPUT_MARGIN * self.hi[j]
                    });
                    if !inputs_ok {
                        continue;
                    }
                    x[l.robot(i)..l.robot(i) + 6].copy_from_slice(&s);
                    let mut shortfall = 0.0;
                    let mut clear = true;
                    for c in [self.model.base_circle(x, i)?, self.model.arm_circle(x, i)?] {
                        let ds = self.static_clearance(near, c.centre, c.radius);
                        let dd = Self::dynamic_clearance(at, c.centre, c.radius);
                        clear &= ds >= self.d_safe && dd >= self.d_safe_dyn;
                        shortfall += (self.d_safe_dyn + AVOIDANCE_BUFFER_M - dd).max(0.0).powi(2);
                    }
                    if !clear {
                        continue;
                    }
                    let deviation: f64 = (0..3)
                        .map(|j| {
                            ((q[j] - self.nominal[i][j]) / (bhi[j] - blo[j]).max(1e-6)).powi(2)
                        })
                        .sum();
                    let cost = deviation + AVOIDANCE_WEIGHT * shortfall;
                    if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                        best = Some((cost, s));
                    }
                }
            }
        }
        Ok(best.map(|(_, s)| s))
    }

    /// The formation at the object pose `pose` with every robot resolved from `prev`
    /// (the configuration of the previous step); `None` where a robot or the object circle
    /// is not clear.
    fn step(
        &self,
        prev: &[f64],
        pose: [f64; 3],
        near: &[usize],
        at: &[ObstacleEstimate],
    ) -> Result<Option<Vec<f64>>, ZhangError> {
        let l = self.model.layout();
        let mut x = prev.to_vec();
        x[l.px()] = pose[0];
        x[l.py()] = pose[1];
        x[l.psi()] = pose[2];
        let o = self.model.object_circle(&x)?;
        if self.static_clearance(near, o.centre, o.radius) < self.d_safe
            || Self::dynamic_clearance(at, o.centre, o.radius) < self.d_safe_dyn
        {
            return Ok(None);
        }
        for i in 0..self.model.n_robots() {
            let before = l
                .robot_states(prev, i)
                .ok_or_else(|| ZhangError::Plan("configuration too short".into()))?;
            match self.resolve(&mut x, i, pose, before, near, at)? {
                Some(s) => x[l.robot(i)..l.robot(i) + 6].copy_from_slice(&s),
                None => return Ok(None),
            }
        }
        Ok(Some(x))
    }

    /// Plans the horizon starting at `t` (s) from the formation `x0` among the moving
    /// obstacles `estimates`.
    pub fn plan(
        &mut self,
        t: f64,
        x0: &[f64],
        estimates: &[ObstacleEstimate],
    ) -> Result<ZhangHorizon, ZhangError> {
        let started = Instant::now();
        self.model.check_grasp(x0, f64::INFINITY)?;
        let l = self.model.layout();
        let p0 = [x0[l.px()], x0[l.py()], x0[l.psi()]];
        self.tau = self.progress(p0);
        let tc = self.step_s;
        let nh = self.horizon_steps;
        // the obstacles within reach of the object over the horizon
        let x_start = self.model.formation_from_object_pose(p0, &self.nominal)?;
        let reach = crate::formation::extent::disc_radius(&self.model, &x_start, 0.0)?
            + SPEED_FACTOR * self.speed * self.horizon_s()
            + self.d_safe
            + AVOIDANCE_BUFFER_M
            + 0.5;
        let near: Vec<usize> = (0..self.static_obstacles.len())
            .filter(|&k| self.static_obstacles[k].distance_to_point([p0[0], p0[1]]) <= reach)
            .collect();
        let mut states = vec![x0.to_vec()];
        let mut pose = p0;
        let mut status = ZhangStatus::Tracking;
        for k in 1..=nh {
            let at: Vec<ObstacleEstimate> =
                estimates.iter().map(|o| o.after(k as f64 * tc)).collect();
            let prev = states[k - 1].clone();
            let mut next = None;
            if status == ZhangStatus::Tracking {
                let target = self.pose_at(self.tau + k as f64 * tc);
                let (dx, dy) = (target[0] - pose[0], target[1] - pose[1]);
                let d = dx.hypot(dy);
                let f = if d > 0.0 {
                    (SPEED_FACTOR * self.speed * tc / d).min(1.0)
                } else {
                    0.0
                };
                let dpsi =
                    wrap(target[2] - pose[2]).clamp(-self.turn_rate * tc, self.turn_rate * tc);
                let moved = [pose[0] + f * dx, pose[1] + f * dy, pose[2] + dpsi];
                next = self.step(&prev, moved, &near, &at)?.map(|x| (x, moved));
                if next.is_none() {
                    status = ZhangStatus::Holding;
                }
            }
            if next.is_none() {
                next = self.step(&prev, pose, &near, &at)?.map(|x| (x, pose));
            }
            match next {
                Some((x, p)) => {
                    pose = p;
                    states.push(x);
                }
                None => {
                    status = ZhangStatus::Blocked;
                    break;
                }
            }
        }
        if status == ZhangStatus::Blocked {
            states = vec![x0.to_vec(); nh + 1];
        }
        let n = self.model.n_robots();
        let controls = states
            .windows(2)
            .map(|w| {
                let mut u = Vec::with_capacity(6 * n);
                for i in 0..n {
                    for j in 0..6 {
                        u.push((w[1][l.robot(i) + j] - w[0][l.robot(i) + j]) / tc);
                    }
                }
                u
            })
            .collect();
        let solved = status != ZhangStatus::Blocked;
        let solution =
            super::baseline_solution(t, solved, states, controls, started.elapsed().as_secs_f64());
        if solved {
            self.previous = Some(solution.clone());
        }
        Ok(ZhangHorizon { status, solution })
    }
}
