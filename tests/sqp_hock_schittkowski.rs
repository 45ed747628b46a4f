//! Hock–Schittkowski problems from their standard starting points, exact Hessians.
mod common;

use mmr_core::optim::{
    check_derivatives, DerivativeCheckSettings, SqpSettings, SqpSolver, SqpStatus,
};

fn run(p: common::Dense) {
    // derivative callbacks vs finite differences at the start and at a perturbed point
    let mut xs = vec![p.x0.clone()];
    xs.push(
        p.x0.iter()
            .enumerate()
            .map(|(i, v)| v + 0.1 * (i as f64 + 1.0))
            .collect(),
    );
    for x in &xs {
        let rep = check_derivatives(&p, x, &DerivativeCheckSettings::default()).unwrap();
        assert!(
            rep.passed(),
            "{}: derivative check failed: {rep:#?}",
            p.name
        );
    }

    let mut solver = SqpSolver::new(&p, SqpSettings::default()).unwrap();
    let res = solver.solve(&p, &p.x0).unwrap();
    let r = res.residuals;
    eprintln!(
        "{:6} status={:?} f={:.12} (f*={:.12}) iters={} qps={} stat={:.2e} feas={:.2e} compl={:.2e}",
        p.name, res.status, res.objective, p.fstar, res.sqp_iterations, res.qp_solves,
        r.stationarity_scaled, r.feasibility, r.complementarity_scaled
    );
    assert_eq!(res.status, SqpStatus::Converged, "{}", p.name);
    let err = (res.objective - p.fstar).abs() / p.fstar.abs().max(1.0);
    assert!(
        err <= 1e-6,
        "{}: f = {} vs f* = {} (rel err {err:e})",
        p.name,
        res.objective,
        p.fstar
    );
}

#[test]
fn hs006() {
    run(common::hs6());
}
#[test]
fn hs007() {
    run(common::hs7());
}
#[test]
fn hs014() {
    run(common::hs14());
}
#[test]
fn hs021() {
    run(common::hs21());
}
#[test]
fn hs035() {
    run(common::hs35());
}
#[test]
fn hs039() {
    run(common::hs39());
}
#[test]
fn hs043() {
    run(common::hs43());
}
#[test]
fn hs071() {
    run(common::hs71());
}
#[test]
fn hs076() {
    run(common::hs76());
}
#[test]
fn hs100() {
    run(common::hs100());
}
