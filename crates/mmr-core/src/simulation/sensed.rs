//! The sensing hook of the simulator: a scenario's `sensing:` model (measurement noise,
//! command delay; [`SensingSettings`]) between the true team and the planner, with the
//! estimation the hardware runner (`mmr.adapters.Runner`) uses on real robots:
//!
//! * **Measurement**: at every control period `Tc` the true robot states plus Gaussian
//!   noise (`noise_m` on `x`, `y`, `q2`; `noise_rad` on `phi`, `q1`, `q3`) are fused by a
//!   [`FormationFilter`] whose process model is the commands sent, with one hypothesis
//!   per candidate delay (0 to 0.3 s in 10 ms steps): the filter measures the delay.
//! * **Settling**: before the first plan the team holds still for [`SETTLE_S`], so the
//!   first estimate averages that many measurements (time runs from `-SETTLE_S` to 0).
//! * **Delay compensation**: a horizon is planned from the state predicted, with the
//!   commands already sent, at the time its first command takes effect (`t + delay`),
//!   projected onto the grasp constraints ([`GraspProjection`]); the obstacle estimates
//!   are advanced by the delay at their velocity.
//! * **Formation feedback**: each period's rates are the plan's plus a correction of the
//!   predicted state toward the plan's state ([`feedback_rates`], time constant
//!   [`FEEDBACK_TAU_S`] or `Tc` if longer), within the rate limits. The deadband is
//!   [`FEEDBACK_DEADBAND`] times the part of the prediction's standard deviation that
//!   more measurements would still resolve (`sqrt(var - steady)`,
//!   [`FormationFilter::steady_state_variance`]): wide while the estimate is young, zero
//!   once it has settled.
//! * **Plant**: the world-frame rates become body twists at the *estimated* heading (as
//!   a real base is commanded); the true bases move exactly under those twists from their
//!   *true* headings, the arms integrate the joint rates, each command taking effect
//!   `delay_s` after it was sent. The object pose is the one fitted to the true end
//!   effectors ([`GraspProjection::object_pose`]), so the recorded grasp residual is the
//!   true grasp error and the collision checks are of the true shapes.

use super::{CollisionChecker, Margins, SimulationError};
use crate::estimation::{feedback_rates, FilterSettings, FormationFilter, GraspProjection};
use crate::formation::arm::wrap_pi;
use crate::formation::FormationModel;
use crate::nmpc::ObstacleEstimate;
use crate::scenario::{Scenario, SensingSettings};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use std::f64::consts::PI;

/// How long the team holds still before the first plan (s), as the runner's
/// `RunnerConfig.settle_s`.
pub const SETTLE_S: f64 = 1.0;
/// Time constant of the formation feedback (s), as the runner's
/// `RunnerConfig.feedback_tau_s` (raised to `Tc` where that is longer).
pub const FEEDBACK_TAU_S: f64 = 0.3;
/// The feedback leaves uncorrected the part of each error within this many times the
/// still resolvable standard deviation of the prediction (`RunnerConfig.feedback_deadband`).
pub const FEEDBACK_DEADBAND: f64 = 2.0;
/// Process noise of the filter per square-root second (m/sqrt(s), rad/sqrt(s)), as the
/// runner's `RunnerConfig.process_std`.
pub const PROCESS_STD: f64 = 3e-4;
/// Smallest measurement standard deviation given to the filter (m, rad): a noiseless
/// sensor is modelled as a very good one.
pub const MIN_MEASUREMENT_STD: f64 = 1e-4;
/// Discount per measurement of the delay hypotheses' scores.
const FORGETTING: f64 = 0.99;

/// The estimated team at one control tick.
#[derive(Debug, Clone)]
struct Tick {
    t: f64,
    /// Predicted robot states at `t + delay` and their standard deviations.
    mean: Vec<[f64; 6]>,
    std: Vec<[f64; 6]>,
}

/// What one control period did: the world-frame rates sent per robot, the true
/// configuration at its end and the margins over it.
type Executed = (Vec<[f64; 6]>, Vec<f64>, Margins);

/// The true team, its sensors and its estimator (see the module docs).
#[derive(Debug, Clone)]
pub(super) struct SensedPlant {
    noise: [f64; 6],
    delay: f64,
    rng: ChaCha8Rng,
    filter: FormationFilter,
    projection: GraspProjection,
    /// True robot states.
    robots: Vec<[f64; 6]>,
    /// The object yaw of the last fit (rad), to keep it continuous.
    psi: f64,
    /// Commands in flight: activation time, per robot `[vx_b, vy_b, omega, q1dot, q2dot, q3dot]`.
    pending: VecDeque<(f64, Vec<[f64; 6]>)>,
    /// The command in effect (same rows).
    active: Vec<[f64; 6]>,
    tick: Option<Tick>,
    /// The yaw of the last planning state (rad).
    plan_psi: f64,
    tc: f64,
    tau: f64,
    lower: [f64; 6],
    upper: [f64; 6],
}

fn sinc_half(omega: f64, dt: f64) -> f64 {
    let a = 0.5 * omega * dt;
    if a.abs() < 1e-9 {
        1.0
    } else {
        a.sin() / a
    }
}

/// Body twist `[vx_b, vy_b, omega]` that moves a base at heading `phi` (rad) by the
/// world-frame velocity `v` `[vx, vy, omega]` (m/s, rad/s) held for `dt` (s), exactly.
fn world_to_body(v: &[f64], phi: f64, dt: f64) -> [f64; 3] {
    let heading = phi + 0.5 * v[2] * dt;
    let (s, c) = heading.sin_cos();
    let k = 1.0 / sinc_half(v[2], dt);
    [k * (c * v[0] + s * v[1]), k * (-s * v[0] + c * v[1]), v[2]]
}

/// Moves base pose `p` `[x, y, phi]` under the constant body twist `b` for `dt` (s).
fn integrate_twist(p: &mut [f64; 6], b: &[f64; 6], dt: f64) {
    let heading = p[2] + 0.5 * b[2] * dt;
    let (s, c) = heading.sin_cos();
    let k = dt * sinc_half(b[2], dt);
    p[0] += k * (c * b[0] - s * b[1]);
    p[1] += k * (s * b[0] + c * b[1]);
    p[2] += b[2] * dt;
    for j in 3..6 {
        p[j] += b[j] * dt;
    }
}

/// A standard normal draw (Box-Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

impl SensedPlant {
    /// The plant of `scenario`'s sensing model with the team at configuration `start`
    /// (after settling: the filter has fused `SETTLE_S / Tc` measurements of the still
    /// team); `None` for an ideal `sensing` (the simulator's own loop).
    pub(super) fn new(
        scenario: &Scenario,
        model: &FormationModel,
        start: &[f64],
    ) -> Result<Option<Self>, SimulationError> {
        let s: &SensingSettings = &scenario.sensing;
        if s.is_ideal() {
            return Ok(None);
        }
        let n = model.n_robots();
        let l = model.layout();
        let robots: Vec<[f64; 6]> = (0..n).filter_map(|i| l.robot_states(start, i)).collect();
        let noise = s.noise_std();
        let settings = FilterSettings {
            measurement_std: noise.map(|v| v.max(MIN_MEASUREMENT_STD)),
            process_std: [PROCESS_STD; 6],
            delays: (0..=30).map(|k| 0.01 * k as f64).collect(),
            forgetting: FORGETTING,
        };
        let tc = scenario.planner.step_s;
        let (lower, upper) = scenario.team.robot.input_bounds();
        let psi = l
            .object_pose(start)
            .map_or(scenario.task.start[2], |p| p[2]);
        let mut plant = SensedPlant {
            noise,
            delay: s.delay_s,
            rng: ChaCha8Rng::seed_from_u64(s.seed),
            filter: FormationFilter::new(n, settings)?,
            projection: GraspProjection::new(model),
            robots,
            psi,
            pending: VecDeque::new(),
            active: vec![[0.0; 6]; n],
            tick: None,
            plan_psi: psi,
            tc,
            tau: FEEDBACK_TAU_S.max(tc),
            lower,
            upper,
        };
        // settling: the team holds still (zero commands) while the filter averages
        let settle = (SETTLE_S / tc).round() as usize;
        for k in 0..settle {
            let t = (k as f64 - settle as f64) * tc;
            plant.measure(t)?;
            plant.filter.command(t, &vec![[0.0; 6]; n], false)?;
        }
        Ok(Some(plant))
    }

    /// The true robots plus noise, fused at `t` (once per tick), and the prediction at
    /// the time a command sent now takes effect.
    fn measure(&mut self, t: f64) -> Result<&Tick, SimulationError> {
        if self.tick.as_ref().is_none_or(|k| k.t != t) {
            let measured: Vec<[f64; 6]> = self
                .robots
                .iter()
                .map(|r| {
                    let mut m = *r;
                    for (v, s) in m.iter_mut().zip(&self.noise) {
                        if *s > 0.0 {
                            *v += s * normal(&mut self.rng);
                        }
                    }
                    m
                })
                .collect();
            self.filter.measure(t, &measured)?;
            let delay = self.filter.delay()?;
            let (mean, var) = self.filter.predict(t + delay)?;
            let std = var.iter().map(|v| v.map(f64::sqrt)).collect();
            self.tick = Some(Tick { t, mean, std });
        }
        self.tick
            .as_ref()
            .ok_or_else(|| SimulationError::Geometry("no estimate".into()))
    }

    /// The command delay the filter measures (s).
    pub(super) fn measured_delay(&self) -> Result<f64, SimulationError> {
        Ok(self.filter.delay()?)
    }

    /// The configuration a horizon starting at `t` is planned from: the estimate at
    /// `t + delay`, projected onto the grasp constraints (object yaw kept next to the
    /// previous plan's).
    pub(super) fn observe(
        &mut self,
        model: &FormationModel,
        t: f64,
    ) -> Result<Vec<f64>, SimulationError> {
        let tick = self.measure(t)?.clone();
        let mut p = self.projection.project(&tick.mean, &tick.std, None)?;
        let turns = ((self.plan_psi - p.z[2]) / (2.0 * PI)).round();
        if turns != 0.0 {
            p.z[2] += 2.0 * PI * turns;
            p.pose[2] = p.z[2];
            p.states = self.projection.expand(&p.z)?;
        }
        self.plan_psi = p.pose[2];
        Ok(configuration(model, p.pose, &p.states))
    }

    /// Obstacle estimates advanced by the measured delay at their velocity (the planner
    /// plans from the state at `t + delay`).
    pub(super) fn advance(
        &self,
        estimates: &mut [ObstacleEstimate],
    ) -> Result<(), SimulationError> {
        let delay = self.measured_delay()?;
        if delay > 0.0 {
            for e in estimates {
                e.position[0] += delay * e.velocity[0];
                e.position[1] += delay * e.velocity[1];
            }
        }
        Ok(())
    }

    /// The true configuration: the fitted object pose and the true robots.
    pub(super) fn truth(&mut self, model: &FormationModel) -> Result<Vec<f64>, SimulationError> {
        let mut pose = self.projection.object_pose(&self.robots)?;
        pose[2] = self.psi + wrap_pi(pose[2] - self.psi);
        self.psi = pose[2];
        Ok(configuration(model, pose, &self.robots))
    }

    /// One control period from `t`: the command toward the plan's step `a -> b`
    /// (configurations at `t` and `t + Tc`) with formation feedback, sent now; the true
    /// team moved to `t + Tc` under the commands in effect, its real shapes checked at
    /// `substeps` instants. Returns the world-frame rates sent (per robot), the true
    /// configuration at `t + Tc` and the margins over `[t, t + Tc]`.
    pub(super) fn execute(
        &mut self,
        model: &FormationModel,
        checker: &CollisionChecker<'_>,
        t: f64,
        a: &[f64],
        b: &[f64],
        substeps: usize,
    ) -> Result<Executed, SimulationError> {
        let n = model.n_robots();
        let l = model.layout();
        let tc = self.tc;
        let tick = self.measure(t)?.clone();
        let mut target = Vec::with_capacity(n);
        let mut feedforward = Vec::with_capacity(n);
        for i in 0..n {
            let (ra, rb) = (
                l.robot_states(a, i).unwrap_or_default(),
                l.robot_states(b, i).unwrap_or_default(),
            );
            target.push(ra);
            let mut f = [0.0; 6];
            for j in 0..6 {
                f[j] = (rb[j] - ra[j]) / tc;
            }
            feedforward.push(f);
        }
        // only what more measurements would still resolve is left uncorrected: a settled
        // estimate is corrected in full (a deadband of its whole deviation would hold a
        // drifting robot at the deadband's edge for the whole run)
        let steady = self
            .filter
            .steady_state_variance(tc, self.filter.delay()?)?;
        let deadband: Vec<[f64; 6]> = tick
            .std
            .iter()
            .map(|s| {
                let mut d = [0.0; 6];
                for c in 0..6 {
                    d[c] = FEEDBACK_DEADBAND * (s[c] * s[c] - steady[c]).max(0.0).sqrt();
                }
                d
            })
            .collect();
        let u = feedback_rates(
            &feedforward,
            &target,
            &tick.mean,
            &deadband,
            self.tau,
            &self.lower,
            &self.upper,
        )?;
        // what the robots receive: body twists at the estimated heading, joint rates
        let command: Vec<[f64; 6]> = u
            .iter()
            .zip(&tick.mean)
            .map(|(ui, pi)| {
                let bt = world_to_body(ui, pi[2], tc);
                [bt[0], bt[1], bt[2], ui[3], ui[4], ui[5]]
            })
            .collect();
        self.pending.push_back((t + self.delay, command));
        self.filter.command(t, &u, false)?;
        let x0 = self.truth(model)?;
        let mut m = checker.margins(model, &x0, t)?;
        let dt = tc / substeps.max(1) as f64;
        let mut x = x0;
        for q in 1..=substeps.max(1) {
            self.advance_to(t + (q - 1) as f64 * dt, t + q as f64 * dt);
            x = self.truth(model)?;
            m = m.min(checker.margins(model, &x, t + q as f64 * dt)?);
        }
        Ok((u, x, m))
    }

    /// Integrates the true robots from `t0` to `t1`, switching commands at their
    /// activation times.
    fn advance_to(&mut self, t0: f64, t1: f64) {
        let mut t = t0;
        loop {
            while let Some((at, _)) = self.pending.front() {
                if *at <= t + 1e-12 {
                    if let Some((_, c)) = self.pending.pop_front() {
                        self.active = c;
                    }
                } else {
                    break;
                }
            }
            if t >= t1 {
                return;
            }
            let next = self.pending.front().map_or(t1, |(at, _)| at.min(t1));
            let dt = next - t;
            for (r, c) in self.robots.iter_mut().zip(&self.active) {
                integrate_twist(r, c, dt);
            }
            t = next;
        }
    }
}

/// The configuration vector of object pose `pose` and robot rows `robots`.
fn configuration(model: &FormationModel, pose: [f64; 3], robots: &[[f64; 6]]) -> Vec<f64> {
    let l = model.layout();
    let mut x = vec![0.0; l.len()];
    x[l.px()] = pose[0];
    x[l.py()] = pose[1];
    x[l.psi()] = pose[2];
    for (i, r) in robots.iter().enumerate() {
        x[l.robot(i)..l.robot(i) + 6].copy_from_slice(r);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_twist_reproduces_the_world_motion() {
        // a command computed at the true heading moves the base exactly by v dt
        let v = [0.2, -0.1, 0.5, 0.0, 0.0, 0.0];
        let mut p = [1.0, 2.0, 0.7, 0.0, 0.0, 0.0];
        let b = world_to_body(&v, p[2], 0.25);
        integrate_twist(&mut p, &[b[0], b[1], b[2], 0.0, 0.0, 0.0], 0.25);
        assert!((p[0] - (1.0 + 0.05)).abs() < 1e-12);
        assert!((p[1] - (2.0 - 0.025)).abs() < 1e-12);
        assert!((p[2] - (0.7 + 0.125)).abs() < 1e-12);
    }

    #[test]
    fn normal_draws_have_unit_variance() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let k = 20_000;
        let draws: Vec<f64> = (0..k).map(|_| normal(&mut rng)).collect();
        let mean = draws.iter().sum::<f64>() / k as f64;
        let var = draws.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / k as f64;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
    }
}
