//! How the online planner solves each horizon, and what it carries from one horizon to
//! the next: the planner's modes and transitions in one place.
//!
//! Every horizon is solved one of two ways ([`Solve`]):
//!
//! * **Iteration** (`rti` mode only): one SQP iteration from the previous usable plan,
//!   shifted. Where the executable part of its result is infeasible, or its executed
//!   inputs exceed a limit, a full solve of the same horizon replaces it
//!   (`rti_converged`).
//! * **Full**: solved to convergence (the interior-point method, the SQP taking over
//!   where it does not converge). Every horizon of `converged` mode; in `rti` mode the
//!   first horizon, every horizon after the plan was forgotten (a stop or an evasion was
//!   executed), and the horizon whose last step first reaches a polygon further than the
//!   previous plan did (one iteration cannot reshape the formation for a door). A full
//!   solve whose horizon asks for a new polygon carries its [`HoldBack`]: the same
//!   horizon with every step's polygon capped at the previous plan's, solved where the
//!   full solve fails (rule 3 of [`super::polygons`]).
//!
//! Between horizons the planner remembers ([`SwitchMemory`]):
//!
//! * whether the last full solve was held back, which decides what follows a failure of
//!   the next one ([`AfterFailure`]: after a first failure the retry comes at once, after
//!   a failure right after a hold-back the SQP tries first);
//! * `rti` mode: a cool-down after a held-back full solve, during which the horizons keep
//!   the previous plan's polygons (one failing full solve per `Te`, not one per `Tc`);
//! * `rti` mode: how many horizons in a row the last step has stayed behind the
//!   reference (rule 4 of [`super::polygons`]); beyond one `Te` of them the last step asks
//!   for the next polygon, once, and the count starts again.
//!
//! The events are the horizon's preparation ([`SwitchMemory::behind_reference`],
//! [`SwitchMemory::cooling_down`], [`Solve::decide`]) and the end of a full solve
//! ([`SwitchMemory::full_solve_ended`]).

use super::NmpcMode;

/// The retry of a full solve that failed where it asks for a new polygon: each step's
/// polygon (chain index) capped at the previous plan's for the same instant, and the
/// warm start without the transition shape.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct HoldBack {
    /// Chain index of each step's polygon (steps `1..=Nh`).
    pub regions: Vec<usize>,
    /// Warm-start states `X^1..X^Nh`.
    pub guess: Vec<Vec<f64>>,
}

/// How a prepared horizon is solved (module docs).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Solve {
    /// `rti`: one SQP iteration from the shifted previous plan.
    Iteration,
    /// To convergence, with the hold-back retry where the horizon asks for a new polygon.
    Full {
        /// The retry, if the horizon asks for a polygon the previous plan did not reach.
        hold_back: Option<HoldBack>,
        /// What a failure of this solve leads to.
        after_failure: AfterFailure,
    },
}

impl Solve {
    /// The way the horizon is solved, from the mode, whether a previous usable plan
    /// exists, whether the horizon's last step reaches a polygon further than that plan
    /// did (`further`), and the hold-back retry of its new switches, if any.
    pub(crate) fn decide(
        mode: NmpcMode,
        has_previous: bool,
        further: bool,
        hold_back: Option<HoldBack>,
        memory: &SwitchMemory,
    ) -> Solve {
        match mode {
            NmpcMode::Rti if !further && has_previous => Solve::Iteration,
            // rti's first horizon, or the first after a forgotten plan: converged, no
            // switch to hold back (the previous plan's polygons are gone with it)
            NmpcMode::Rti if !further => Solve::Full {
                hold_back: None,
                after_failure: AfterFailure::Nothing,
            },
            _ => {
                let after_failure = match (&hold_back, memory.last_full_held) {
                    (None, _) => AfterFailure::Nothing,
                    (Some(_), false) => AfterFailure::HoldBack,
                    (Some(_), true) => AfterFailure::HoldBackAgain,
                };
                Solve::Full {
                    hold_back,
                    after_failure,
                }
            }
        }
    }

    /// Whether this is a single `rti` iteration.
    pub(crate) fn is_iteration(&self) -> bool {
        matches!(self, Solve::Iteration)
    }
}

/// What follows a failed full solve of a horizon (`NmpcPlanner::solve_once`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum AfterFailure {
    /// Nothing: the result is the horizon's (the interior point hands a failure to the SQP).
    Nothing,
    /// The hold-back retry, for a new polygon asked for after a full solve that was not
    /// held back: an interior point that ends infeasible goes to the retry without the SQP.
    HoldBack,
    /// The hold-back retry, after a full solve that was held back: the SQP tries first.
    HoldBackAgain,
}

/// What the planner carries from one horizon to the next in its polygon switching
/// (module docs).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub(crate) struct SwitchMemory {
    /// `rti`: consecutive horizons whose last step stayed behind the reference.
    behind_horizons: usize,
    /// `rti`: horizons still to keep the previous plan's polygons.
    cooldown_horizons: usize,
    /// Whether the last full solve was held back.
    last_full_held: bool,
}

impl SwitchMemory {
    /// `rti`, rule 4: records whether this horizon's last step is `behind` the reference;
    /// true where it has been for more than `limit` horizons in a row (one `Te`): the last
    /// step then asks for the next polygon and the count starts again.
    pub(crate) fn behind_reference(&mut self, behind: bool, limit: usize) -> bool {
        self.behind_horizons = if behind { self.behind_horizons + 1 } else { 0 };
        let ask = self.behind_horizons > limit;
        if ask {
            self.behind_horizons = 0;
        }
        ask
    }

    /// `rti`: whether this horizon keeps the previous plan's polygons, a held-back full
    /// solve having ended within the last `Te` (counts the horizon off).
    pub(crate) fn cooling_down(&mut self) -> bool {
        let cooling = self.cooldown_horizons > 0;
        if cooling {
            self.cooldown_horizons -= 1;
        }
        cooling
    }

    /// A full solve ended, `held` back or not; in `rti` mode a held-back one starts a
    /// cool-down of `cooldown_horizons` horizons.
    pub(crate) fn full_solve_ended(&mut self, held: bool, mode: NmpcMode, cooldown: usize) {
        self.last_full_held = held;
        if held && mode == NmpcMode::Rti {
            self.cooldown_horizons = cooldown;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hold_back() -> Option<HoldBack> {
        Some(HoldBack {
            regions: vec![0, 0],
            guess: vec![vec![0.0]; 2],
        })
    }

    #[test]
    fn rti_iterates_only_on_a_previous_plan_that_reaches_as_far() {
        let m = SwitchMemory::default();
        assert!(Solve::decide(NmpcMode::Rti, true, false, None, &m).is_iteration());
        assert!(!Solve::decide(NmpcMode::Rti, false, false, None, &m).is_iteration());
        assert!(!Solve::decide(NmpcMode::Rti, true, true, hold_back(), &m).is_iteration());
        assert!(!Solve::decide(NmpcMode::Converged, true, false, None, &m).is_iteration());
    }

    #[test]
    fn a_failure_right_after_a_hold_back_goes_to_the_sqp_first() {
        let mut m = SwitchMemory::default();
        let after = |m: &SwitchMemory| match Solve::decide(
            NmpcMode::Converged,
            true,
            false,
            hold_back(),
            m,
        ) {
            Solve::Full { after_failure, .. } => after_failure,
            Solve::Iteration => unreachable!("converged mode never iterates"),
        };
        assert_eq!(after(&m), AfterFailure::HoldBack);
        m.full_solve_ended(true, NmpcMode::Converged, 8);
        assert_eq!(after(&m), AfterFailure::HoldBackAgain);
        assert!(!m.cooling_down(), "converged mode has no cool-down");
        m.full_solve_ended(false, NmpcMode::Converged, 8);
        assert_eq!(after(&m), AfterFailure::HoldBack);
    }

    #[test]
    fn the_rti_cool_down_lasts_its_horizons_and_behind_asks_once_per_period() {
        let mut m = SwitchMemory::default();
        m.full_solve_ended(true, NmpcMode::Rti, 3);
        assert_eq!(
            (0..5).map(|_| m.cooling_down()).collect::<Vec<_>>(),
            [true, true, true, false, false]
        );
        let asks: Vec<bool> = (0..10).map(|_| m.behind_reference(true, 3)).collect();
        assert_eq!(
            asks,
            [false, false, false, true, false, false, false, true, false, false]
        );
        assert!(!m.behind_reference(false, 3));
        assert!(!m.behind_reference(true, 3), "the count starts again");
    }
}
