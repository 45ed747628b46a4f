//! The local planner of Alonso-Mora, Baker and Rus (2017), "Multi-robot formation control
//! and object transport in dynamic environments via constrained optimization" (IJRR), as
//! the paper's "Comparative Analysis" uses it: at every replanning
//!
//! 1. the largest obstacle-free convex region around the formation in position-time space
//!    over the horizon `[t, t + Th]` ([`position_time::inflate`] from the formation's
//!    object centre now): static obstacles extruded in time, moving obstacles as the
//!    volumes they sweep at their estimated constant velocity;
//! 2. **no region holds the current formation** (a circle of it, with its clearance, lies
//!    outside at `tau = 0`): the horizon fails, [`AlonsoMoraStatus::NoRegion`];
//! 3. the formation's target pose `(x, y, psi)` at `t + Th` is optimised toward the next
//!    waypoint of the global path, such that every circle of the formation (bases, arms,
//!    object, [`FormationModel::base_circle`] and the others; `d_safe` beyond them, and
//!    `d_safe,dyn` from the moving obstacles) lies in the region at `tau = s Th`, and the
//!    target is no further than `v_op Th` away: for each of a few fixed rotations a
//!    Clarabel QP in the translation. The formation's shape (the arm joints) is kept;
//! 4. the team follows the straight motion from the current pose to the target in `Th`
//!    (every `Tc` step is checked against the region: convexity makes a translation
//!    safe, a rotation is kept only where the steps stay inside); no such target is
//!    [`AlonsoMoraStatus::NoFormation`].
//!
//! A failed horizon gets the simulator's fallback (the tail of the last plan, a stop or an
//! evasion), as mmr's own failed horizons do.

use super::position_time::{self, csc, solve, Halfspace3, Point3, Region, RegionError3};
use crate::formation::{Circle, FormationError, FormationModel};
use crate::geometry::Point2;
use crate::global_plan::GlobalPlan;
use crate::nmpc::{HorizonSolution, ObstacleEstimate};
use crate::scenario::Scenario;
use clarabel::solver::SupportedConeT;
use serde::Serialize;
use std::time::Instant;

/// Vertices of the regular polygon that circumscribes a moving obstacle's circle.
pub const OBSTACLE_POLYGON_SIDES: usize = 16;
/// The target rotations tried (rad), smallest first; the pure translation first.
pub const ROTATIONS_RAD: [f64; 7] = [0.0, 0.05, -0.05, 0.15, -0.15, 0.3, -0.3];
/// A path node within this distance of the object centre is passed (m): the next one is
/// the waypoint.
pub const WAYPOINT_REACHED_M: f64 = 0.3;
/// Weight of the rotation toward the waypoint's heading against the squared distance
/// to it (m^2 / rad^2).
pub const HEADING_WEIGHT: f64 = 0.1;
/// IRIS iterations at most per region.
pub const MAX_IRIS_ITERATIONS: usize = 6;
/// IRIS stops when the ellipsoid's volume grows by less than this fraction.
pub const IRIS_VOLUME_TOLERANCE: f64 = 0.02;
/// Radius of the seed ball (m).
pub const SEED_RADIUS_M: f64 = 0.02;
/// Tolerance of the containment tests (m).
pub const CONTAINMENT_TOLERANCE_M: f64 = 1e-6;

/// How a horizon of the baseline ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AlonsoMoraStatus {
    /// A region holds the formation now and a target pose in it at the horizon's end.
    Solved,
    /// The position-time region does not hold the current formation (a moving obstacle's
    /// swept volume or a static obstacle cuts it): the paper's failure.
    NoRegion,
    /// The region holds the current formation but no target pose within reach.
    NoFormation,
}

impl AlonsoMoraStatus {
    /// The snake-case name written to run.json.
    pub fn as_str(&self) -> &'static str {
        match self {
            AlonsoMoraStatus::Solved => "solved",
            AlonsoMoraStatus::NoRegion => "no_region",
            AlonsoMoraStatus::NoFormation => "no_formation",
        }
    }
}

/// Errors of the baseline (bad input or solver trouble; never a planning failure, which
/// is an [`AlonsoMoraStatus`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AlonsoMoraError {
    /// The formation model rejected a vector.
    #[error("formation model: {0}")]
    Formation(#[from] FormationError),
    /// A region or target subproblem was not solved.
    #[error(transparent)]
    Region(#[from] RegionError3),
    /// The scenario's obstacles could not be read.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The global plan has no path.
    #[error("global plan unusable: {0}")]
    Plan(String),
}

/// One horizon of the baseline.
#[derive(Debug, Clone)]
pub struct AlonsoMoraHorizon {
    /// How it ended.
    pub status: AlonsoMoraStatus,
    /// The position-time region (coordinates `(x, y, v_op (t' - t))`).
    pub region: Region,
    /// The plan (states every `Tc`, the current one first), as the simulator executes it;
    /// `Failed` with the current state held where `status` is not `Solved`.
    pub solution: HorizonSolution,
}

/// The baseline planner of one run: its static world, settings and path progress.
#[derive(Debug, Clone)]
pub struct AlonsoMoraPlanner {
    model: FormationModel,
    waypoints: Vec<[f64; 3]>,
    next: usize,
    static_obstacles: Vec<Vec<Point2>>,
    bounds: [f64; 4],
    d_safe: f64,
    d_safe_dyn: f64,
    speed: f64,
    horizon_steps: usize,
    step_s: f64,
    previous: Option<HorizonSolution>,
}

impl AlonsoMoraPlanner {
    /// The planner of `scenario` following `plan`'s path.
    pub fn new(scenario: &Scenario, plan: &GlobalPlan) -> Result<Self, AlonsoMoraError> {
        let model = FormationModel::new(&scenario.team)?;
        let static_obstacles = scenario
            .obstacle_polygons()?
            .iter()
            .map(|o| o.vertices().to_vec())
            .collect();
        let tc = scenario.planner.step_s;
        let mut planner = Self {
            model,
            waypoints: Vec::new(),
            next: 0,
            static_obstacles,
            bounds: scenario.world.bounds,
            d_safe: scenario.planner.d_safe_m,
            d_safe_dyn: scenario.planner.d_safe_dyn_m,
            speed: scenario.planner.operating_speed_mps,
            horizon_steps: scenario.nmpc.steps(tc),
            step_s: tc,
            previous: None,
        };
        planner.follow(plan)?;
        Ok(planner)
    }

    /// Follows a new global plan (a replanning) from its first node.
    pub fn follow(&mut self, plan: &GlobalPlan) -> Result<(), AlonsoMoraError> {
        let waypoints: Vec<[f64; 3]> = plan
            .path
            .iter()
            .filter_map(|&k| plan.nodes.get(k).map(|n| n.object))
            .collect();
        if waypoints.is_empty() {
            return Err(AlonsoMoraError::Plan("the plan has no path".into()));
        }
        self.waypoints = waypoints;
        self.next = 0;
        Ok(())
    }

    /// The last usable plan.
    pub fn previous(&self) -> Option<&HorizonSolution> {
        self.previous.as_ref()
    }

    /// Drops the last plan: the executed motion has left it (an evasion or a stop).
    pub fn forget_plan(&mut self) {
        self.previous = None;
    }

    /// The horizon length `Th` (s).
    pub fn horizon_s(&self) -> f64 {
        self.horizon_steps as f64 * self.step_s
    }

    /// The obstacles in position-time space `(x, y, v_op t')`, `t'` from now: the static
    /// polygons extruded over the horizon, every moving one as its swept prism (its circle,
    /// inflated by `d_safe,dyn - d_safe`, circumscribed by a regular polygon).
    pub fn obstacles(&self, estimates: &[ObstacleEstimate]) -> Vec<Vec<Point3>> {
        let top = self.speed * self.horizon_s();
        let mut out: Vec<Vec<Point3>> = self
            .static_obstacles
            .iter()
            .map(|o| {
                o.iter()
                    .flat_map(|p| [[p[0], p[1], 0.0], [p[0], p[1], top]])
                    .collect()
            })
            .collect();
        let sides = OBSTACLE_POLYGON_SIDES;
        let half = std::f64::consts::PI / sides as f64;
        for o in estimates {
            let r = (o.radius + (self.d_safe_dyn - self.d_safe).max(0.0)) / half.cos();
            let end = o.after(self.horizon_s()).position;
            let mut v = Vec::with_capacity(2 * sides);
            for k in 0..sides {
                let a = 2.0 * half * k as f64;
                let (dx, dy) = (r * a.cos(), r * a.sin());
                v.push([o.position[0] + dx, o.position[1] + dy, 0.0]);
                v.push([end[0] + dx, end[1] + dy, top]);
            }
            out.push(v);
        }
        out
    }

    /// The world bounds `[xmin, ymin, xmax, ymax]` (m) its regions are closed by.
    pub fn world_bounds(&self) -> [f64; 4] {
        self.bounds
    }

    /// The planes of the world bounds and of `0 <= tau <= v_op Th`.
    fn bounds(&self) -> Vec<Halfspace3> {
        let [x0, y0, x1, y1] = self.bounds;
        let top = self.speed * self.horizon_s();
        [
            ([1.0, 0.0, 0.0], x1),
            ([-1.0, 0.0, 0.0], -x0),
            ([0.0, 1.0, 0.0], y1),
            ([0.0, -1.0, 0.0], -y0),
            ([0.0, 0.0, 1.0], top),
            ([0.0, 0.0, -1.0], 0.0),
        ]
        .into_iter()
        .filter_map(|(n, b)| Halfspace3::new(n, b))
        .collect()
    }

    /// The formation's circles at `x`, each with the static clearance `d_safe` added.
    pub fn circles(&self, x: &[f64]) -> Result<Vec<Circle>, AlonsoMoraError> {
        let n = self.model.n_robots();
        let mut circles = Vec::with_capacity(2 * n + 1);
        for i in 0..n {
            circles.push(self.model.base_circle(x, i)?);
            circles.push(self.model.arm_circle(x, i)?);
        }
        circles.push(self.model.object_circle(x)?);
        for c in &mut circles {
            c.radius += self.d_safe;
        }
        Ok(circles)
    }

    /// The formation `x0` moved rigidly: its object centre by `dp` (m), every part turned
    /// by `dpsi` (rad) about the object centre (the grasp is kept exactly).
    pub fn moved(&self, x0: &[f64], dp: Point2, dpsi: f64) -> Vec<f64> {
        let l = self.model.layout();
        let mut x = x0.to_vec();
        let (px, py) = (x0[l.px()], x0[l.py()]);
        let (s, c) = dpsi.sin_cos();
        x[l.px()] = px + dp[0];
        x[l.py()] = py + dp[1];
        x[l.psi()] = x0[l.psi()] + dpsi;
        for i in 0..self.model.n_robots() {
            let (rx, ry) = (x0[l.x(i)] - px, x0[l.y(i)] - py);
            x[l.x(i)] = px + dp[0] + c * rx - s * ry;
            x[l.y(i)] = py + dp[1] + s * rx + c * ry;
            x[l.phi(i)] = x0[l.phi(i)] + dpsi;
        }
        x
    }

    /// The waypoint: the first path node not yet within [`WAYPOINT_REACHED_M`] of the
    /// object centre (the goal last).
    fn waypoint(&mut self, p: Point2) -> [f64; 3] {
        let last = self.waypoints.len() - 1;
        while self.next < last {
            let w = self.waypoints[self.next];
            if (w[0] - p[0]).hypot(w[1] - p[1]) < WAYPOINT_REACHED_M {
                self.next += 1;
            } else {
                break;
            }
        }
        self.waypoints[self.next]
    }

    /// Plans the horizon starting at `t` (s) from the formation `x0` among the moving
    /// obstacles `estimates`.
    pub fn plan(
        &mut self,
        t: f64,
        x0: &[f64],
        estimates: &[ObstacleEstimate],
    ) -> Result<AlonsoMoraHorizon, AlonsoMoraError> {
        let started = Instant::now();
        self.model.check_grasp(x0, f64::INFINITY)?;
        let l = self.model.layout();
        let p0 = [x0[l.px()], x0[l.py()]];
        let waypoint = self.waypoint(p0);
        let top = self.speed * self.horizon_s();
        let inflation = position_time::inflate(
            [p0[0], p0[1], SEED_RADIUS_M.min(0.5 * top)],
            SEED_RADIUS_M.min(0.5 * top),
            &self.bounds(),
            &self.obstacles(estimates),
            MAX_IRIS_ITERATIONS,
            IRIS_VOLUME_TOLERANCE,
        )?;
        let region = inflation.region;
        let now = self.circles(x0)?;
        let holds = !inflation.seed_in_obstacle
            && now
                .iter()
                .all(|c| region.disc_slack(c.centre, c.radius, 0.0) >= -CONTAINMENT_TOLERANCE_M);
        let mut best: Option<(f64, Vec<Vec<f64>>)> = None;
        if holds {
            let reach = self.speed * self.horizon_s();
            let dpsi_max = wrap(waypoint[2] - x0[l.psi()]);
            for &dpsi in &ROTATIONS_RAD {
                if dpsi != 0.0
                    && (dpsi.signum() != dpsi_max.signum() || dpsi.abs() > dpsi_max.abs() + 1e-9)
                {
                    continue;
                }
                let Some(target) = self.target(&region, &now, p0, dpsi, waypoint, reach, top)?
                else {
                    continue;
                };
                let states = self.motion(x0, [target[0] - p0[0], target[1] - p0[1]], dpsi);
                if !self.inside(&region, &states)? {
                    continue;
                }
                let cost = (target[0] - waypoint[0]).powi(2)
                    + (target[1] - waypoint[1]).powi(2)
                    + HEADING_WEIGHT * wrap(waypoint[2] - x0[l.psi()] - dpsi).powi(2);
                if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                    best = Some((cost, states));
                }
            }
        }
        let status = match (&best, holds) {
            (Some(_), _) => AlonsoMoraStatus::Solved,
            (None, true) => AlonsoMoraStatus::NoFormation,
            (None, false) => AlonsoMoraStatus::NoRegion,
        };
        let states = match best {
            Some((_, states)) => states,
            None => vec![x0.to_vec(); self.horizon_steps + 1],
        };
        let n = self.model.n_robots();
        let controls = states
            .windows(2)
            .map(|w| {
                let mut u = Vec::with_capacity(6 * n);
                for i in 0..n {
                    for j in 0..6 {
                        u.push((w[1][l.robot(i) + j] - w[0][l.robot(i) + j]) / self.step_s);
                    }
                }
                u
            })
            .collect();
        let solved = status == AlonsoMoraStatus::Solved;
        let solution =
            super::baseline_solution(t, solved, states, controls, started.elapsed().as_secs_f64());
        if solved {
            self.previous = Some(solution.clone());
        }
        Ok(AlonsoMoraHorizon {
            status,
            region,
            solution,
        })
    }

    /// The object centre at the horizon's end closest to `waypoint` such that the
    /// circles `now` turned by `dpsi` about `p0` and moved there lie in `region` at
    /// `tau = top`, within `reach` of `p0`; `None` where there is none.
    #[allow(clippy::too_many_arguments)]
    fn target(
        &self,
        region: &Region,
        now: &[Circle],
        p0: Point2,
        dpsi: f64,
        waypoint: [f64; 3],
        reach: f64,
        top: f64,
    ) -> Result<Option<Point2>, AlonsoMoraError> {
        let (s, c) = dpsi.sin_cos();
        // variables: the translation d (2); circle centre c_i' = p0 + R r_i + d
        let mut t = Vec::new();
        let mut b = Vec::new();
        for circle in now {
            let r = [circle.centre[0] - p0[0], circle.centre[1] - p0[1]];
            let centre = [p0[0] + c * r[0] - s * r[1], p0[1] + s * r[0] + c * r[1]];
            for h in &region.halfspaces {
                let row = b.len();
                t.push((row, 0, h.normal[0]));
                t.push((row, 1, h.normal[1]));
                b.push(
                    h.offset
                        - h.normal[0] * centre[0]
                        - h.normal[1] * centre[1]
                        - h.normal[2] * top
                        - h.normal[0].hypot(h.normal[1]) * circle.radius,
                );
            }
        }
        let m = b.len();
        // |d| <= reach: (reach, d) in SOC(3)
        t.push((m + 1, 0, -1.0));
        t.push((m + 2, 1, -1.0));
        b.extend([reach, 0.0, 0.0]);
        let a = csc(m + 3, 2, t);
        let p = csc(2, 2, vec![(0, 0, 2.0), (1, 1, 2.0)]);
        let q = [-2.0 * (waypoint[0] - p0[0]), -2.0 * (waypoint[1] - p0[1])];
        let cones = [
            SupportedConeT::NonnegativeConeT(m),
            SupportedConeT::SecondOrderConeT(3),
        ];
        Ok(solve("target pose", &p, &q, &a, &b, &cones)?.map(|d| [p0[0] + d[0], p0[1] + d[1]]))
    }

    /// The states every `Tc` of the straight motion by `dp` and `dpsi` over the horizon.
    fn motion(&self, x0: &[f64], dp: Point2, dpsi: f64) -> Vec<Vec<f64>> {
        let nh = self.horizon_steps;
        (0..=nh)
            .map(|k| {
                let f = k as f64 / nh as f64;
                self.moved(x0, [f * dp[0], f * dp[1]], f * dpsi)
            })
            .collect()
    }

    /// Whether every circle of every state lies in `region` at its time.
    pub fn inside(&self, region: &Region, states: &[Vec<f64>]) -> Result<bool, AlonsoMoraError> {
        for (k, x) in states.iter().enumerate() {
            let tau = self.speed * k as f64 * self.step_s;
            for c in self.circles(x)? {
                if region.disc_slack(c.centre, c.radius, tau) < -1e-4 {
                    return Ok(false);
                }
            }
        }
        Ok(true)
    }
}

fn wrap(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    a - two_pi * ((a + std::f64::consts::PI) / two_pi).floor()
}
