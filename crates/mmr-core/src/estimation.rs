//! State estimation for a team on real robots: one grasp-consistent formation estimate
//! from noisy, delayed measurements, and the formation feedback that holds the grasp
//! between replans.
//!
//! Three pieces, each a mechanism with a stated guarantee:
//!
//! * [`GraspProjection`]: the most likely grasp-consistent formation given per-robot
//!   state estimates and their standard deviations: Gauss-Newton on
//!   `|| W (expand(Z) - X) ||^2` over the NMPC's grasp-reduced coordinates
//!   `Z = [p_x, p_y, psi, q_11, q_12, q_13, ...]` (m, m, rad, rad, m, rad, ...), in which
//!   the grasp constraints hold by construction. The result holds the grasp exactly (to
//!   rounding) whatever the input; its covariance is the Gauss-Newton inverse
//!   `(J^T W^2 J)^-1` at the solution.
//! * [`FormationFilter`]: a Kalman filter of each robot's own state
//!   `[x, y, phi, q1, q2, q3]` with the commanded world-frame rates as the process model
//!   (`x <- x + u dt`, process noise `sigma_p^2 dt`), run as a bank of hypotheses of the
//!   command delay: each hypothesis applies the commands that long after they were sent;
//!   the one whose measurements surprise it least (smallest discounted normalized
//!   innovation) is the measured delay. Filtering each robot's own state (not only `Z`)
//!   keeps what the feedback must remove: the true robots are separate bodies, and their
//!   deviation from the grasp is invisible in `Z`. [`FormationFilter::predict`] gives the
//!   state at a future time from the commands already sent (delay compensation).
//! * [`feedback_rates`]: at each control period, the planned rates plus a correction of
//!   the predicted state toward the plan's grasp-consistent target with time constant
//!   `tau >= dt` (so the correction never overshoots the target), clipped to the rate
//!   limits (so the command is always within them).
//!
//! Angles `phi`, `q1`, `q3` (indices 2, 3, 5 of a robot row) enter residuals and
//! innovations wrapped to `[-pi, pi)`.

use crate::formation::FormationModel;
use std::f64::consts::PI;
use thiserror::Error;

/// Indices of the angular components of a robot state row.
const ANGLES: [usize; 3] = [2, 3, 5];

/// Why an estimation call was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EstimationError {
    /// An array of the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A NaN or infinite input.
    #[error("{what} must be finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A standard deviation, time constant or delay that must be positive (or `>= 0`).
    #[error("{what} must be {bound}, got {value}")]
    OutOfRange {
        /// Which input.
        what: &'static str,
        /// The required range.
        bound: &'static str,
        /// The value given.
        value: f64,
    },
    /// A time earlier than the filter's (measurements and commands must not go back).
    #[error("{what} at t = {t} s is earlier than the filter's time {filter_t} s")]
    TimeReversed {
        /// Which call.
        what: &'static str,
        /// The time given (s).
        t: f64,
        /// The filter's time (s).
        filter_t: f64,
    },
    /// The filter has not seen a measurement yet.
    #[error("the filter has no measurement yet")]
    NotInitialised,
    /// The Gauss-Newton normal matrix is singular (a degenerate weighting).
    #[error("the grasp projection is singular (degenerate weights)")]
    Singular,
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

fn check_finite(what: &'static str, v: &[f64]) -> Result<(), EstimationError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(EstimationError::NonFinite { what })
    }
}

fn check_len(what: &'static str, v: &[f64], expected: usize) -> Result<(), EstimationError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(EstimationError::DimensionMismatch {
            what,
            expected,
            got: v.len(),
        })
    }
}

/// The result of a [`GraspProjection::project`].
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    /// Reduced coordinates `Z` (length `3 + 3 n`).
    pub z: Vec<f64>,
    /// Object pose `[p_x, p_y, psi]` (m, m, rad), the first three entries of `z`.
    pub pose: [f64; 3],
    /// The grasp-consistent robot states `expand(Z)` (`n` rows `[x, y, phi, q1, q2, q3]`).
    pub states: Vec<[f64; 6]>,
    /// Covariance of `Z`, row-major `(3 + 3 n)^2`.
    pub covariance: Vec<f64>,
    /// The weighted residual norm `|| W (expand(Z) - X) ||` at the solution.
    pub weighted_residual: f64,
    /// Gauss-Newton iterations used.
    pub iterations: usize,
}

/// The grasp geometry of a team and the map `Z -> X` of the NMPC's reduced coordinates
/// (the same map as `HorizonProblem::expand`): for robot `i` with grasp point `r_i` and
/// angle `gamma_i`, `theta_i = psi + gamma_i + pi - q_i3`, base
/// `p + R(psi) r_i - q_i2 [cos theta_i, sin theta_i]`, heading `phi_i = theta_i - q_i1`.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspProjection {
    grasps: Vec<([f64; 2], f64)>,
}

impl GraspProjection {
    /// The projection of `model`'s team.
    pub fn new(model: &FormationModel) -> Self {
        GraspProjection {
            grasps: model
                .config()
                .object
                .grasps
                .iter()
                .map(|g| (g.point, g.angle))
                .collect(),
        }
    }

    /// Number of robots `n`.
    pub fn n_robots(&self) -> usize {
        self.grasps.len()
    }

    /// Length of `Z`: `3 + 3 n`.
    pub fn reduced_dim(&self) -> usize {
        3 + 3 * self.grasps.len()
    }

    /// Robot `i`'s state of `z` and its Jacobian over `[p_x, p_y, psi, q_i1, q_i2, q_i3]`
    /// (row = state component).
    fn robot(&self, z: &[f64], i: usize) -> ([f64; 6], [[f64; 6]; 6]) {
        let (r, gamma) = self.grasps[i];
        let (sp, cp) = z[2].sin_cos();
        let (q1, q2, q3) = (z[3 + 3 * i], z[4 + 3 * i], z[5 + 3 * i]);
        let theta = z[2] + gamma + PI - q3;
        let (st, ct) = theta.sin_cos();
        let g = [z[0] + cp * r[0] - sp * r[1], z[1] + sp * r[0] + cp * r[1]];
        let dg = [-sp * r[0] - cp * r[1], cp * r[0] - sp * r[1]];
        let x = [g[0] - q2 * ct, g[1] - q2 * st, theta - q1, q1, q2, q3];
        let j = [
            [1.0, 0.0, dg[0] + q2 * st, 0.0, -ct, -q2 * st],
            [0.0, 1.0, dg[1] - q2 * ct, 0.0, -st, q2 * ct],
            [0.0, 0.0, 1.0, -1.0, 0.0, -1.0],
            [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        ];
        (x, j)
    }

    /// The grasp-consistent robot states of `z` (`n` rows).
    pub fn expand(&self, z: &[f64]) -> Result<Vec<[f64; 6]>, EstimationError> {
        check_len("reduced coordinates Z", z, self.reduced_dim())?;
        check_finite("reduced coordinates Z", z)?;
        Ok((0..self.n_robots()).map(|i| self.robot(z, i).0).collect())
    }

    /// A starting point: the object pose fitted to the end effectors (yaw by a circular
    /// mean, centre by the mean grasp point), joints as measured.
    fn initial_guess(&self, x: &[[f64; 6]]) -> Vec<f64> {
        let n = self.n_robots() as f64;
        let (mut s, mut c) = (0.0, 0.0);
        for (xi, (_, gamma)) in x.iter().zip(&self.grasps) {
            let psi = xi[2] + xi[3] + xi[5] - gamma - PI;
            s += psi.sin();
            c += psi.cos();
        }
        // unwrap the mean yaw next to the first robot's, so a continuous input stays so
        let psi0 = x[0][2] + x[0][3] + x[0][5] - self.grasps[0].1 - PI;
        let psi = psi0 + wrap(s.atan2(c) - psi0);
        let (sp, cp) = psi.sin_cos();
        let mut centre = [0.0, 0.0];
        for (xi, (r, _)) in x.iter().zip(&self.grasps) {
            let a = xi[2] + xi[3];
            centre[0] += (xi[0] + xi[4] * a.cos() - (cp * r[0] - sp * r[1])) / n;
            centre[1] += (xi[1] + xi[4] * a.sin() - (sp * r[0] + cp * r[1])) / n;
        }
        let mut z = vec![centre[0], centre[1], psi];
        for xi in x {
            z.extend_from_slice(&xi[3..6]);
        }
        z
    }

    /// The object pose `[p_x, p_y, psi]` (m, m, rad) fitted to the end effectors of the
    /// robot states `x` (`n` rows): yaw by a circular mean of the robots' grasp
    /// orientations (unwrapped next to the first robot's), centre by the mean of the grasp
    /// points implied by each end effector. Exact where the grasp constraints hold; with
    /// `x` the true states, the pose whose grasp residual is the true grasp error.
    pub fn object_pose(&self, x: &[[f64; 6]]) -> Result<[f64; 3], EstimationError> {
        if x.len() != self.n_robots() {
            return Err(EstimationError::DimensionMismatch {
                what: "robot states",
                expected: self.n_robots(),
                got: x.len(),
            });
        }
        for xi in x {
            check_finite("robot states", xi)?;
        }
        let z = self.initial_guess(x);
        Ok([z[0], z[1], z[2]])
    }

    /// The most likely grasp-consistent formation given robot states `x` (`n` rows,
    /// e.g. filtered estimates or raw measurements) with independent Gaussian errors of
    /// standard deviations `std` (`n` rows, each entry `> 0`; m and rad): Gauss-Newton
    /// on `sum ((expand(Z) - x) / std)^2` from `z0` (default: the end-effector fit),
    /// at most 50 iterations, stopping when a step changes `Z` by less than `1e-12`.
    ///
    /// `states` of the result hold the grasp constraints exactly (they are `expand(Z)`).
    pub fn project(
        &self,
        x: &[[f64; 6]],
        std: &[[f64; 6]],
        z0: Option<&[f64]>,
    ) -> Result<Projection, EstimationError> {
        let n = self.n_robots();
        let m = self.reduced_dim();
        if x.len() != n {
            return Err(EstimationError::DimensionMismatch {
                what: "robot states",
                expected: n,
                got: x.len(),
            });
        }
        if std.len() != n {
            return Err(EstimationError::DimensionMismatch {
                what: "standard deviations",
                expected: n,
                got: std.len(),
            });
        }
        for (xi, si) in x.iter().zip(std) {
            check_finite("robot states", xi)?;
            for &s in si {
                if !(s.is_finite() && s > 0.0) {
                    return Err(EstimationError::OutOfRange {
                        what: "standard deviation",
                        bound: "finite and > 0",
                        value: s,
                    });
                }
            }
        }
        let mut z = match z0 {
            Some(z0) => {
                check_len("initial Z", z0, m)?;
                check_finite("initial Z", z0)?;
                z0.to_vec()
            }
            None => self.initial_guess(x),
        };
        let mut iterations = 0;
        let mut h = vec![0.0; m * m];
        loop {
            let (hm, g, _) = self.normal_equations(&z, x, std);
            h = hm;
            if iterations == 50 {
                break;
            }
            let step = cholesky_solve(&h, &g, m).ok_or(EstimationError::Singular)?;
            iterations += 1;
            let mut size = 0.0f64;
            for (zk, dk) in z.iter_mut().zip(&step) {
                *zk -= dk;
                size = size.max(dk.abs());
            }
            if size < 1e-12 {
                h = self.normal_equations(&z, x, std).0;
                break;
            }
        }
        let covariance = cholesky_inverse(&h, m).ok_or(EstimationError::Singular)?;
        let weighted_residual = self.normal_equations(&z, x, std).2.sqrt();
        let states = (0..n).map(|i| self.robot(&z, i).0).collect();
        Ok(Projection {
            pose: [z[0], z[1], z[2]],
            z,
            states,
            covariance,
            weighted_residual,
            iterations,
        })
    }

    /// `(J^T W^2 J, J^T W^2 r, |W r|^2)` at `z`.
    fn normal_equations(
        &self,
        z: &[f64],
        x: &[[f64; 6]],
        std: &[[f64; 6]],
    ) -> (Vec<f64>, Vec<f64>, f64) {
        let m = self.reduced_dim();
        let mut h = vec![0.0; m * m];
        let mut g = vec![0.0; m];
        let mut cost = 0.0;
        for i in 0..self.n_robots() {
            let (xi, j) = self.robot(z, i);
            let cols = [0, 1, 2, 3 + 3 * i, 4 + 3 * i, 5 + 3 * i];
            for c in 0..6 {
                let mut r = xi[c] - x[i][c];
                if ANGLES.contains(&c) {
                    r = wrap(r);
                }
                let w = 1.0 / (std[i][c] * std[i][c]);
                cost += w * r * r;
                for a in 0..6 {
                    if j[c][a] == 0.0 {
                        continue;
                    }
                    g[cols[a]] += w * j[c][a] * r;
                    for b in 0..6 {
                        h[cols[a] * m + cols[b]] += w * j[c][a] * j[c][b];
                    }
                }
            }
        }
        (h, g, cost)
    }
}

/// Cholesky factor `L` (row-major, lower) of the symmetric positive definite `a` (`m x m`).
fn cholesky(a: &[f64], m: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..=i {
            let mut s = a[i * m + j];
            for k in 0..j {
                s -= l[i * m + k] * l[j * m + k];
            }
            if i == j {
                if !(s > 0.0 && s.is_finite()) {
                    return None;
                }
                l[i * m + i] = s.sqrt();
            } else {
                l[i * m + j] = s / l[j * m + j];
            }
        }
    }
    Some(l)
}

fn cholesky_apply(l: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    let mut y = b.to_vec();
    for i in 0..m {
        for k in 0..i {
            y[i] -= l[i * m + k] * y[k];
        }
        y[i] /= l[i * m + i];
    }
    for i in (0..m).rev() {
        for k in i + 1..m {
            y[i] -= l[k * m + i] * y[k];
        }
        y[i] /= l[i * m + i];
    }
    y
}

fn cholesky_solve(a: &[f64], b: &[f64], m: usize) -> Option<Vec<f64>> {
    cholesky(a, m).map(|l| cholesky_apply(&l, b, m))
}

fn cholesky_inverse(a: &[f64], m: usize) -> Option<Vec<f64>> {
    let l = cholesky(a, m)?;
    let mut inv = vec![0.0; m * m];
    for c in 0..m {
        let mut e = vec![0.0; m];
        e[c] = 1.0;
        let col = cholesky_apply(&l, &e, m);
        for r in 0..m {
            inv[r * m + c] = col[r];
        }
    }
    Some(inv)
}

/// A predicted team: mean and variance rows `[x, y, phi, q1, q2, q3]` (m, rad; m^2, rad^2).
pub type Prediction = (Vec<[f64; 6]>, Vec<[f64; 6]>);

/// One command as the filter remembers it.
#[derive(Debug, Clone, PartialEq)]
struct Command {
    /// When it was sent (s).
    t: f64,
    /// World-frame rates, `n` rows `[vx, vy, omega, q1_dot, q2_dot, q3_dot]`.
    rates: Vec<[f64; 6]>,
    /// A stop: effective at once, and it cancels the commands still in flight.
    immediate: bool,
}

/// One delay hypothesis of the filter bank.
#[derive(Debug, Clone, PartialEq)]
struct Hypothesis {
    delay: f64,
    t: f64,
    mean: Vec<[f64; 6]>,
    var: Vec<[f64; 6]>,
    /// Discounted sum of normalized squared innovations.
    score: f64,
}

/// Settings of a [`FormationFilter`].
#[derive(Debug, Clone, PartialEq)]
pub struct FilterSettings {
    /// Measurement standard deviations of a robot row `[x, y, phi, q1, q2, q3]` (m, rad;
    /// each `> 0`).
    pub measurement_std: [f64; 6],
    /// Process noise of a robot row per square-root second (m/sqrt(s), rad/sqrt(s);
    /// each `> 0`): how far the robots may stray from their commands.
    pub process_std: [f64; 6],
    /// The delay hypotheses (s, each `>= 0`); one entry fixes the delay.
    pub delays: Vec<f64>,
    /// Discount per measurement of the hypotheses' scores (`0 < forgetting <= 1`).
    pub forgetting: f64,
}

/// The Kalman filter bank of a team's robot states (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct FormationFilter {
    n: usize,
    settings: FilterSettings,
    commands: Vec<Command>,
    hypotheses: Vec<Hypothesis>,
    last_command_t: f64,
}

impl FormationFilter {
    /// A filter of `n` robots (no measurement yet).
    pub fn new(n: usize, settings: FilterSettings) -> Result<Self, EstimationError> {
        if n == 0 {
            return Err(EstimationError::DimensionMismatch {
                what: "robots",
                expected: 1,
                got: 0,
            });
        }
        for (what, v) in [
            ("measurement_std", &settings.measurement_std),
            ("process_std", &settings.process_std),
        ] {
            for &s in v.iter() {
                if !(s.is_finite() && s > 0.0) {
                    return Err(EstimationError::OutOfRange {
                        what,
                        bound: "finite and > 0",
                        value: s,
                    });
                }
            }
        }
        if settings.delays.is_empty() {
            return Err(EstimationError::DimensionMismatch {
                what: "delay hypotheses",
                expected: 1,
                got: 0,
            });
        }
        for &d in &settings.delays {
            if !(d.is_finite() && d >= 0.0) {
                return Err(EstimationError::OutOfRange {
                    what: "delay hypothesis",
                    bound: "finite and >= 0",
                    value: d,
                });
            }
        }
        let f = settings.forgetting;
        if !(f > 0.0 && f <= 1.0) {
            return Err(EstimationError::OutOfRange {
                what: "forgetting",
                bound: "in (0, 1]",
                value: f,
            });
        }
        Ok(FormationFilter {
            n,
            settings,
            commands: Vec::new(),
            hypotheses: Vec::new(),
            last_command_t: f64::NEG_INFINITY,
        })
    }

    /// Number of robots.
    pub fn n_robots(&self) -> usize {
        self.n
    }

    /// Whether a measurement has been seen.
    pub fn initialised(&self) -> bool {
        !self.hypotheses.is_empty()
    }

    fn check_rows(&self, what: &'static str, rows: &[[f64; 6]]) -> Result<(), EstimationError> {
        if rows.len() != self.n {
            return Err(EstimationError::DimensionMismatch {
                what,
                expected: self.n,
                got: rows.len(),
            });
        }
        for r in rows {
            check_finite(what, r)?;
        }
        Ok(())
    }

    /// Records the world-frame `rates` (`n` rows) sent at time `t` (s), held until the
    /// next command; `immediate` marks a stop (zero rates, effective at once, cancelling
    /// the commands in flight).
    pub fn command(
        &mut self,
        t: f64,
        rates: &[[f64; 6]],
        immediate: bool,
    ) -> Result<(), EstimationError> {
        self.check_rows("commanded rates", rates)?;
        if !t.is_finite() {
            return Err(EstimationError::NonFinite {
                what: "command time",
            });
        }
        if t < self.last_command_t {
            return Err(EstimationError::TimeReversed {
                what: "command",
                t,
                filter_t: self.last_command_t,
            });
        }
        self.last_command_t = t;
        self.commands.push(Command {
            t,
            rates: rates.to_vec(),
            immediate,
        });
        Ok(())
    }

    /// The rates in effect at time `s` under `delay` and the next time they change
    /// after `s` (infinite if never).
    fn rates_at(commands: &[Command], delay: f64, s: f64) -> (Option<&Vec<[f64; 6]>>, f64) {
        let effective = |k: usize| -> f64 {
            let c = &commands[k];
            if c.immediate {
                c.t
            } else {
                c.t + delay
            }
        };
        // a command is cancelled by a stop sent after it and before it takes effect
        let cancelled = |k: usize| -> bool {
            commands[k + 1..]
                .iter()
                .any(|c| c.immediate && c.t < effective(k))
        };
        let mut active: Option<(f64, usize)> = None;
        let mut next = f64::INFINITY;
        for k in 0..commands.len() {
            if cancelled(k) {
                continue;
            }
            let e = effective(k);
            if e <= s {
                if active.is_none_or(|(ea, ka)| e > ea || (e == ea && k > ka)) {
                    active = Some((e, k));
                }
            } else {
                next = next.min(e);
            }
        }
        (active.map(|(_, k)| &commands[k].rates), next)
    }

    /// Advances `mean`/`var` from `t0` to `t1` under the commands with `delay`.
    fn propagate(&self, delay: f64, t0: f64, t1: f64, mean: &mut [[f64; 6]], var: &mut [[f64; 6]]) {
        let q = &self.settings.process_std;
        let mut t = t0;
        while t < t1 {
            let (rates, next) = Self::rates_at(&self.commands, delay, t);
            let end = next.min(t1);
            let dt = end - t;
            if let Some(r) = rates {
                for (mi, ri) in mean.iter_mut().zip(r) {
                    for c in 0..6 {
                        mi[c] += ri[c] * dt;
                    }
                }
            }
            for vi in var.iter_mut() {
                for c in 0..6 {
                    vi[c] += q[c] * q[c] * dt;
                }
            }
            t = end;
        }
    }

    /// Fuses the measured robot states `x` (`n` rows) taken at time `t` (s): each
    /// hypothesis is propagated to `t` and updated, its score discounted and increased by
    /// the normalized squared innovation. The first measurement initialises the bank.
    pub fn measure(&mut self, t: f64, x: &[[f64; 6]]) -> Result<(), EstimationError> {
        self.check_rows("measured states", x)?;
        if !t.is_finite() {
            return Err(EstimationError::NonFinite {
                what: "measurement time",
            });
        }
        let r = self.settings.measurement_std;
        if self.hypotheses.is_empty() {
            let var = vec![r.map(|s| s * s); self.n];
            self.hypotheses = self
                .settings
                .delays
                .iter()
                .map(|&delay| Hypothesis {
                    delay,
                    t,
                    mean: x.to_vec(),
                    var: var.clone(),
                    score: 0.0,
                })
                .collect();
            return Ok(());
        }
        let filter_t = self.hypotheses[0].t;
        if t < filter_t {
            return Err(EstimationError::TimeReversed {
                what: "measurement",
                t,
                filter_t,
            });
        }
        let mut updated = std::mem::take(&mut self.hypotheses);
        for h in &mut updated {
            self.propagate(h.delay, h.t, t, &mut h.mean, &mut h.var);
            h.t = t;
            let mut nis = 0.0;
            for (i, xi) in x.iter().enumerate() {
                for c in 0..6 {
                    let mut innovation = xi[c] - h.mean[i][c];
                    if ANGLES.contains(&c) {
                        innovation = wrap(innovation);
                    }
                    let s = h.var[i][c] + r[c] * r[c];
                    let gain = h.var[i][c] / s;
                    h.mean[i][c] += gain * innovation;
                    h.var[i][c] *= 1.0 - gain;
                    nis += innovation * innovation / s;
                }
            }
            h.score = self.settings.forgetting * h.score + nis;
        }
        self.hypotheses = updated;
        self.prune();
        Ok(())
    }

    /// Forgets the commands no hypothesis needs any more (all but the last one in effect
    /// at the filter's time under the largest delay).
    fn prune(&mut self) {
        let Some(h) = self.hypotheses.first() else {
            return;
        };
        let max_delay = self.settings.delays.iter().fold(0.0f64, |a, &b| a.max(b));
        let horizon = h.t - max_delay;
        let keep_from = self
            .commands
            .iter()
            .rposition(|c| c.t <= horizon)
            .unwrap_or(0);
        // a stop may cancel an earlier command still in flight: keep from before it
        if keep_from > 0 && self.commands[keep_from..].iter().all(|c| !c.immediate) {
            self.commands.drain(..keep_from);
        }
    }

    fn best(&self) -> Result<&Hypothesis, EstimationError> {
        self.hypotheses
            .iter()
            .min_by(|a, b| a.score.total_cmp(&b.score))
            .ok_or(EstimationError::NotInitialised)
    }

    /// The variance rows `[x, y, phi, q1, q2, q3]` (m^2, rad^2) the filter settles to when
    /// measured every `dt` seconds (`> 0`), predicted `ahead` seconds (`>= 0`) past a
    /// measurement: the fixed point of the scalar Kalman recursion of each component
    /// (process variance `q^2 dt`, measurement variance `r^2`),
    /// `P- = (q^2 dt + sqrt(q^4 dt^2 + 4 q^2 dt r^2)) / 2`, `P+ = P- r^2 / (P- + r^2)`,
    /// plus `q^2 ahead`. Below it more measurements no longer improve the estimate: the
    /// part of a variance above it is what waiting would still resolve.
    pub fn steady_state_variance(&self, dt: f64, ahead: f64) -> Result<[f64; 6], EstimationError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(EstimationError::OutOfRange {
                what: "measurement period",
                bound: "finite and > 0",
                value: dt,
            });
        }
        if !(ahead.is_finite() && ahead >= 0.0) {
            return Err(EstimationError::OutOfRange {
                what: "prediction time ahead",
                bound: "finite and >= 0",
                value: ahead,
            });
        }
        let mut v = [0.0; 6];
        for (c, out) in v.iter_mut().enumerate() {
            let q = self.settings.process_std[c].powi(2);
            let r = self.settings.measurement_std[c].powi(2);
            let qd = q * dt;
            let prior = 0.5 * (qd + (qd * qd + 4.0 * qd * r).sqrt());
            *out = prior * r / (prior + r) + q * ahead;
        }
        Ok(v)
    }

    /// The measured command delay (s): the best hypothesis's.
    pub fn delay(&self) -> Result<f64, EstimationError> {
        Ok(self.best()?.delay)
    }

    /// The filter's time (s): that of the last measurement.
    pub fn time(&self) -> Result<f64, EstimationError> {
        Ok(self.best()?.t)
    }

    /// The estimate at time `t >= ` [`Self::time`] (s) of the best hypothesis, propagated
    /// with the commands already sent (none after the last one): mean and variance rows.
    pub fn predict(&self, t: f64) -> Result<Prediction, EstimationError> {
        let h = self.best()?;
        if !t.is_finite() {
            return Err(EstimationError::NonFinite {
                what: "prediction time",
            });
        }
        if t < h.t {
            return Err(EstimationError::TimeReversed {
                what: "prediction",
                t,
                filter_t: h.t,
            });
        }
        let (mut mean, mut var) = (h.mean.clone(), h.var.clone());
        self.propagate(h.delay, h.t, t, &mut mean, &mut var);
        Ok((mean, var))
    }
}

/// The rates of one control period: `feedforward + shrink(target - predicted) / tau`,
/// clipped to `[lower, upper]` per component (all `n` rows `[x, y, phi, q1, q2, q3]`,
/// rates in the world frame; angle differences wrapped). `predicted` is the estimated
/// state when the command takes effect, `target` the plan's (grasp-consistent) state at
/// that time, `tau >= dt` the time constant (s). `deadband` (`n` rows, each `>= 0`, e.g.
/// twice the part of the estimate's standard deviation that more measurements would
/// still resolve, `sqrt(var - steady)` with [`FormationFilter::steady_state_variance`])
/// is the part of an error not worth correcting yet:
/// `shrink(e) = sign(e) max(|e| - deadband, 0)`, so an uncertain estimate (the first
/// measurements) commands no correction of its own noise, while a settled one (which
/// waiting would not improve) is corrected in full. Held for `dt`, the
/// correction moves the state by at most the fraction `dt / tau <= 1` of its error, so it
/// never overshoots; the result is within the limits.
pub fn feedback_rates(
    feedforward: &[[f64; 6]],
    target: &[[f64; 6]],
    predicted: &[[f64; 6]],
    deadband: &[[f64; 6]],
    tau: f64,
    lower: &[f64; 6],
    upper: &[f64; 6],
) -> Result<Vec<[f64; 6]>, EstimationError> {
    let n = feedforward.len();
    let inputs = [
        ("feedforward", feedforward),
        ("target", target),
        ("predicted", predicted),
        ("deadband", deadband),
    ];
    for (what, rows) in inputs {
        if rows.len() != n {
            return Err(EstimationError::DimensionMismatch {
                what,
                expected: n,
                got: rows.len(),
            });
        }
        for r in rows {
            check_finite(what, r)?;
        }
    }
    if let Some(&b) = deadband.iter().flatten().find(|b| **b < 0.0) {
        return Err(EstimationError::OutOfRange {
            what: "deadband",
            bound: ">= 0",
            value: b,
        });
    }
    if !(tau.is_finite() && tau > 0.0) {
        return Err(EstimationError::OutOfRange {
            what: "time constant",
            bound: "finite and > 0",
            value: tau,
        });
    }
    for c in 0..6 {
        if lower[c]
            .partial_cmp(&upper[c])
            .is_none_or(|o| o == std::cmp::Ordering::Greater)
        {
            return Err(EstimationError::OutOfRange {
                what: "rate limits (lower <= upper)",
                bound: "ordered",
                value: lower[c],
            });
        }
    }
    Ok(feedforward
        .iter()
        .zip(target.iter().zip(predicted).zip(deadband))
        .map(|(f, ((g, p), b))| {
            let mut u = [0.0; 6];
            for c in 0..6 {
                let mut e = g[c] - p[c];
                if ANGLES.contains(&c) {
                    e = wrap(e);
                }
                let e = e.signum() * (e.abs() - b[c]).max(0.0);
                u[c] = (f[c] + e / tau).clamp(lower[c], upper[c]);
            }
            u
        })
        .collect())
}

/// A constant-velocity Kalman filter of moving obstacles' centres from positions only
/// (per axis: state `[p, v]`, white-noise acceleration of spectral density
/// `acceleration_std^2`, position noise `position_std^2`). The velocity estimate and the
/// position standard deviation are what an adapter that sees positions only can give the
/// planner (the runner widens each obstacle's radius by a multiple of that deviation).
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleFilter {
    position_std: f64,
    acceleration_std: f64,
    initial_speed_std: f64,
    t: Option<f64>,
    /// Per obstacle and axis: `[p, v]` and the covariance `[[pp, pv], [pv, vv]]`.
    tracks: Vec<[([f64; 2], [f64; 3]); 2]>,
}

/// One obstacle estimate of an [`ObstacleFilter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleTrack {
    /// Centre (m).
    pub position: [f64; 2],
    /// Velocity (m/s).
    pub velocity: [f64; 2],
    /// Standard deviation of the centre, the larger of the two axes (m).
    pub position_std: f64,
    /// Standard deviation of the velocity, the larger of the two axes (m/s).
    pub velocity_std: f64,
}

impl ObstacleFilter {
    /// A filter with position noise `position_std` (m, `> 0`), acceleration noise
    /// `acceleration_std` (m/s^1.5, `> 0`) and the prior standard deviation of a new
    /// obstacle's velocity `initial_speed_std` (m/s, `> 0`).
    pub fn new(
        position_std: f64,
        acceleration_std: f64,
        initial_speed_std: f64,
    ) -> Result<Self, EstimationError> {
        for (what, v) in [
            ("position_std", position_std),
            ("acceleration_std", acceleration_std),
            ("initial_speed_std", initial_speed_std),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EstimationError::OutOfRange {
                    what,
                    bound: "finite and > 0",
                    value: v,
                });
            }
        }
        Ok(ObstacleFilter {
            position_std,
            acceleration_std,
            initial_speed_std,
            t: None,
            tracks: Vec::new(),
        })
    }

    /// Fuses the measured centres `positions` (one per obstacle, the same count every
    /// time) taken at time `t` (s, not earlier than the last).
    pub fn measure(&mut self, t: f64, positions: &[[f64; 2]]) -> Result<(), EstimationError> {
        if !t.is_finite() {
            return Err(EstimationError::NonFinite {
                what: "obstacle measurement time",
            });
        }
        for p in positions {
            check_finite("obstacle positions", p)?;
        }
        let r = self.position_std * self.position_std;
        let Some(t0) = self.t else {
            let v0 = self.initial_speed_std * self.initial_speed_std;
            self.tracks = positions
                .iter()
                .map(|p| [([p[0], 0.0], [r, 0.0, v0]), ([p[1], 0.0], [r, 0.0, v0])])
                .collect();
            self.t = Some(t);
            return Ok(());
        };
        if positions.len() != self.tracks.len() {
            return Err(EstimationError::DimensionMismatch {
                what: "obstacle positions",
                expected: self.tracks.len(),
                got: positions.len(),
            });
        }
        if t < t0 {
            return Err(EstimationError::TimeReversed {
                what: "obstacle measurement",
                t,
                filter_t: t0,
            });
        }
        let dt = t - t0;
        let q = self.acceleration_std * self.acceleration_std;
        for (track, p) in self.tracks.iter_mut().zip(positions) {
            for (axis, z) in track.iter_mut().zip(p) {
                let ([x, v], [pp, pv, vv]) = *axis;
                // predict
                let (x, v) = (x + v * dt, v);
                let pp = pp + 2.0 * dt * pv + dt * dt * vv + q * dt * dt * dt / 3.0;
                let pv = pv + dt * vv + q * dt * dt / 2.0;
                let vv = vv + q * dt;
                // update with the position
                let s = pp + r;
                let (kp, kv) = (pp / s, pv / s);
                let innovation = z - x;
                *axis = (
                    [x + kp * innovation, v + kv * innovation],
                    [(1.0 - kp) * pp, (1.0 - kp) * pv, vv - kv * pv],
                );
            }
        }
        self.t = Some(t);
        Ok(())
    }

    /// The estimates at the time of the last measurement (empty before the first).
    pub fn tracks(&self) -> Vec<ObstacleTrack> {
        self.tracks
            .iter()
            .map(|[a, b]| ObstacleTrack {
                position: [a.0[0], b.0[0]],
                velocity: [a.0[1], b.0[1]],
                position_std: a.1[0].max(b.1[0]).sqrt(),
                velocity_std: a.1[2].max(b.1[2]).sqrt(),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn hardware() -> (FormationModel, GraspProjection) {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/case1.yaml");
        let scenario = Scenario::from_file(path).expect("scenario");
        let model = FormationModel::new(&scenario.team).expect("model");
        let p = GraspProjection::new(&model);
        (model, p)
    }

    fn gauss(rng: &mut ChaCha8Rng) -> f64 {
        // Box-Muller
        let u: f64 = rng.random_range(1e-12..1.0);
        let v: f64 = rng.random_range(0.0..1.0);
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }

    fn formation_x(model: &FormationModel, z: &[f64], p: &GraspProjection) -> Vec<f64> {
        let l = model.layout();
        let mut x = vec![0.0; l.len()];
        x[..3].copy_from_slice(&z[..3]);
        for (i, r) in p.expand(z).expect("expand").iter().enumerate() {
            x[l.robot(i)..l.robot(i) + 6].copy_from_slice(r);
        }
        x
    }

    fn some_z(p: &GraspProjection) -> Vec<f64> {
        let mut z = vec![1.2, -0.4, 0.3];
        for _ in 0..p.n_robots() {
            z.extend([0.1, 0.5, 0.0]);
        }
        z
    }

    #[test]
    fn expand_holds_the_grasp() {
        let (model, p) = hardware();
        let z = some_z(&p);
        assert!(
            model
                .grasp_residual(&formation_x(&model, &z, &p))
                .expect("residual")
                < 1e-12
        );
    }

    #[test]
    fn projection_holds_the_grasp_and_beats_the_measurement() {
        let (model, p) = hardware();
        let n = p.n_robots();
        let z = some_z(&p);
        let truth = p.expand(&z).expect("expand");
        let sigma = [5e-3, 5e-3, 5e-3, 5e-3, 5e-3, 5e-3];
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut err_raw, mut err_est) = (0.0, 0.0);
        for _ in 0..200 {
            let noisy: Vec<[f64; 6]> = truth
                .iter()
                .map(|r| std::array::from_fn(|c| r[c] + sigma[c] * gauss(&mut rng)))
                .collect();
            let pr = p
                .project(&noisy, &vec![sigma; n], None)
                .expect("projection");
            let x = formation_x(&model, &pr.z, &p);
            assert!(model.grasp_residual(&x).expect("residual") < 1e-9);
            for i in 0..n {
                for c in 0..6 {
                    err_raw += (noisy[i][c] - truth[i][c]).powi(2);
                    err_est += (pr.states[i][c] - truth[i][c]).powi(2);
                }
            }
            // the covariance is symmetric positive
            let m = p.reduced_dim();
            for a in 0..m {
                assert!(pr.covariance[a * m + a] > 0.0);
                for b in 0..m {
                    assert!((pr.covariance[a * m + b] - pr.covariance[b * m + a]).abs() < 1e-12);
                }
            }
        }
        // 3 + 3n unknowns from 6n measurements: the projection removes part of the noise
        assert!(
            err_est < 0.8 * err_raw,
            "estimate {err_est} vs raw {err_raw}"
        );
    }

    #[test]
    fn projection_of_a_consistent_formation_is_exact() {
        let (_, p) = hardware();
        let z = some_z(&p);
        let x = p.expand(&z).expect("expand");
        let pr = p
            .project(&x, &vec![[1e-3; 6]; p.n_robots()], None)
            .expect("projection");
        for (a, b) in pr.z.iter().zip(&z) {
            assert!((a - b).abs() < 1e-9);
        }
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let (_, p) = hardware();
        let x = p.expand(&some_z(&p)).expect("expand");
        let n = p.n_robots();
        assert!(matches!(
            p.project(&x[..1], &[[1e-3; 6]; 1], None),
            Err(EstimationError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            p.project(&x, &vec![[0.0; 6]; n], None),
            Err(EstimationError::OutOfRange { .. })
        ));
        let mut bad = x.clone();
        bad[0][0] = f64::NAN;
        assert!(matches!(
            p.project(&bad, &vec![[1e-3; 6]; n], None),
            Err(EstimationError::NonFinite { .. })
        ));
        let settings = FilterSettings {
            measurement_std: [0.0; 6],
            process_std: [1e-3; 6],
            delays: vec![0.0],
            forgetting: 1.0,
        };
        assert!(FormationFilter::new(2, settings).is_err());
    }

    #[test]
    fn filter_averages_noise_and_measures_the_delay() {
        let n = 2;
        let sigma = 1e-2;
        let settings = FilterSettings {
            measurement_std: [sigma; 6],
            process_std: [1e-3; 6],
            delays: (0..=10).map(|k| 0.02 * k as f64).collect(),
            forgetting: 0.995,
        };
        let mut f = FormationFilter::new(n, settings).expect("filter");
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let delay = 0.1;
        let dt = 0.05;
        let mut truth = vec![[0.0; 6]; n];
        let mut sent: Vec<(f64, Vec<[f64; 6]>)> = Vec::new();
        let (mut err_raw, mut err_est, mut samples) = (0.0, 0.0, 0);
        for k in 0..600 {
            let t = k as f64 * dt;
            // the plant: rates sent `delay` earlier (exact in this test: delay = 2 dt)
            let active = sent
                .iter()
                .rev()
                .find(|(s, _)| s + delay <= t - dt + 1e-12)
                .map(|(_, r)| r.clone());
            if let Some(r) = active {
                for (xi, ri) in truth.iter_mut().zip(&r) {
                    for c in 0..6 {
                        xi[c] += ri[c] * dt;
                    }
                }
            }
            let noisy: Vec<[f64; 6]> = truth
                .iter()
                .map(|r| std::array::from_fn(|c| r[c] + sigma * gauss(&mut rng)))
                .collect();
            f.measure(t, &noisy).expect("measure");
            if k > 100 {
                let (mean, _) = f.predict(t).expect("predict");
                for i in 0..n {
                    for c in 0..6 {
                        err_raw += (noisy[i][c] - truth[i][c]).powi(2);
                        err_est += (mean[i][c] - truth[i][c]).powi(2);
                    }
                }
                samples += 1;
            }
            // a changing command, so that the delay is observable
            let v = 0.2 * ((k / 20) % 2) as f64 - 0.1;
            let rates = vec![[v, -v, 0.5 * v, 0.1 * v, 0.05 * v, 0.0]; n];
            f.command(t, &rates, false).expect("command");
            sent.push((t, rates));
        }
        assert!(samples > 0);
        assert!(
            err_est < 0.25 * err_raw,
            "estimate {err_est} vs raw {err_raw}"
        );
        assert!(
            (f.delay().expect("delay") - delay).abs() < 0.021,
            "delay {:?}",
            f.delay()
        );
    }

    #[test]
    fn the_variance_settles_to_the_steady_state_variance() {
        let settings = FilterSettings {
            measurement_std: [5e-3, 5e-3, 2e-3, 2e-3, 1e-3, 2e-3],
            process_std: [3e-4, 3e-4, 1e-3, 3e-4, 3e-4, 3e-4],
            delays: vec![0.05],
            forgetting: 0.99,
        };
        let mut f = FormationFilter::new(2, settings).expect("filter");
        let dt = 0.25;
        for k in 0..400 {
            f.measure(k as f64 * dt, &[[0.0; 6]; 2]).expect("measure");
        }
        let t = 399.0 * dt;
        for ahead in [0.0, 0.05, 0.2] {
            let steady = f.steady_state_variance(dt, ahead).expect("steady");
            let (_, var) = f.predict(t + ahead).expect("predict");
            for row in &var {
                for c in 0..6 {
                    let rel = (row[c] - steady[c]).abs() / steady[c];
                    assert!(rel < 1e-6, "component {c}: {} vs {}", row[c], steady[c]);
                }
            }
        }
        // a young estimate (one measurement) is far above it: the deadband is still open
        let mut young = FormationFilter::new(
            1,
            FilterSettings {
                measurement_std: [5e-3; 6],
                process_std: [3e-4; 6],
                delays: vec![0.0],
                forgetting: 0.99,
            },
        )
        .expect("filter");
        young.measure(0.0, &[[0.0; 6]]).expect("measure");
        let (_, var) = young.predict(0.0).expect("predict");
        let steady = young.steady_state_variance(dt, 0.0).expect("steady");
        assert!(var[0][0] > 10.0 * steady[0]);
        assert!(f.steady_state_variance(0.0, 0.0).is_err());
        assert!(f.steady_state_variance(dt, -1.0).is_err());
    }

    #[test]
    fn feedback_is_within_limits_and_does_not_overshoot() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let lower = [-0.3, -0.3, -0.5, -0.4, -0.1, -0.4];
        let upper = [0.3, 0.3, 0.5, 0.4, 0.1, 0.4];
        let dt = 0.1;
        for _ in 0..500 {
            let ff: Vec<[f64; 6]> = vec![std::array::from_fn(|c| {
                rng.random_range(lower[c]..upper[c])
            })];
            let target: Vec<[f64; 6]> = vec![std::array::from_fn(|_| rng.random_range(-0.5..0.5))];
            let predicted: Vec<[f64; 6]> =
                vec![std::array::from_fn(|_| rng.random_range(-0.5..0.5))];
            let band: Vec<[f64; 6]> = vec![std::array::from_fn(|_| rng.random_range(0.0..0.1))];
            let u = feedback_rates(&ff, &target, &predicted, &band, 2.0 * dt, &lower, &upper)
                .expect("feedback");
            // no error beyond the deadband: the feed-forward alone
            let held = feedback_rates(&ff, &predicted, &predicted, &band, 2.0 * dt, &lower, &upper)
                .expect("feedback");
            assert_eq!(held, ff);
            for c in 0..6 {
                assert!(u[0][c] >= lower[c] && u[0][c] <= upper[c]);
                // relative to the feed-forward motion, the correction never passes the target
                let corr = (u[0][c] - ff[0][c]) * dt;
                let e = if ANGLES.contains(&c) {
                    wrap(target[0][c] - predicted[0][c])
                } else {
                    target[0][c] - predicted[0][c]
                };
                assert!(corr * e >= -1e-15 && corr.abs() <= e.abs() + 1e-15);
            }
        }
    }
    #[test]
    fn obstacle_filter_estimates_the_velocity_from_positions() {
        let mut f = ObstacleFilter::new(0.02, 0.05, 1.0).expect("filter");
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let (p0, v) = ([3.3, 3.9], [-0.06, -0.05]);
        for k in 0..200 {
            let t = 0.1 * k as f64;
            let z = [
                p0[0] + v[0] * t + 0.02 * gauss(&mut rng),
                p0[1] + v[1] * t + 0.02 * gauss(&mut rng),
            ];
            f.measure(t, &[z]).expect("measure");
        }
        let track = f.tracks()[0];
        for a in 0..2 {
            assert!(
                (track.velocity[a] - v[a]).abs() < 3.0 * track.velocity_std + 1e-3,
                "{track:?}"
            );
            assert!(
                (track.position[a] - (p0[a] + v[a] * 19.9)).abs() < 3.0 * track.position_std + 1e-3
            );
        }
        assert!(
            track.velocity_std < 0.05 && track.position_std < 0.02,
            "{track:?}"
        );
        assert!(f.measure(1.0, &[[0.0, 0.0]]).is_err());
        assert!(f.measure(30.0, &[[0.0, 0.0], [1.0, 1.0]]).is_err());
    }
}
