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
    /// Predicted circles for steps `k = 1..=nh` of `tc` seconds.
    pub fn predict(&self, nh: usize, tc: f64) -> Vec<PredictedCircle> {
        (1..=nh)
            .map(|k| {
                let t = k as f64 * tc;
                PredictedCircle { centre: [self.position[0] + self.velocity[0] * t, self.position[1] + self.velocity[1] * t], radius: self.radius }
            })
            .collect()
    }

    /// Whether it is within `range` metres of `point` (sensing zone).
    pub fn sensed_from(&self, point: [f64; 2], range: f64) -> bool {
        (self.position[0] - point[0]).hypot(self.position[1] - point[1]) <= range
    }
}
