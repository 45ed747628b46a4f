//! SQP benchmarks: the Hock–Schittkowski set and an NMPC-sized synthetic problem
//! (N = 24 stages, 10 unicycles: 1480 variables, 1000 equalities, 1920 inequalities).
//!
//! Run: `cargo bench -p mmr-core --bench sqp -- --warm-up-time 1 --measurement-time 3`
#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use mmr_core::optim::{NlpProblem, SqpSettings, SqpSolver, SqpStatus};
use std::hint::black_box;

fn hs(c: &mut Criterion) {
    let mut group = c.benchmark_group("hs");
    for p in common::hs_set() {
        let mut solver = SqpSolver::new(&p, SqpSettings::default()).unwrap();
        let res = solver.solve(&p, &p.x0).unwrap();
        assert_eq!(res.status, SqpStatus::Converged);
        eprintln!(
            "{}: {} iterations, {} QPs, f = {:.10}",
            p.name, res.sqp_iterations, res.qp_solves, res.objective
        );
        group.bench_function(p.name, |b| {
            b.iter(|| black_box(solver.solve(&p, &p.x0).unwrap().sqp_iterations))
        });
    }
    group.finish();
}

fn nmpc(c: &mut Criterion) {
    let mut group = c.benchmark_group("nmpc");
    group.sample_size(10);
    let p = common::nmpc::Nmpc::new(24, 10);
    eprintln!(
        "nmpc: {} variables, {} equalities, {} inequalities",
        p.num_variables(),
        p.num_equalities(),
        p.num_inequalities()
    );
    let x0 = p.start();
    // SQP_VERBOSE=1 prints the iterations of the setup solves
    let verbose = std::env::var("SQP_VERBOSE").is_ok();
    let mut solver = SqpSolver::new(
        &p,
        SqpSettings {
            verbose,
            ..Default::default()
        },
    )
    .unwrap();
    let res = solver.solve(&p, &x0).unwrap();
    eprintln!(
        "nmpc cold: {:?}, {} iterations, {} QPs ({} QP iterations), f = {:.6}, {:?}",
        res.status,
        res.sqp_iterations,
        res.qp_solves,
        res.qp_iterations,
        res.objective,
        res.solve_time
    );
    assert_eq!(res.status, SqpStatus::Converged);
    solver.settings_mut().verbose = false;
    group.bench_function("cold_start", |b| {
        b.iter(|| black_box(solver.solve(&p, &x0).unwrap().sqp_iterations))
    });
    solver.settings_mut().verbose = verbose;

    // receding horizon: plant at predicted stage-1 state, reference moved on, shifted warm start
    let mut p2 = common::nmpc::Nmpc::new(24, 10);
    let (xs, ms) = p2.shift(&res.x, &res.multipliers);
    for r in 0..p2.robots {
        for c in 0..4 {
            p2.x_init[4 * r + c] = res.x[p2.ix(1, r, c)];
        }
    }
    p2.ref_shift += p2.speed * p2.dt;
    let res2 = solver.solve_warm(&p2, &xs, &ms).unwrap();
    eprintln!(
        "nmpc warm (shifted): {:?}, {} iterations, {} QPs ({} QP iterations), rebuilds {}, {:?}",
        res2.status,
        res2.sqp_iterations,
        res2.qp_solves,
        res2.qp_iterations,
        res2.qp_rebuilds,
        res2.solve_time
    );
    group.bench_function("warm_shifted", |b| {
        b.iter(|| black_box(solver.solve_warm(&p2, &xs, &ms).unwrap().sqp_iterations))
    });
    group.finish();
}

criterion_group!(benches, hs, nmpc);
criterion_main!(benches);
