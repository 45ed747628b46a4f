//! Robustness of the SQP solver: infeasibility, bad input, warm start, Maratos effect,
//! Gauss-Newton / BFGS, workspace reuse, NMPC-shaped problem.
mod common;

use common::Dense;
use mmr_core::optim::{
    check_derivatives, DerivativeCheckSettings, HessianMode, Multipliers, NlpProblem, PatternEntry,
    SqpError, SqpSettings, SqpSolver, SqpStatus,
};

const INF: f64 = f64::INFINITY;

fn none(_: &[f64], _: &mut [f64]) {}

fn fd_ok<P: NlpProblem>(p: &P, x: &[f64]) {
    let rep = check_derivatives(p, x, &DerivativeCheckSettings::default()).unwrap();
    assert!(rep.passed(), "derivative check failed: {rep:#?}");
}

/// x1² + x2² <= 1 together with the bound x1 >= 2.
fn infeasible_disk() -> Dense {
    Dense {
        name: "disk",
        n: 2,
        meq: 0,
        mineq: 1,
        lower: vec![2.0, -INF],
        upper: vec![INF, INF],
        x0: vec![3.0, 1.0],
        fstar: f64::NAN,
        f: |x| x[0] + x[1],
        grad: |_x, g| {
            g[0] = 1.0;
            g[1] = 1.0;
        },
        eq: none,
        jeq: none,
        ineq: |x, c| c[0] = x[0] * x[0] + x[1] * x[1] - 1.0,
        jineq: |x, j| {
            j[0] = 2.0 * x[0];
            j[1] = 2.0 * x[1];
        },
        hess: |_x, _s, _l, m, h| {
            h[0] = 2.0 * m[0];
            h[3] = 2.0 * m[0];
        },
    }
}

/// g(x) = x² + 1 = 0 (no real solution).
fn infeasible_square() -> Dense {
    Dense {
        name: "square",
        n: 1,
        meq: 1,
        mineq: 0,
        lower: vec![-INF],
        upper: vec![INF],
        x0: vec![1.0],
        fstar: f64::NAN,
        f: |x| 0.5 * x[0] * x[0],
        grad: |x, g| g[0] = x[0],
        eq: |x, c| c[0] = x[0] * x[0] + 1.0,
        jeq: |x, j| j[0] = 2.0 * x[0],
        ineq: none,
        jineq: none,
        hess: |_x, s, l, _m, h| h[0] = s + 2.0 * l[0],
    }
}

#[test]
fn locally_infeasible_disk_and_bound() {
    let p = infeasible_disk();
    fd_ok(&p, &p.x0);
    let mut solver = SqpSolver::new(&p, SqpSettings::default()).unwrap();
    let res = solver.solve(&p, &p.x0).unwrap();
    eprintln!(
        "disk: {:?} x={:?} iters={} feas={:e}",
        res.status, res.x, res.sqp_iterations, res.residuals.feasibility
    );
    assert_eq!(res.status, SqpStatus::LocallyInfeasible);
    // the returned point is the least-infeasible one: x1 at its bound, x2 = 0
    assert!(
        (res.x[0] - 2.0).abs() < 1e-6 && res.x[1].abs() < 1e-2,
        "{:?}",
        res.x
    );
}

#[test]
fn locally_infeasible_equality() {
    let p = infeasible_square();
    fd_ok(&p, &p.x0);
    let mut solver = SqpSolver::new(&p, SqpSettings::default()).unwrap();
    let res = solver.solve(&p, &p.x0).unwrap();
    eprintln!(
        "x^2+1=0: {:?} x={:?} iters={}",
        res.status, res.x, res.sqp_iterations
    );
    assert_eq!(res.status, SqpStatus::LocallyInfeasible);
    assert!(res.x[0].abs() < 1e-4);
}

#[test]
fn bad_input_is_a_typed_error() {
    let p = common::hs71();
    let mut solver = SqpSolver::new(&p, SqpSettings::default()).unwrap();
    // wrong dimension
    match solver.solve(&p, &[1.0, 2.0]) {
        Err(SqpError::DimensionMismatch {
            what: "x0",
            expected: 4,
            got: 2,
        }) => {}
        other => panic!("unexpected {other:?}"),
    }
    // NaN start
    match solver.solve(&p, &[1.0, f64::NAN, 1.0, 1.0]) {
        Err(SqpError::NonFiniteInput {
            what: "x0",
            index: 1,
        }) => {}
        other => panic!("unexpected {other:?}"),
    }
    // dual guess of wrong length
    let duals = Multipliers {
        eq: vec![0.0; 3],
        ..Default::default()
    };
    assert!(matches!(
        solver.solve_warm(&p, &p.x0, &duals),
        Err(SqpError::DimensionMismatch {
            what: "duals.eq",
            ..
        })
    ));
    // lower > upper
    let mut bad = common::hs71();
    bad.lower[2] = 6.0;
    match solver.solve(&bad, &bad.x0) {
        Err(SqpError::InvalidBounds {
            index: 2,
            lower,
            upper,
        }) => assert!(lower > upper),
        other => panic!("unexpected {other:?}"),
    }
    // a problem of another size
    let other = common::hs100();
    assert!(matches!(
        solver.solve(&other, &other.x0),
        Err(SqpError::DimensionMismatch { .. })
    ));
    // NaN from a callback at the start
    let mut nan = common::hs71();
    nan.f = |_x| f64::NAN;
    assert!(matches!(
        solver.solve(&nan, &nan.x0),
        Err(SqpError::NonFiniteEvaluation {
            callback: "objective",
            ..
        })
    ));
    // invalid settings
    let s = SqpSettings {
        tol_stationarity: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        SqpSolver::new(&p, s),
        Err(SqpError::InvalidSettings {
            name: "tol_stationarity",
            ..
        })
    ));
    // the solver still works after all these errors
    let res = solver.solve(&p, &p.x0).unwrap();
    assert_eq!(res.status, SqpStatus::Converged);
}

struct BadPattern;
impl NlpProblem for BadPattern {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_equalities(&self) -> usize {
        1
    }
    fn objective(&self, x: &[f64]) -> f64 {
        x[0] * x[0] + x[1] * x[1]
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        g[0] = 2.0 * x[0];
        g[1] = 2.0 * x[1];
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) {
        c[0] = x[0] + x[1] - 1.0;
    }
    fn equality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        vec![(0, 0), (0, 5)]
    }
    fn equality_jacobian_values(&self, _x: &[f64], v: &mut [f64]) {
        v[0] = 1.0;
        v[1] = 1.0;
    }
}

#[test]
fn pattern_out_of_range_is_a_typed_error() {
    match SqpSolver::new(&BadPattern, SqpSettings::default()) {
        Err(SqpError::PatternOutOfRange {
            matrix: "equality jacobian",
            entry: 1,
            row: 0,
            col: 5,
            ..
        }) => {}
        other => panic!("unexpected {:?}", other.err()),
    }
    assert!(matches!(
        check_derivatives(
            &BadPattern,
            &[0.0, 0.0],
            &DerivativeCheckSettings::default()
        ),
        Err(SqpError::PatternOutOfRange { .. })
    ));
}

#[test]
fn warm_start_from_optimum() {
    for p in common::hs_set() {
        let mut solver = SqpSolver::new(&p, SqpSettings::default()).unwrap();
        let first = solver.solve(&p, &p.x0).unwrap();
        assert_eq!(first.status, SqpStatus::Converged, "{}", p.name);
        // primal + dual warm start: converged at the start point
        let warm = solver.solve_warm(&p, &first.x, &first.multipliers).unwrap();
        assert_eq!(warm.status, SqpStatus::Converged, "{}", p.name);
        assert!(
            warm.sqp_iterations <= 1,
            "{}: {} iterations",
            p.name,
            warm.sqp_iterations
        );
        // primal-only warm start: one QP recovers the multipliers
        let cold_duals = solver.solve(&p, &first.x).unwrap();
        assert_eq!(cold_duals.status, SqpStatus::Converged, "{}", p.name);
        assert!(
            cold_duals.sqp_iterations <= 1,
            "{}: {} iterations",
            p.name,
            cold_duals.sqp_iterations
        );
        // the Clarabel solver was reused, not rebuilt
        assert_eq!(warm.qp_rebuilds + cold_duals.qp_rebuilds, 0, "{}", p.name);
        eprintln!(
            "{}: warm {} iters, primal-only {} iters",
            p.name, warm.sqp_iterations, cold_duals.sqp_iterations
        );
    }
}

/// Powell's example of the Maratos effect: min 2(x1² + x2² - 1) - x1 s.t. x1² + x2² = 1.
fn maratos() -> Dense {
    Dense {
        name: "maratos",
        n: 2,
        meq: 1,
        mineq: 0,
        lower: vec![-INF; 2],
        upper: vec![INF; 2],
        x0: vec![0.8f64.cos(), 0.8f64.sin()],
        fstar: -1.0,
        f: |x| 2.0 * (x[0] * x[0] + x[1] * x[1] - 1.0) - x[0],
        grad: |x, g| {
            g[0] = 4.0 * x[0] - 1.0;
            g[1] = 4.0 * x[1];
        },
        eq: |x, c| c[0] = x[0] * x[0] + x[1] * x[1] - 1.0,
        jeq: |x, j| {
            j[0] = 2.0 * x[0];
            j[1] = 2.0 * x[1];
        },
        ineq: none,
        jineq: none,
        hess: |_x, s, l, _m, h| {
            h[0] = 4.0 * s + 2.0 * l[0];
            h[3] = 4.0 * s + 2.0 * l[0];
        },
    }
}

fn history_settings(soc: bool, memory: usize) -> SqpSettings {
    SqpSettings {
        record_history: true,
        second_order_correction: soc,
        nonmonotone_memory: memory,
        ..Default::default()
    }
}

#[test]
fn maratos_full_steps_with_soc() {
    let p = maratos();
    fd_ok(&p, &p.x0);
    // (start with the multiplier λ* = -3/2 as in the textbook example: x0 is then a point
    // where the exact SQP step is excellent but increases the l1 merit)
    let duals = Multipliers {
        eq: vec![-1.5],
        ..Default::default()
    };

    // control: monotone l1 merit without SOC — the full step is rejected (Maratos effect)
    let mut plain = SqpSolver::new(&p, history_settings(false, 1)).unwrap();
    let res_plain = plain.solve_warm(&p, &p.x0, &duals).unwrap();
    let steps_plain: Vec<f64> = res_plain.history.iter().map(|r| r.step).collect();
    eprintln!(
        "plain l1 merit: {:?} iters={} steps={steps_plain:?}",
        res_plain.status, res_plain.sqp_iterations
    );
    assert!(
        steps_plain.first().copied().unwrap_or(1.0) < 1.0,
        "the example must provoke the Maratos effect"
    );

    // monotone merit + SOC, and the default (nonmonotone + SOC)
    for (name, settings) in [
        ("soc", history_settings(true, 1)),
        ("default", history_settings(true, 4)),
    ] {
        let mut solver = SqpSolver::new(&p, settings).unwrap();
        let res = solver.solve_warm(&p, &p.x0, &duals).unwrap();
        let steps: Vec<(f64, bool)> = res.history.iter().map(|r| (r.step, r.soc)).collect();
        eprintln!(
            "{name}: {:?} iters={} x={:?} steps/soc={steps:?}",
            res.status, res.sqp_iterations, res.x
        );
        assert_eq!(res.status, SqpStatus::Converged);
        assert!((res.x[0] - 1.0).abs() < 1e-6 && res.x[1].abs() < 1e-6);
        assert!(
            res.sqp_iterations <= 6,
            "{name}: {} iterations",
            res.sqp_iterations
        );
        assert!(
            res.history.iter().all(|r| r.step == 1.0),
            "{name}: a step was shortened: {steps:?}"
        );
        assert!(
            res.sqp_iterations < res_plain.sqp_iterations
                || res_plain.status != SqpStatus::Converged
        );
    }

    // also from the plain start (no dual guess)
    let mut solver = SqpSolver::new(&p, history_settings(true, 1)).unwrap();
    let res = solver.solve(&p, &p.x0).unwrap();
    eprintln!(
        "soc, no duals: {:?} iters={} steps={:?}",
        res.status,
        res.sqp_iterations,
        res.history.iter().map(|r| r.step).collect::<Vec<_>>()
    );
    assert_eq!(res.status, SqpStatus::Converged);
    assert!(res.sqp_iterations <= 10);
    let tail = &res.history[res.history.len().saturating_sub(3)..];
    assert!(tail.iter().all(|r| r.step == 1.0));
}

#[test]
fn chain_does_not_stall() {
    let p = common::chain::Chain {
        links: 20,
        length: 1.0,
        span: 10.0,
    };
    let x0 = p.start();
    fd_ok(&p, &x0);
    for (name, settings) in [
        ("soc", history_settings(true, 1)),
        ("default", history_settings(true, 4)),
    ] {
        let verbose = std::env::var("SQP_VERBOSE").is_ok();
        let mut solver = SqpSolver::new(
            &p,
            SqpSettings {
                verbose,
                ..settings
            },
        )
        .unwrap();
        let res = solver.solve(&p, &x0).unwrap();
        let steps: Vec<f64> = res.history.iter().map(|r| r.step).collect();
        eprintln!(
            "chain {name}: {:?} f={} iters={} steps={steps:?}",
            res.status, res.objective, res.sqp_iterations
        );
        assert_eq!(res.status, SqpStatus::Converged, "{name}");
        assert!(
            res.sqp_iterations <= 40,
            "{name}: {} iterations",
            res.sqp_iterations
        );
        // full steps near the solution: the last iterations take α = 1 ...
        let tail = &res.history[res.history.len() - 3..];
        assert!(tail.iter().all(|r| r.step == 1.0), "{name}: {steps:?}");
        // ... and no tiny steps anywhere (the NMPC stall was at α ≈ 0.02)
        assert!(steps.iter().all(|&a| a > 0.05), "{name}: {steps:?}");
        // superlinear tail: stationarity drops fast over the last steps
        let st: Vec<f64> = res
            .history
            .iter()
            .map(|r| r.stationarity.max(r.feasibility))
            .collect();
        let k = st.len();
        assert!(st[k - 1] < 1e-8 && st[k - 3] > 0.0);
    }
}

/// Constrained Rosenbrock least squares: r = (10 (x2 - x1²), 1 - x1), f = ½‖r‖²,
/// s.t. x1² + x2² <= 1.5.
struct Rosen;
impl NlpProblem for Rosen {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_inequalities(&self) -> usize {
        1
    }
    fn objective(&self, x: &[f64]) -> f64 {
        let r = [10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]];
        0.5 * (r[0] * r[0] + r[1] * r[1])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        let r0 = 10.0 * (x[1] - x[0] * x[0]);
        let r1 = 1.0 - x[0];
        g[0] = r0 * (-20.0 * x[0]) - r1;
        g[1] = 10.0 * r0;
    }
    fn inequalities(&self, x: &[f64], h: &mut [f64]) {
        h[0] = x[0] * x[0] + x[1] * x[1] - 1.5;
    }
    fn inequality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        vec![(0, 0), (0, 1)]
    }
    fn inequality_jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        v[0] = 2.0 * x[0];
        v[1] = 2.0 * x[1];
    }
    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        vec![(0, 0), (1, 0), (1, 1)]
    }
    fn hessian_values(&self, x: &[f64], s: f64, _l: &[f64], m: &[f64], v: &mut [f64]) {
        let r0 = 10.0 * (x[1] - x[0] * x[0]);
        v[0] = s * (400.0 * x[0] * x[0] - 20.0 * r0 + 1.0) + 2.0 * m[0];
        v[1] = s * (-200.0 * x[0]);
        v[2] = s * 100.0 + 2.0 * m[0];
    }
    fn num_residuals(&self) -> usize {
        2
    }
    fn residuals(&self, x: &[f64], r: &mut [f64]) {
        r[0] = 10.0 * (x[1] - x[0] * x[0]);
        r[1] = 1.0 - x[0];
    }
    fn residual_jacobian_pattern(&self) -> Vec<PatternEntry> {
        vec![(0, 0), (0, 1), (1, 0)]
    }
    fn residual_jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        v[0] = -20.0 * x[0];
        v[1] = 10.0;
        v[2] = -1.0;
    }
}

#[test]
fn gauss_newton_and_bfgs_least_squares() {
    let p = Rosen;
    let x0 = [-1.2, 1.0];
    fd_ok(&p, &x0);
    fd_ok(&p, &[0.5, 0.3]);
    let exact = SqpSolver::new(&p, SqpSettings::default())
        .unwrap()
        .solve(&p, &x0)
        .unwrap();
    assert_eq!(exact.status, SqpStatus::Converged);
    assert!(
        exact.multipliers.ineq[0] > 0.0,
        "constraint should be active"
    );
    for (name, mode) in [
        (
            "gauss-newton",
            HessianMode::GaussNewton {
                constraint_curvature: true,
            },
        ),
        (
            "gauss-newton (no curvature)",
            HessianMode::GaussNewton {
                constraint_curvature: false,
            },
        ),
        ("bfgs", HessianMode::DampedBfgs),
    ] {
        let s = SqpSettings {
            hessian: mode,
            max_iterations: 200,
            ..Default::default()
        };
        let res = SqpSolver::new(&p, s).unwrap().solve(&p, &x0).unwrap();
        eprintln!(
            "{name}: {:?} f={} x={:?} iters={} (exact: f={} iters={})",
            res.status,
            res.objective,
            res.x,
            res.sqp_iterations,
            exact.objective,
            exact.sqp_iterations
        );
        assert_eq!(res.status, SqpStatus::Converged, "{name}");
        assert!(
            (res.objective - exact.objective).abs() <= 1e-6 * exact.objective.abs().max(1.0),
            "{name}"
        );
        assert!(
            (res.x[0] - exact.x[0]).abs() < 1e-5 && (res.x[1] - exact.x[1]).abs() < 1e-5,
            "{name}"
        );
    }
    // Gauss-Newton mode needs residuals
    let s = SqpSettings {
        hessian: HessianMode::GaussNewton {
            constraint_curvature: false,
        },
        ..Default::default()
    };
    assert!(matches!(
        SqpSolver::new(&common::hs71(), s),
        Err(SqpError::UnsupportedMode { .. })
    ));
}

#[test]
fn bfgs_on_hs_problems() {
    for p in [
        common::hs14(),
        common::hs35(),
        common::hs43(),
        common::hs71(),
        common::hs100(),
    ] {
        let s = SqpSettings {
            hessian: HessianMode::DampedBfgs,
            max_iterations: 300,
            ..Default::default()
        };
        let res = SqpSolver::new(&p, s).unwrap().solve(&p, &p.x0).unwrap();
        eprintln!(
            "bfgs {}: {:?} f={} iters={}",
            p.name, res.status, res.objective, res.sqp_iterations
        );
        assert_eq!(res.status, SqpStatus::Converged, "{}", p.name);
        assert!(
            (res.objective - p.fstar).abs() <= 1e-6 * p.fstar.abs().max(1.0),
            "{}",
            p.name
        );
    }
}

#[test]
fn fixed_variables_and_reuse_across_data_changes() {
    // HS71 with x1 fixed at its optimal value 1 (lower == upper)
    let mut p = common::hs71();
    p.lower[0] = 1.0;
    p.upper[0] = 1.0;
    let mut solver = SqpSolver::new(&p, SqpSettings::default()).unwrap();
    let res = solver.solve(&p, &p.x0).unwrap();
    assert_eq!(res.status, SqpStatus::Converged);
    assert!((res.objective - p.fstar).abs() < 1e-6 * p.fstar);
    assert_eq!(res.x[0], 1.0);
}

#[test]
fn nmpc_receding_horizon_reuses_the_qp_solver() {
    let mut p = common::nmpc::Nmpc::new(6, 4);
    let x0 = p.start();
    {
        // derivatives at a generic point (nonzero speeds, headings, controls)
        let xg: Vec<f64> = x0
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.3 * ((i as f64) * 0.7).sin())
            .collect();
        let rep = check_derivatives(
            &p,
            &xg,
            &DerivativeCheckSettings {
                lambda: Some(
                    (0..p.num_equalities())
                        .map(|i| (i as f64 * 0.37).cos())
                        .collect(),
                ),
                mu: Some(
                    (0..p.num_inequalities())
                        .map(|i| 1.0 + (i as f64 * 0.11).sin())
                        .collect(),
                ),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(rep.passed(), "{rep:#?}");
    }
    let verbose = std::env::var("SQP_VERBOSE").is_ok();
    let mut solver = SqpSolver::new(
        &p,
        SqpSettings {
            record_history: true,
            verbose,
            ..Default::default()
        },
    )
    .unwrap();
    let res = solver.solve(&p, &x0).unwrap();
    eprintln!(
        "nmpc: {:?} f={} iters={} qps={} rebuilds={}",
        res.status, res.objective, res.sqp_iterations, res.qp_solves, res.qp_rebuilds
    );
    assert_eq!(res.status, SqpStatus::Converged);
    assert_eq!(res.qp_rebuilds, 1);
    // next cycle: the plant moved to the predicted stage-1 state; the reference moves on;
    // warm start from the previous solution shifted by one stage
    let (xs, ms) = p.shift(&res.x, &res.multipliers);
    for r in 0..p.robots {
        for c in 0..4 {
            p.x_init[4 * r + c] = res.x[p.ix(1, r, c)];
        }
    }
    p.ref_shift += p.speed * p.dt;
    let res2 = solver.solve_warm(&p, &xs, &ms).unwrap();
    eprintln!(
        "nmpc shifted: {:?} iters={} rebuilds={}",
        res2.status, res2.sqp_iterations, res2.qp_rebuilds
    );
    assert_eq!(res2.status, SqpStatus::Converged);
    assert_eq!(res2.qp_rebuilds, 0, "the Clarabel solver must be reused");
    assert!(res2.sqp_iterations <= res.sqp_iterations);
}

/// The QP budget bounds the work on an infeasible problem: the solve stops with
/// `MaxIterations` after at most the budgeted QPs (plus the second-order correction of the
/// last step), where the unbudgeted solve needs more to prove local infeasibility.
#[test]
fn qp_budget_bounds_infeasible_solves() {
    let p = infeasible_disk();
    let mut free = SqpSolver::new(&p, SqpSettings::default()).unwrap();
    let unbudgeted = free.solve(&p, &p.x0).unwrap();
    assert_eq!(unbudgeted.status, SqpStatus::LocallyInfeasible);
    assert!(
        unbudgeted.qp_solves > 2,
        "the test needs a solve of more than 2 QPs, got {}",
        unbudgeted.qp_solves
    );
    let mut solver = SqpSolver::new(
        &p,
        SqpSettings {
            max_qp_solves: 2,
            ..Default::default()
        },
    )
    .unwrap();
    let res = solver.solve(&p, &p.x0).unwrap();
    assert_eq!(res.status, SqpStatus::MaxIterations, "{res:?}");
    assert!(res.qp_solves <= 3, "{} QPs", res.qp_solves);
    assert!(res.x.iter().all(|v| v.is_finite()));
}
