//! The planners of the paper's comparisons ("Comparative Analysis"), run by the same
//! simulator as mmr's own ([`crate::simulation`], `planner.algorithm` in the scenario).

pub mod alonso_mora;
pub mod position_time;
pub mod zhang;
pub mod zhang_path;

pub use alonso_mora::{AlonsoMoraError, AlonsoMoraHorizon, AlonsoMoraPlanner, AlonsoMoraStatus};
pub use zhang::{ZhangError, ZhangHorizon, ZhangPlanner, ZhangStatus};

use crate::geometry::Point2;
use crate::global_plan::GlobalPlan;
use crate::nmpc::{HorizonSolution, ObstacleEstimate};
use crate::scenario::{PlannerAlgorithm, Scenario};

/// The baseline planning a run's horizons in place of mmr's NMPC.
#[derive(Debug, Clone)]
pub enum Baseline {
    /// Alonso-Mora et al. 2017.
    AlonsoMora(AlonsoMoraPlanner),
    /// Zhang et al. 2025 (its decentralized layer).
    Zhang(ZhangPlanner),
}

/// How a baseline's horizon ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaselineStatus {
    /// Alonso-Mora et al. 2017.
    AlonsoMora(AlonsoMoraStatus),
    /// Zhang et al. 2025.
    Zhang(ZhangStatus),
}

impl BaselineStatus {
    /// The status's snake-case name (run.json's `solver_status`).
    pub fn as_str(&self) -> &'static str {
        match self {
            BaselineStatus::AlonsoMora(s) => s.as_str(),
            BaselineStatus::Zhang(s) => s.as_str(),
        }
    }
}

impl Baseline {
    /// The baseline of `scenario.planner.algorithm` following `plan`; `None` for mmr.
    pub fn of(scenario: &Scenario, plan: &GlobalPlan) -> Result<Option<Self>, BaselineError> {
        Ok(match scenario.planner.algorithm {
            PlannerAlgorithm::Mmr => None,
            PlannerAlgorithm::AlonsoMora => Some(Baseline::AlonsoMora(AlonsoMoraPlanner::new(
                scenario, plan,
            )?)),
            PlannerAlgorithm::Zhang => Some(Baseline::Zhang(ZhangPlanner::new(scenario, plan)?)),
        })
    }

    /// The planner's name (run.json's `method`).
    pub fn name(&self) -> &'static str {
        match self {
            Baseline::AlonsoMora(_) => "alonso_mora",
            Baseline::Zhang(_) => "zhang",
        }
    }

    /// Whether the simulator may replace the plan it follows (a replanning from where the
    /// team is): Alonso-Mora's local planner follows mmr's global path, Zhang's
    /// centralized layer plans once, offline.
    pub fn replans(&self) -> bool {
        matches!(self, Baseline::AlonsoMora(_))
    }

    /// Follows a new global plan.
    pub fn follow(&mut self, plan: &GlobalPlan) -> Result<(), BaselineError> {
        match self {
            Baseline::AlonsoMora(b) => b.follow(plan)?,
            Baseline::Zhang(b) => b.follow(plan)?,
        }
        Ok(())
    }

    /// The last usable plan.
    pub fn previous(&self) -> Option<&HorizonSolution> {
        match self {
            Baseline::AlonsoMora(b) => b.previous(),
            Baseline::Zhang(b) => b.previous(),
        }
    }

    /// Drops the last plan (an evasion or a stop was executed).
    pub fn forget_plan(&mut self) {
        match self {
            Baseline::AlonsoMora(b) => b.forget_plan(),
            Baseline::Zhang(b) => b.forget_plan(),
        }
    }

    /// Plans the horizon starting at `t` from `x0`: the plan, its status and, for
    /// Alonso-Mora et al., the section of its position-time region at the horizon's
    /// start ([`Region::section`](position_time::Region::section), counter-clockwise
    /// vertices in metres: the free area it found around the formation).
    pub fn plan(
        &mut self,
        t: f64,
        x0: &[f64],
        estimates: &[ObstacleEstimate],
    ) -> Result<(HorizonSolution, BaselineStatus, Option<Vec<Point2>>), BaselineError> {
        Ok(match self {
            Baseline::AlonsoMora(b) => {
                let h = b.plan(t, x0, estimates)?;
                let section = h.region.section(0.0, b.world_bounds());
                (
                    h.solution,
                    BaselineStatus::AlonsoMora(h.status),
                    Some(section),
                )
            }
            Baseline::Zhang(b) => {
                let h = b.plan(t, x0, estimates)?;
                (h.solution, BaselineStatus::Zhang(h.status), None)
            }
        })
    }
}

/// A baseline's horizon as the simulator executes it: the plan `states` (every `Tc`, the
/// current one first) and their `controls`, `Converged` when the baseline `solved` it and
/// `Failed` otherwise (then the fallback rules take over), with no solver counters (a
/// baseline runs no NLP) and its wall time `solve_s`.
pub(crate) fn baseline_solution(
    t: f64,
    solved: bool,
    states: Vec<Vec<f64>>,
    controls: Vec<Vec<f64>>,
    solve_s: f64,
) -> HorizonSolution {
    use crate::nmpc::HorizonStatus;
    use crate::optim::{NlpMethod, SqpStatus};
    HorizonSolution {
        t,
        status: if solved {
            HorizonStatus::Converged
        } else {
            HorizonStatus::Failed
        },
        method: NlpMethod::Sqp,
        solver_status: if solved {
            SqpStatus::Converged
        } else {
            SqpStatus::LocallyInfeasible
        },
        regions: vec![0; states.len().saturating_sub(1)],
        states,
        controls,
        newton_iterations: 0,
        sqp_iterations: 0,
        switches_held: false,
        switches_straddled: false,
        switches_at_steps_only: false,
        rti_converged: false,
        dynamic_foresight_steps: None,
        executed_fraction: 1.0,
        sqp_fallback: false,
        sqp_from_interior_point: false,
        qp_solves: 0,
        qp_iterations: 0,
        factorisations: 0,
        solve_s,
        infeasibility: 0.0,
        objective: 0.0,
        active_constraints: 0,
        active_set_changes: 0,
    }
}

/// A baseline's error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BaselineError {
    /// Alonso-Mora et al. 2017.
    #[error("alonso_mora: {0}")]
    AlonsoMora(#[from] AlonsoMoraError),
    /// Zhang et al. 2025.
    #[error("zhang: {0}")]
    Zhang(#[from] ZhangError),
}
