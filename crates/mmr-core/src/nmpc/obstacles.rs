//! Dynamic obstacle estimates and their constant-velocity prediction
//! (section "Dynamic Obstacle Avoidance"): position and velocity are estimated at the
//! start of each horizon and `p_dyn^k = p_dyn + v_dyn k Tc` for `k = 1..=Nh`.

use super::problem::PredictedCircle;

/// A dynamic obstacle as sensed at the start of a horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleEstimate {
    /// Estimated position `p_dyn` (m).
    pub position: [f64; 2],
    /// Estimated velocity `v_dyn` (m/s), assumed constant over the horizon.
    pub velocity: [f64; 2],
    /// Radius `r_dyn` (m).
    pub radius: f64,
}

impl ObstacleEstimate {
    /// The estimate `dt` seconds later at constant velocity.
    pub fn after(&self, dt: f64) -> ObstacleEstimate {
        ObstacleEstimate {
            position: [
                self.position[0] + self.velocity[0] * dt,
                self.position[1] + self.velocity[1] * dt,
            ],
            ..*self
        }
    }

    /// Predicted circles for steps `k = 1..=nh` of `tc` seconds.
    pub fn predict(&self, nh: usize, tc: f64) -> Vec<PredictedCircle> {
        (1..=nh)
            .map(|k| PredictedCircle {
                centre: self.after(k as f64 * tc).position,
                radius: self.radius,
            })
            .collect()
    }

    /// Whether it is within `range` metres of `point` (sensing zone).
    pub fn sensed_from(&self, point: [f64; 2], range: f64) -> bool {
        (self.position[0] - point[0]).hypot(self.position[1] - point[1]) <= range
    }
}

/// The clearance to add at the steps so that it holds between them (m): where two
/// circles' centres move linearly relative to each other by at most `step_m` between two
/// steps and are at least `D + margin` apart at both, the smallest distance on the way is
/// at least `sqrt((D + margin)^2 - step_m^2 / 4)`, which is `>= D` for `margin =
/// sqrt(D^2 + step_m^2 / 4) - D` (about `step_m^2 / (8 D)`). `clearance_m` is `D`, the
/// smallest required centre distance of any formation circle to the obstacle (its radius,
/// the smallest formation circle and `d_safe,dyn`).
pub fn substep_margin(clearance_m: f64, step_m: f64) -> f64 {
    if !(clearance_m > 0.0 && step_m.is_finite()) {
        return 0.0;
    }
    (clearance_m * clearance_m + 0.25 * step_m * step_m).sqrt() - clearance_m
}

#[cfg(test)]
mod substep_tests {
    use super::substep_margin;

    /// A circle passing an obstacle on a straight step whose ends both keep `D + margin`:
    /// the closest approach on the way (the step's midpoint, by symmetry) keeps `D`.
    #[test]
    fn the_margin_keeps_the_clearance_at_the_closest_approach() {
        for (d, step) in [(0.3, 0.1), (0.2, 0.3), (1.0, 0.05)] {
            let m = substep_margin(d, step);
            let r = d + m;
            // ends at (+-step/2, y) with |end| = r: the midpoint is at distance y
            let y = (r * r - 0.25 * step * step).sqrt();
            assert!((y - d).abs() < 1e-12, "D {d}, step {step}: midpoint {y}");
            assert!(m > 0.0 && m < step * step / (8.0 * d) + 1e-12);
        }
        assert_eq!(substep_margin(0.3, 0.0), 0.0);
    }
}
