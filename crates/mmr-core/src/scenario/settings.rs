//! Planner settings with the paper's defaults.

use serde::{Deserialize, Serialize};

/// Free-space decomposition: targeted seeds (Algorithms 1 and 2), then random seeds until a
/// coverage target; every seed grown by IRIS.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RegionSettings {
    /// Stop adding random regions once this fraction of the free area is covered (0..1].
    pub coverage_target: f64,
    /// The try budget: how many random seeds may be drawn at most.
    pub max_random_seeds: usize,
    /// Number of quasi-uniform sample points used to estimate coverage (and to draw random
    /// seeds from the uncovered ones). More points, finer estimate.
    pub coverage_samples: usize,
    /// Also treat the four sides of the world bounds as obstacles in Algorithm 1, so that a
    /// gap between an obstacle and the boundary gets a targeted seed too. Off by default, as
    /// in the paper, where only the static obstacles are connected: walls that touch the
    /// boundary would otherwise take their shortest (zero-length) edges to the boundary.
    pub bounds_as_obstacles: bool,
    /// Side of the square (metres) each region is grown in, centred on its seed (and
    /// clipped to the world bounds): a region is at most this wide and long, so the
    /// intersections and formations it holds and the obstacles its inflation separates
    /// stay bounded on a map of any size. A map at most half of it across is decomposed as
    /// without the bound.
    pub max_extent_m: f64,
    /// Region inflation settings.
    pub iris: IrisSettings,
}

impl Default for RegionSettings {
    fn default() -> Self {
        Self {
            coverage_target: 0.95,
            max_random_seeds: 200,
            coverage_samples: 4000,
            bounds_as_obstacles: false,
            max_extent_m: 30.0,
            iris: IrisSettings::default(),
        }
    }
}

/// IRIS region inflation (Deits and Tedrake) as used in section "Static Obstacle-free Region".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct IrisSettings {
    /// Iteration cap (separating lines + maximum ellipse = one iteration).
    pub max_iterations: usize,
    /// Stop when the inscribed ellipse's area grows by less than this fraction.
    pub relative_area_tolerance: f64,
    /// Semi-axis of the initial circular ellipse at the seed (metres).
    pub initial_radius_m: f64,
}

impl Default for IrisSettings {
    fn default() -> Self {
        Self {
            max_iterations: 12,
            relative_area_tolerance: 0.05,
            initial_radius_m: 1e-3,
        }
    }
}

/// Settings shared by the offline and the online planner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerSettings {
    /// Static safety distance `d_safe` (metres), Eqn. StaticObstacleConstr.
    pub d_safe_m: f64,
    /// Dynamic safety distance `d_safe,dyn` (metres), Eqn. doa.
    pub d_safe_dyn_m: f64,
    /// Operating speed of the formation `v_op` used to time the reference (metres/second).
    pub operating_speed_mps: f64,
    /// Discretisation step `Tc` of the reference and the NMPC (seconds).
    pub step_s: f64,
    /// The planner of the run: `mmr` (the NMPC) or a baseline of the paper's
    /// comparisons (`zhang` plans the offline path too).
    pub algorithm: PlannerAlgorithm,
}

/// Which online planner a run uses (`planner.algorithm`).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum PlannerAlgorithm {
    /// `mmr`: the NMPC in the free polygons (section "Online Motion Planning").
    #[default]
    Mmr,
    /// `alonso_mora`: Alonso-Mora et al. 2017, a position-time convex region per horizon
    /// and the formation's pose optimised in it ([`crate::baselines::alonso_mora`]).
    AlonsoMora,
    /// `zhang`: Zhang et al. 2025, the object's path planned offline by RRT* in the static
    /// world ([`crate::baselines::zhang_path`]), each robot's redundancy resolved online
    /// ([`crate::baselines::zhang`]).
    Zhang,
}

impl PlannerAlgorithm {
    /// The snake-case name of the scenario file and run.json.
    pub fn as_str(&self) -> &'static str {
        match self {
            PlannerAlgorithm::Mmr => "mmr",
            PlannerAlgorithm::AlonsoMora => "alonso_mora",
            PlannerAlgorithm::Zhang => "zhang",
        }
    }
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            d_safe_m: 0.05,
            d_safe_dyn_m: 0.1,
            operating_speed_mps: 0.15,
            step_s: 0.25,
            algorithm: PlannerAlgorithm::Mmr,
        }
    }
}
