//! The sensing model of a simulated run (`sensing:` in a scenario): Gaussian noise on the
//! measured robot states and a delay of the commands. With noise or delay the simulator
//! plans from the state estimate ([`crate::estimation`]) instead of the true state, and
//! reports collisions and the grasp error on the true states
//! ([`crate::simulation`]); without either (the default) it runs the ideal loop.

use super::validate::{Range, SENSING_DELAY, SENSING_NOISE_M, SENSING_NOISE_RAD};
use super::ScenarioError;
use serde::{Deserialize, Serialize};

/// Measurement noise and command delay of the simulated robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SensingSettings {
    /// Standard deviation of the Gaussian noise on every measured length of a robot state:
    /// base position `x`, `y` and prismatic joint `q2` (m, `>= 0`).
    pub noise_m: f64,
    /// Standard deviation of the Gaussian noise on every measured angle of a robot state:
    /// heading `phi` and joints `q1`, `q3` (rad, `>= 0`).
    pub noise_rad: f64,
    /// Time between a command's sending and its taking effect on the robots (s, `>= 0`).
    pub delay_s: f64,
    /// Seed of the measurement noise (any whole number).
    pub seed: u64,
}

impl SensingSettings {
    /// No noise and no delay: the simulator's ideal loop (plans from the true state).
    pub fn is_ideal(&self) -> bool {
        self.noise_m == 0.0 && self.noise_rad == 0.0 && self.delay_s == 0.0
    }

    /// The standard deviations of a robot row `[x, y, phi, q1, q2, q3]` (m, rad).
    pub fn noise_std(&self) -> [f64; 6] {
        let (m, r) = (self.noise_m, self.noise_rad);
        [m, m, r, r, m, r]
    }

    /// Checks every field against its range (the table of `scenarios/README.md`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let checks: [(&str, &Range, f64); 3] = [
            ("sensing.noise_m", &SENSING_NOISE_M, self.noise_m),
            ("sensing.noise_rad", &SENSING_NOISE_RAD, self.noise_rad),
            ("sensing.delay_s", &SENSING_DELAY, self.delay_s),
        ];
        checks
            .into_iter()
            .try_for_each(|(field, range, value)| range.check(field, value))
    }
}
