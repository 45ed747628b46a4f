//! What to execute when a horizon has no usable solution: the still-valid tail of the
//! last accepted plan, or a controlled stop.
//!
//! The tail is valid when the last accepted plan started at `t0`, the current time is on
//! its grid (`i0 = (t - t0) / Tc`), it still covers the next `steps` steps
//! (`i0 + steps <= Nh`), the measured state equals its state `i0` (the plant followed it),
//! and none of its circles (bases, object, arms) overlaps a dynamic obstacle predicted
//! at constant velocity from the current estimates. Otherwise the formation stops:
//! with the first-order model `q_dot = u`, `u = 0` stops it at once, so the stop plan
//! holds `X^0`.

use super::obstacles::ObstacleEstimate;
use super::HorizonSolution;
use crate::formation::FormationModel;

/// Returns the next `steps + 1` states (`X^0` first) of the previous plan's tail, if valid.
pub fn tail(model: &FormationModel, previous: &HorizonSolution, t: f64, x0: &[f64], steps: usize, tc: f64, obstacles: &[ObstacleEstimate]) -> Option<Vec<Vec<f64>>> {
    let r = (t - previous.t) / tc;
    if r < -1e-6 || (r - r.round()).abs() > 1e-6 {
        return None;
    }
    let i0 = r.round() as usize;
    if i0 + steps >= previous.states.len() {
        return None;
    }
    let start = &previous.states[i0];
    if start.len() != x0.len() || start.iter().zip(x0).any(|(a, b)| (a - b).abs() > 1e-9) {
        return None;
    }
    let seq: Vec<Vec<f64>> = previous.states[i0..=i0 + steps].to_vec();
    for (k, x) in seq.iter().enumerate() {
        let dt = k as f64 * tc;
        for o in obstacles {
            let p = [o.position[0] + o.velocity[0] * dt, o.position[1] + o.velocity[1] * dt];
            if circles_overlap(model, x, p, o.radius) {
                return None;
            }
        }
    }
    Some(seq)
}

/// The controlled stop: `X^0` held for `steps` steps.
pub fn stop(x0: &[f64], steps: usize) -> Vec<Vec<f64>> {
    vec![x0.to_vec(); steps + 1]
}

fn circles_overlap(model: &FormationModel, x: &[f64], p: [f64; 2], r: f64) -> bool {
    let n = model.n_robots();
    let mut circles = Vec::with_capacity(2 * n + 1);
    for i in 0..n {
        circles.extend(model.base_circle(x, i).ok());
        circles.extend(model.arm_circle(x, i).ok());
    }
    circles.extend(model.object_circle(x).ok());
    circles.iter().any(|c| (c.centre[0] - p[0]).hypot(c.centre[1] - p[1]) < c.radius + r)
}
