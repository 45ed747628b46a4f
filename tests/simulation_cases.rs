//! Closed-loop runs: the receding-horizon NMPC brings the object to the goal with no
//! collision of the real shapes, static margin >= d_safe - STATIC_TOLERANCE_M, grasp
//! residual < 1e-4 at every Tc step, joint and rate limits respected; and with dynamic
//! avoidance switched off the same scenario collides with the dynamic obstacle (so the
//! avoidance test bites).

use mmr_core::formation::FormationModel;
use mmr_core::nmpc::{HorizonStatus, NmpcNlpSolver, NmpcPlanner, ObstacleEstimate};
use mmr_core::optim::NlpMethod;
use mmr_core::pipeline;
use mmr_core::reference;
use mmr_core::scenario::Scenario;
use mmr_core::simulation::{Outcome, SimulationResult};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

/// Between two `Tc` instants the formation moves along a straight line in configuration
/// space while the constraints hold at the instants only; the real-shape margin may dip
/// by this much below `d_safe` in between (m).
const STATIC_TOLERANCE_M: f64 = 5e-3;

fn scenario(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::from_file(path).unwrap()
}

/// Case 1's free regions, global plan and start state, for the tests that plan single
/// horizons with their own planners.
fn case1_planning() -> (
    Scenario,
    mmr_core::regions::FreeRegions,
    mmr_core::global_plan::GlobalPlan,
    Vec<f64>,
) {
    let s = scenario("case1.yaml");
    let pipeline::Offline { regions, plan, .. } = pipeline::offline(&s).unwrap();
    let x0 = plan.nodes[0].configuration();
    (s, regions, plan, x0)
}

/// The true dynamic obstacles at `t`, as an exact estimate.
fn obstacles(s: &Scenario, t: f64) -> Vec<ObstacleEstimate> {
    s.dynamic_obstacles
        .iter()
        .map(|d| ObstacleEstimate {
            position: d.position_at(t),
            velocity: d.velocity_at(t),
            radius: d.radius,
        })
        .collect()
}

/// Median (the mean of the two middle values for an even count), computed here
/// independently of the summary's.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let k = v.len();
    if k % 2 == 1 {
        v[k / 2]
    } else {
        0.5 * (v[k / 2 - 1] + v[k / 2])
    }
}

/// The default (converged) run of a scenario file, computed once per test binary: the
/// converged tests and the rti margin comparisons share it.
fn converged_run(file: &str) -> SimulationResult {
    static RUNS: OnceLock<Mutex<HashMap<String, SimulationResult>>> = OnceLock::new();
    let runs = RUNS.get_or_init(Default::default);
    if let Some(r) = runs.lock().unwrap().get(file) {
        return r.clone();
    }
    let r = run(&scenario(file));
    runs.lock()
        .unwrap()
        .entry(file.to_string())
        .or_insert(r)
        .clone()
}

/// The run `mmr run` makes of the scenario ([`pipeline::run`]).
fn run(s: &Scenario) -> SimulationResult {
    pipeline::run(s).unwrap().1
}

fn check_success(s: &Scenario, r: &SimulationResult) {
    // rti executes plans whose constraint rows hold within rti_feasibility_tolerance (a
    // displacement over one Tc for the rate rows)
    let input_tolerance = match s.nmpc.mode {
        mmr_core::nmpc::NmpcMode::Rti => s.nmpc.rti_feasibility_tolerance / s.planner.step_s,
        mmr_core::nmpc::NmpcMode::Converged => 1e-6,
    };
    assert_eq!(r.outcome, Outcome::ReachedGoal, "{:#?}", r.summary);
    let model = FormationModel::new(&s.team).unwrap();
    for st in &r.steps {
        assert!(
            st.static_margin_m >= s.planner.d_safe_m - STATIC_TOLERANCE_M,
            "static margin {} at t = {}",
            st.static_margin_m,
            st.t
        );
        assert!(
            st.dynamic_margin_m > 0.0,
            "dynamic collision at t = {}",
            st.t
        );
        assert!(
            st.grasp_residual < 1e-4,
            "grasp residual {} at t = {}",
            st.grasp_residual,
            st.t
        );
        let mut x = st.object.to_vec();
        let mut u = Vec::new();
        for (q, c) in st.robots.iter().zip(&st.controls) {
            x.extend_from_slice(q);
            u.extend_from_slice(c);
        }
        model.check_joint_limits(&x, 1e-6).unwrap();
        model.check_inputs(&u, input_tolerance).unwrap();
    }
}

/// The scenario reaches its goal safely, and with dynamic avoidance switched off the same
/// run collides: the obstacle really crosses the formation's way, so the test bites.
fn reaches_goal_and_avoidance_bites(file: &str) {
    let s = scenario(file);
    check_success(&s, &converged_run(file));
    let mut off = s.clone();
    off.nmpc.dynamic_avoidance = false;
    let r = run(&off);
    assert_eq!(
        r.outcome,
        Outcome::Collision,
        "{file} without avoidance: {:#?}",
        r.summary
    );
}

#[test]
fn case1_reaches_goal_and_avoidance_bites() {
    reaches_goal_and_avoidance_bites("case1.yaml");
}

#[test]
fn case2_curvilinear_obstacle_reaches_goal_and_avoidance_bites() {
    reaches_goal_and_avoidance_bites("case2.yaml");
}

#[test]
fn hardware_2mmr_reaches_goal_and_avoidance_bites() {
    reaches_goal_and_avoidance_bites("hardware_2mmr.yaml");
}

#[test]
fn comparison_reaches_goal_and_avoidance_bites() {
    reaches_goal_and_avoidance_bites("comparison.yaml");
}

/// Hold-back rule of `nmpc::polygons`: case 2 has horizons that fail where they first ask
/// for the next polygon (three failed before the rule); each is solved again with the
/// previous plan's polygons, so no horizon fails, and a held horizon's last step is in no
/// later region than the previous horizon's. The interior point ends those first solves
/// locally infeasible; after a horizon that was not held back it hands them to the retry
/// without an SQP run (`solve_once`), so every factorisation of such a held horizon is a
/// Newton iteration (with the SQP run, 157 factorisations against 40 at t = 32 s), and a
/// switch that fails again right after a hold-back gets the SQP first.
#[test]
fn case2_failed_switches_are_held_back() {
    let s = scenario("case2.yaml");
    let r = converged_run("case2.yaml");
    check_success(&s, &r);
    assert!(
        r.horizons.iter().any(|h| h.switches_held),
        "case 2 no longer exercises the hold-back: {:#?}",
        r.summary
    );
    assert!(
        r.horizons
            .windows(2)
            .any(|w| w[0].switches_held && w[1].switches_held),
        "case 2 no longer holds back two horizons in a row: {:#?}",
        r.summary
    );
    for (i, h) in r.horizons.iter().enumerate() {
        assert!(
            h.status.usable(),
            "horizon at t = {} failed ({})",
            h.t,
            h.solver_status
        );
        if h.switches_held && i > 0 {
            let before = &r.horizons[i - 1];
            assert!(
                h.regions[1] <= before.regions[1],
                "held horizon at t = {} advanced to region {} (previous {})",
                h.t,
                h.regions[1],
                before.regions[1]
            );
        }
        let after_held = i > 0 && r.horizons[i - 1].switches_held;
        if h.switches_held && !after_held {
            assert!(
                !h.sqp_fallback && h.sqp_iterations == 0,
                "held horizon at t = {} ran the SQP: {} SQP iterations, {} QP iterations",
                h.t,
                h.sqp_iterations,
                h.qp_iterations
            );
        }
        if h.switches_held && after_held {
            assert!(
                h.sqp_fallback,
                "held horizon at t = {} right after a hold-back did not try the SQP",
                h.t
            );
        }
    }
}

/// Six robots through the 1.5 m door A: the horizon that first asks for the door region
/// needs the transition warm start (the plan node's formation shape); started from the
/// old shape the SQP ends locally infeasible and the team stops at 24 s.
#[test]
fn scaling_n6_passes_door_a() {
    let s = scenario("scaling/n6.yaml");
    check_success(&s, &run(&s));
}

/// The slowest case (a few slow horizons).
#[test]
fn case3_two_obstacles_reaches_goal_and_avoidance_bites() {
    reaches_goal_and_avoidance_bites("case3.yaml");
}

/// `rti` mode (one QP per replanning, every Tc): the same safety checks as `converged`, a
/// replanning every step, one SQP iteration per horizon except where a horizon first
/// reaches a further polygon (solved to convergence), and the avoidance still bites.
fn rti_reaches_goal_and_avoidance_bites(file: &str) -> SimulationResult {
    let mut s = scenario(file);
    s.nmpc.mode = mmr_core::nmpc::NmpcMode::Rti;
    let r = run(&s);
    check_success(&s, &r);
    assert_eq!(r.horizons.len(), r.steps.len() - 1, "rti replans every Tc");
    // every applied input within its limit to 0.1 % of the limit
    let (lo, hi) = s.team.robot.input_bounds();
    for st in &r.steps {
        for u in &st.controls {
            for k in 0..6 {
                let slack = 1e-3 * hi[k].abs().max(lo[k].abs());
                assert!(
                    u[k] <= hi[k] + slack && u[k] >= lo[k] - slack,
                    "t = {}: input {k} = {} beyond [{}, {}]",
                    st.t,
                    u[k],
                    lo[k],
                    hi[k]
                );
            }
        }
    }
    let mut furthest = r.horizons[0].regions[1];
    for (before, h) in r.horizons.iter().zip(r.horizons.iter().skip(1)) {
        // more than one iteration only where a further polygon enters, a switch was held
        // back, the single iteration was not executable (then solved in full), or the
        // horizon before executed an escape or a stop (the warm start is dropped, and the
        // next horizon is solved in full)
        assert!(
            h.newton_iterations + h.sqp_iterations <= 1
                || h.switches_held
                || h.rti_converged
                || h.regions[1] > furthest
                || matches!(before.executed, "evade" | "stop"),
            "rti horizon at t = {} ran {} SQP iterations without reaching a further polygon",
            h.t,
            h.sqp_iterations
        );
        if h.status.usable() {
            furthest = furthest.max(h.regions[1]);
        }
    }
    let mut off = s.clone();
    off.nmpc.dynamic_avoidance = false;
    assert_eq!(
        run(&off).outcome,
        Outcome::Collision,
        "{file} (rti) without avoidance"
    );
    r
}

/// The five-robot scenarios: rti's smallest static and dynamic margins (real shapes) are
/// at least converged's (the rti back-off covers the linearisation error of its single
/// iterations; with `rti_backoff_m: 0` each of the four fails: rti comes 7.3 mm closer
/// than converged on case 2, 1.4 mm on case 1, 0.7 mm on case 3, 0.4 mm on comparison).
fn rti_margins_at_least_converged(file: &str) {
    let rti = rti_reaches_goal_and_avoidance_bites(file);
    let converged = converged_run(file);
    let (r, c) = (&rti.summary, &converged.summary);
    assert!(
        r.min_static_margin_m >= c.min_static_margin_m - 1e-6,
        "{file}: rti static margin {} < converged {}",
        r.min_static_margin_m,
        c.min_static_margin_m
    );
    assert!(
        r.min_dynamic_margin_m >= c.min_dynamic_margin_m - 1e-6,
        "{file}: rti dynamic margin {} < converged {}",
        r.min_dynamic_margin_m,
        c.min_dynamic_margin_m
    );
}

#[test]
fn rti_hardware_2mmr_reaches_goal_and_avoidance_bites() {
    rti_reaches_goal_and_avoidance_bites("hardware_2mmr.yaml");
}

#[test]
fn rti_comparison_reaches_goal_and_avoidance_bites() {
    rti_margins_at_least_converged("comparison.yaml");
}

/// Through the 1.5 m door A and the 1.85 m door B with one QP per replanning: this needs
/// the rti polygon rule (the next polygon enters at the horizon's last step); with the
/// converged mode's switch step the team stopped at door A after 27 s.
#[test]
fn rti_case1_reaches_goal_and_avoidance_bites() {
    rti_margins_at_least_converged("case1.yaml");
}

#[test]
fn rti_case2_reaches_goal_and_avoidance_bites() {
    rti_margins_at_least_converged("case2.yaml");
}

#[test]
fn rti_case3_reaches_goal_and_avoidance_bites() {
    rti_margins_at_least_converged("case3.yaml");
}

/// rti through door A with six robots: the horizon where the door region first enters is
/// solved to convergence with the transition warm start; with single iterations only the
/// team waited at door A until the time limit.
#[test]
fn rti_scaling_n6_passes_door_a() {
    let mut s = scenario("scaling/n6.yaml");
    s.nmpc.mode = mmr_core::nmpc::NmpcMode::Rti;
    check_success(&s, &run(&s));
}

/// The banded QP solver (the NMPC default) and Clarabel drive the same closed loop: both
/// reach the goal and the object paths agree to well below the safety distances. The
/// QPs are solved to `1e-6` here: at the default `qp_tolerance` (`1e-3`) the early QP
/// steps of the two solvers differ within that accuracy, each SQP then stops at a
/// different point inside `tol_kkt`, and the paths drift apart by centimetres (2.4 cm on
/// this scenario) although both runs succeed.
#[test]
fn banded_and_clarabel_qp_solvers_give_the_same_closed_loop() {
    let mut banded = scenario("hardware_2mmr.yaml");
    assert_eq!(banded.nmpc.qp_solver, mmr_core::nmpc::NmpcQpSolver::Banded);
    banded.nmpc.qp_tolerance = 1e-6;
    // the SQP's QPs (the interior-point method runs on the banded normal equations only)
    banded.nmpc.nlp_solver = NmpcNlpSolver::Sqp;
    let mut clarabel = banded.clone();
    clarabel.nmpc.qp_solver = mmr_core::nmpc::NmpcQpSolver::Clarabel;
    let (a, b) = (run(&banded), run(&clarabel));
    check_success(&banded, &a);
    check_success(&clarabel, &b);
    assert_eq!(a.steps.len(), b.steps.len(), "different times to goal");
    let dev = a.steps.iter().zip(&b.steps).fold(0.0f64, |m, (p, q)| {
        m.max((p.object[0] - q.object[0]).hypot(p.object[1] - q.object[1]))
    });
    assert!(dev <= 1e-3, "object paths differ by {dev} m");
}

/// `converged` on the open floor, three robots: the team passes the pillar with no
/// horizon executed as `failed`. The pillar holds this scenario's hardest horizons: at
/// t = 34 s the team, in front of it, asks for the polygon beside it from a warm start
/// that violates the new rows by 0.37 m, and the interior point stops at its iteration
/// limit. Variants of the interior point's line search tried while building
/// `NmpcPlanner::solve_once` changed that horizon's outcome, and with the SQP restarted
/// from the shifted plan the switch was then held back at every horizon and the team
/// stayed in front of the pillar until the time limit.
#[test]
fn converged_open_floor_team_passes_the_pillar() {
    let result = converged_run("scaling/open_n3.yaml");
    check_success(&scenario("scaling/open_n3.yaml"), &result);
    let failed = result
        .horizons
        .iter()
        .filter(|h| h.status == HorizonStatus::Failed)
        .count();
    assert_eq!(failed, 0, "failed horizons");
}

/// rti on the open floor: the reference passes the pillar while the formation, pressed
/// against the side of its polygon nearest the reference, never has its predicted object
/// circle in the next polygon. The lag rule (`nmpc/polygons.rs`, rule 4) gives the last
/// step the next polygon once the reference has left the current one; without it both
/// teams waited in front of the pillar until the time limit.
#[test]
fn rti_open_floor_teams_pass_the_pillar() {
    for file in ["scaling/open_n2.yaml", "scaling/open_n3.yaml"] {
        let mut s = scenario(file);
        s.nmpc.mode = mmr_core::nmpc::NmpcMode::Rti;
        check_success(&s, &run(&s));
    }
}

/// At equal geometry the iteration counts do not grow with the team: on the open floor
/// the ten-robot team needs hardly more banded factorisations per horizon (median) than
/// the two-robot team: at most two more Newton iterations with the interior-point method
/// (the default; medians 3 and 4 from `mmr run scenarios/scaling/open_nK.yaml`), and with
/// the SQP no more SQP iterations (medians 2) and at most a quarter more interior-point
/// QP iterations (9 and 10). The per-horizon time then grows with the work per
/// factorisation alone.
#[test]
fn open_floor_iteration_counts_do_not_grow_with_the_team() {
    let median = |mut v: Vec<usize>| {
        v.sort_unstable();
        v[v.len() / 2]
    };
    let counts = |file: &str, solver: NmpcNlpSolver| {
        let mut s = scenario(file);
        s.nmpc.nlp_solver = solver;
        let r = if solver == NmpcNlpSolver::InteriorPoint {
            converged_run(file)
        } else {
            run(&s)
        };
        check_success(&s, &r);
        (
            median(r.horizons.iter().map(|h| h.sqp_iterations).collect()),
            median(r.horizons.iter().map(|h| h.factorisations).collect()),
        )
    };
    let (_, ipm2) = counts("scaling/open_n2.yaml", NmpcNlpSolver::InteriorPoint);
    let (_, ipm10) = counts("scaling/open_n10.yaml", NmpcNlpSolver::InteriorPoint);
    assert!(
        ipm10 <= ipm2 + 2,
        "median interior-point iterations: n = 10 {ipm10}, n = 2 {ipm2}"
    );
    let (sqp2, qp2) = counts("scaling/open_n2.yaml", NmpcNlpSolver::Sqp);
    let (sqp10, qp10) = counts("scaling/open_n10.yaml", NmpcNlpSolver::Sqp);
    assert!(
        sqp10 <= sqp2,
        "median SQP iterations: n = 10 {sqp10}, n = 2 {sqp2}"
    );
    assert!(
        4 * qp10 <= 5 * qp2,
        "median QP interior-point iterations: n = 10 {qp10}, n = 2 {qp2}"
    );
}

/// The interior-point method and the SQP find the same optimum of a horizon: case 1's
/// first horizon (cold, from the reference) and its second (warm, after executing `Te` of
/// the first plan) agree in cost to 1e-5 relative and in the planned object path to a
/// millimetre, both converged and feasible.
#[test]
fn interior_point_and_sqp_find_the_same_horizon_optimum() {
    let (s, free, plan, x0) = case1_planning();
    let plans = |solver: NmpcNlpSolver| {
        let mut sc = s.clone();
        sc.nmpc.nlp_solver = solver;
        let r = reference::for_plan(&sc, &free, &plan);
        let mut planner = NmpcPlanner::new(&sc, &free, &plan, r, &x0).unwrap();
        let first = planner.plan(0.0, &x0, &obstacles(&sc, 0.0)).unwrap();
        let ne = planner.execution_steps();
        let te = ne as f64 * sc.planner.step_s;
        let second = planner
            .plan(te, &first.states[ne], &obstacles(&sc, te))
            .unwrap();
        [first, second]
    };
    let (ipm, sqp) = (
        plans(NmpcNlpSolver::InteriorPoint),
        plans(NmpcNlpSolver::Sqp),
    );
    for (k, (a, b)) in ipm.iter().zip(&sqp).enumerate() {
        assert_eq!(
            a.status,
            HorizonStatus::Converged,
            "horizon {k}: interior point {:?}",
            a.solver_status
        );
        assert_eq!(
            b.status,
            HorizonStatus::Converged,
            "horizon {k}: SQP {:?}",
            b.solver_status
        );
        assert!(
            !a.sqp_fallback && a.sqp_iterations == 0 && a.method == NlpMethod::InteriorPoint,
            "horizon {k}: the SQP had to take over"
        );
        assert!(
            a.infeasibility <= 1e-8,
            "horizon {k}: violation {}",
            a.infeasibility
        );
        let gap = (a.objective - b.objective).abs() / b.objective.abs().max(1.0);
        assert!(
            gap <= 1e-5,
            "horizon {k}: objectives {} (interior point) vs {} (SQP)",
            a.objective,
            b.objective
        );
        let dev = a
            .states
            .iter()
            .zip(&b.states)
            .fold(0.0f64, |m, (p, q)| m.max((p[0] - q[0]).hypot(p[1] - q[1])));
        assert!(dev <= 1e-3, "horizon {k}: object paths differ by {dev} m");
    }
}

/// rti: after a held-back full solve (a switch that could not be made yet) the next `Te`
/// of horizons keep the previous plan's regions, so held horizons are at least `Te / Tc`
/// horizons apart. Without the cooldown scaling/n2 held back 59 horizons in a row, each a
/// failing full solve and its retry, where single iterations would have done.
#[test]
fn rti_held_switches_are_retried_once_per_te() {
    let mut s = scenario("scaling/n2.yaml");
    s.nmpc.mode = mmr_core::nmpc::NmpcMode::Rti;
    let r = run(&s);
    check_success(&s, &r);
    let per_te = s.nmpc.lookahead_steps(s.planner.step_s);
    let held: Vec<usize> = r
        .horizons
        .iter()
        .enumerate()
        .filter(|(_, h)| h.switches_held)
        .map(|(i, _)| i)
        .collect();
    for w in held.windows(2) {
        assert!(
            w[1] - w[0] > per_te,
            "held horizons {} and {} (t = {} s, {} s)",
            w[0],
            w[1],
            r.horizons[w[0]].t,
            r.horizons[w[1]].t
        );
    }
}

/// Where case 1's horizons ask for a new polygon the interior point solves them, from the
/// plain shifted plan (the reshaped start the SQP gets with `nlp_solver: sqp` led it to
/// worse local minima): fewer than half of the horizons whose last step gets a further
/// polygon need the SQP, and at most two horizons of the run do (every one of them did
/// before, when those horizons went to the SQP).
#[test]
fn case1_new_polygon_horizons_are_solved_by_the_interior_point() {
    let r = converged_run("case1.yaml");
    let (mut switched, mut by_sqp) = (0, 0);
    for w in r.horizons.windows(2) {
        let (before, h) = (&w[0], &w[1]);
        if h.regions[1] > before.regions[1] {
            switched += 1;
            by_sqp += usize::from(h.sqp_fallback);
        }
    }
    assert!(
        switched >= 2,
        "case 1 passes at least two polygon switches, saw {switched}"
    );
    assert!(
        2 * by_sqp < switched,
        "{by_sqp} of {switched} new-polygon horizons needed the SQP"
    );
    let fallbacks = r.horizons.iter().filter(|h| h.sqp_fallback).count();
    assert!(fallbacks <= 2, "{fallbacks} horizons needed the SQP");
    let interior = r
        .horizons
        .iter()
        .filter(|h| !h.sqp_fallback && h.sqp_iterations == 0 && h.newton_iterations > 0)
        .count();
    assert!(
        interior + fallbacks == r.horizons.len(),
        "every other horizon is solved by the interior point alone"
    );
}

/// The summary's factorisation figures are the medians of the horizon records (the
/// iteration count and the cost of one iteration, which `benches/scaling.py` compares
/// across team sizes), and every horizon records its contacts.
#[test]
fn case1_summary_separates_iterations_from_their_cost() {
    let r = converged_run("case1.yaml");
    let s = &r.summary;
    assert_eq!(
        s.factorisations_median,
        median(r.horizons.iter().map(|h| h.factorisations as f64).collect())
    );
    let per = median(
        r.horizons
            .iter()
            .filter(|h| h.factorisations > 0)
            .map(|h| h.solve_s / h.factorisations as f64)
            .collect(),
    );
    assert!(
        (s.solve_per_factorisation_median_s - per).abs() <= 1e-15,
        "{} vs {per}",
        s.solve_per_factorisation_median_s
    );
    assert!(
        s.solve_per_factorisation_median_s > 0.0
            && s.solve_per_factorisation_median_s <= s.solve_max_s
    );
    // the team passes two doors at about d_safe: some horizons plan contacts, and some
    // solves change the active set of their warm start
    assert!(
        r.horizons.iter().any(|h| h.active_constraints > 0),
        "no horizon with a contact"
    );
    assert!(
        r.horizons.iter().any(|h| h.active_set_changes > 0),
        "no horizon changed its active set"
    );
}

/// The NMPC centres the interior point's shifted warm start
/// (`SqpSettings::interior_point_centred_warm_start`): on scaling/n10, the team of ten in
/// the case-1 map, the horizons the interior point solves alone take a median of at most
/// 16 Newton iterations (14 with the centring, 20.5 without), with the run reaching the
/// goal as before.
#[test]
fn scaling_n10_centred_warm_starts_keep_the_newton_iterations_low() {
    let s = scenario("scaling/n10.yaml");
    let r = converged_run("scaling/n10.yaml");
    check_success(&s, &r);
    let its: Vec<f64> = r
        .horizons
        .iter()
        .filter(|h| !h.sqp_fallback)
        .map(|h| h.newton_iterations as f64)
        .collect();
    assert!(
        its.len() >= 20,
        "only {} horizons solved by the interior point alone",
        its.len()
    );
    let m = median(its.clone());
    assert!(m <= 16.0, "median Newton iterations {m} ({its:?})");
}

/// A horizon the interior point stops short of convergence on, at a feasible iterate, is
/// finished by the SQP from that iterate and its multipliers (`NmpcPlanner::solve_once`),
/// not from the shifted plan again: on case 1's second horizon, with the interior point
/// cut off after a few Newton iterations, the SQP then needs fewer iterations than the
/// SQP alone from the shifted plan, and reaches the same optimum. The obstacle starts where
/// case 1's did before its retiming ([2.4, 1.0], in the start room): there the second
/// horizon avoids it and takes the interior point more than the cut's iterations (with
/// the obstacle beyond the first door it converges within five).
#[test]
fn the_sqp_finishes_a_feasible_interior_point_iterate() {
    let (mut s, free, plan, x0) = case1_planning();
    s.dynamic_obstacles[0].position = [2.4, 1.0];
    let second = |solver: NmpcNlpSolver, ipm_iterations: usize| {
        let mut sc = s.clone();
        let r = reference::for_plan(&sc, &free, &plan);
        let mut planner = NmpcPlanner::new(&sc, &free, &plan, r.clone(), &x0).unwrap();
        let first = planner.plan(0.0, &x0, &obstacles(&sc, 0.0)).unwrap();
        sc.nmpc.nlp_solver = solver;
        sc.nmpc.max_interior_point_iterations = ipm_iterations;
        let mut planner_b = NmpcPlanner::new(&sc, &free, &plan, r, &x0).unwrap();
        let _ = planner_b.plan(0.0, &x0, &obstacles(&sc, 0.0)).unwrap();
        let ne = planner.execution_steps();
        let te = ne as f64 * sc.planner.step_s;
        planner_b
            .plan(te, &first.states[ne], &obstacles(&sc, te))
            .unwrap()
    };
    let sqp = second(NmpcNlpSolver::Sqp, 60);
    assert_eq!(
        sqp.status,
        HorizonStatus::Converged,
        "SQP alone: {:?}",
        sqp.solver_status
    );
    for cut in [5, 7] {
        let a = second(NmpcNlpSolver::InteriorPoint, cut);
        assert_eq!(
            a.status,
            HorizonStatus::Converged,
            "cut at {cut}: {:?}",
            a.solver_status
        );
        assert!(a.sqp_fallback, "cut at {cut}: the interior point converged");
        assert!(
            a.sqp_from_interior_point,
            "cut at {cut}: the SQP did not start from the interior point's iterate"
        );
        // the SQP's QP iterations after the cut (one per banded factorisation)
        let after = a.qp_iterations;
        eprintln!(
            "cut at {cut}: {after} QP iterations after it, {} from the shifted plan",
            sqp.qp_iterations
        );
        assert!(
            5 * after <= 4 * sqp.qp_iterations,
            "cut at {cut}: {after} QP iterations after it, {} from the shifted plan",
            sqp.qp_iterations
        );
        let gap = (a.objective - sqp.objective).abs() / sqp.objective.abs().max(1.0);
        assert!(
            gap <= 1e-6,
            "cut at {cut}: objectives {} vs {}",
            a.objective,
            sqp.objective
        );
    }
}
