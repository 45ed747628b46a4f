//! The banded interior-point QP solver (`QpSolver::Banded`) against Clarabel: the same
//! SQP solutions on stage-structured problems, infeasibility handling, clear errors; and
//! the interior-point method on the NLP (`NlpMethod::InteriorPoint`), which runs on the
//! same banded normal equations, against the SQP.
mod common;

use mmr_core::optim::{
    check_derivatives, DerivativeCheckSettings, HessianMode, InteriorPointSolver, NlpMethod,
    NlpProblem, PatternEntry, QpSettings, QpSolver, SqpError, SqpResult, SqpSettings, SqpSolver,
    SqpStatus,
};

/// Deterministic pseudo-random numbers in [-1, 1) (64-bit LCG).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A stage-structured problem like an NMPC horizon: `N` stages of `b` variables,
///
/// ```text
///   min Σ_k ½‖x_k - r_k‖² + ½ w ‖x_{k+1} - x_k‖²  (+ Σ c_j x_j⁴ in the nonlinear variant)
///   s.t. a_kᵀ x_k <= c_k             (one stage row per stage and row seed)
///        |x_{k+1,j} - x_{k,j}| <= δ  (rate rows, two per component)
///        x_k,0² + x_k,1² <= R²        (nonlinear variant only)
///        lower <= x <= upper, the first variable fixed
/// ```
///
/// The optimum leans on many rows, because the reference `r_k` runs far outside them.
struct Stages {
    stages: usize,
    b: usize,
    w: f64,
    delta: f64,
    radius: Option<f64>,
    quartic: f64,
    reference: Vec<f64>,
    rows: Vec<(usize, Vec<f64>, f64)>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Elimination order handed to the banded solver (`None`: the variables' own).
    order: Option<Vec<usize>>,
}

impl Stages {
    fn new(seed: u64, stages: usize, b: usize, nonlinear: bool) -> Self {
        let mut rng = Lcg(seed);
        let n = stages * b;
        let reference = (0..n).map(|i| 3.0 * rng.next() + 0.1 * i as f64).collect();
        let mut rows = Vec::new();
        for k in 0..stages {
            for _ in 0..3 {
                let a: Vec<f64> = (0..b).map(|_| rng.next()).collect();
                rows.push((k, a, 0.5 + rng.next().abs()));
            }
        }
        let mut lower = vec![-2.0; n];
        let mut upper = vec![f64::INFINITY; n];
        for j in (0..n).step_by(3) {
            upper[j] = 1.5;
        }
        lower[0] = 0.25;
        upper[0] = 0.25;
        Self {
            stages,
            b,
            w: 2.0,
            delta: 0.4,
            radius: nonlinear.then_some(1.2),
            quartic: if nonlinear { 0.05 } else { 0.0 },
            reference,
            rows,
            lower,
            upper,
            order: None,
        }
    }

    /// The same problem with each stage's variables eliminated in reverse order.
    fn reversed_within_stages(mut self) -> Self {
        let b = self.b;
        self.order = Some(
            (0..self.stages)
                .flat_map(|k| (0..b).rev().map(move |j| k * b + j))
                .collect(),
        );
        self
    }

    fn n(&self) -> usize {
        self.stages * self.b
    }

    fn rate_rows(&self) -> usize {
        2 * (self.stages - 1) * self.b
    }
}

impl NlpProblem for Stages {
    fn elimination_order(&self) -> Option<Vec<usize>> {
        self.order.clone()
    }
    fn num_variables(&self) -> usize {
        self.n()
    }
    fn num_inequalities(&self) -> usize {
        self.rows.len()
            + self.rate_rows()
            + if self.radius.is_some() {
                self.stages
            } else {
                0
            }
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.lower);
        upper.copy_from_slice(&self.upper);
    }
    fn objective(&self, x: &[f64]) -> f64 {
        let b = self.b;
        let mut f = 0.0;
        for (i, (&xi, &ri)) in x.iter().zip(&self.reference).enumerate() {
            f += 0.5 * (xi - ri).powi(2) + self.quartic * xi.powi(4);
            if i + b < x.len() {
                f += 0.5 * self.w * (x[i + b] - xi).powi(2);
            }
        }
        f
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        let b = self.b;
        for i in 0..x.len() {
            g[i] = x[i] - self.reference[i] + 4.0 * self.quartic * x[i].powi(3);
            if i + b < x.len() {
                g[i] -= self.w * (x[i + b] - x[i]);
            }
            if i >= b {
                g[i] += self.w * (x[i] - x[i - b]);
            }
        }
    }
    fn inequalities(&self, x: &[f64], h: &mut [f64]) {
        let b = self.b;
        let mut r = 0;
        for (k, a, c) in &self.rows {
            h[r] = a
                .iter()
                .zip(&x[k * b..(k + 1) * b])
                .map(|(a, x)| a * x)
                .sum::<f64>()
                - c;
            r += 1;
        }
        for i in 0..x.len() - b {
            h[r] = x[i + b] - x[i] - self.delta;
            h[r + 1] = x[i] - x[i + b] - self.delta;
            r += 2;
        }
        if let Some(rad) = self.radius {
            for k in 0..self.stages {
                h[r] = x[k * b].powi(2) + x[k * b + 1].powi(2) - rad * rad;
                r += 1;
            }
        }
    }
    fn inequality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        let b = self.b;
        let mut p = Vec::new();
        let mut r = 0;
        for (k, _, _) in &self.rows {
            p.extend((0..b).map(|j| (r, k * b + j)));
            r += 1;
        }
        for i in 0..self.n() - b {
            p.extend([(r, i), (r, i + b), (r + 1, i), (r + 1, i + b)]);
            r += 2;
        }
        if self.radius.is_some() {
            for k in 0..self.stages {
                p.extend([(r, k * b), (r, k * b + 1)]);
                r += 1;
            }
        }
        p
    }
    fn inequality_jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        let b = self.b;
        let mut q = 0;
        for (_, a, _) in &self.rows {
            v[q..q + b].copy_from_slice(a);
            q += b;
        }
        for _ in 0..self.n() - b {
            v[q..q + 4].copy_from_slice(&[-1.0, 1.0, 1.0, -1.0]);
            q += 4;
        }
        if self.radius.is_some() {
            for k in 0..self.stages {
                v[q] = 2.0 * x[k * b];
                v[q + 1] = 2.0 * x[k * b + 1];
                q += 2;
            }
        }
    }
    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        let b = self.b;
        let mut p: Vec<PatternEntry> = (0..self.n()).map(|i| (i, i)).collect();
        p.extend((0..self.n() - b).map(|i| (i + b, i)));
        p
    }
    fn hessian_values(&self, x: &[f64], s: f64, _l: &[f64], mu: &[f64], v: &mut [f64]) {
        let (b, n) = (self.b, self.n());
        for i in 0..n {
            let k = i / b;
            let mut links = 0.0;
            if i + b < n {
                links += 1.0;
            }
            if i >= b {
                links += 1.0;
            }
            v[i] = s * (1.0 + self.w * links + 12.0 * self.quartic * x[i].powi(2));
            if self.radius.is_some() && i % b < 2 {
                v[i] += 2.0 * mu[self.rows.len() + self.rate_rows() + k];
            }
        }
        for i in 0..n - b {
            v[n + i] = -s * self.w;
        }
    }
}

fn settings(solver: QpSolver) -> SqpSettings {
    let verbose = std::env::var("SQP_VERBOSE").is_ok();
    SqpSettings {
        qp: QpSettings {
            solver,
            verbose,
            ..QpSettings::default()
        },
        verbose,
        ..SqpSettings::default()
    }
}

fn solve<P: NlpProblem>(p: &P, x0: &[f64], s: SqpSettings) -> SqpResult {
    let mut solver = SqpSolver::new(p, s).expect("solver");
    solver.solve(p, x0).expect("solve")
}

fn max_violation<P: NlpProblem>(p: &P, x: &[f64]) -> f64 {
    let mut h = vec![0.0; p.num_inequalities()];
    p.inequalities(x, &mut h);
    let (mut lo, mut up) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    p.variable_bounds(&mut lo, &mut up);
    let rows = h.iter().fold(0.0f64, |m, v| m.max(*v));
    let bounds = x
        .iter()
        .zip(lo.iter().zip(&up))
        .fold(0.0f64, |m, (x, (l, u))| m.max(l - x).max(x - u));
    rows.max(bounds)
}

fn compare(p: &Stages, label: &str) {
    let x0 = vec![0.25; p.n()];
    let probe: Vec<f64> = (0..p.n())
        .map(|i| 0.3 * ((i * 7 % 11) as f64 / 11.0 - 0.5))
        .collect();
    let rep = check_derivatives(p, &probe, &DerivativeCheckSettings::default())
        .expect("derivative check");
    assert!(
        rep.passed(),
        "{label}: the test problem's derivatives are wrong: {rep:#?}"
    );
    let a = solve(p, &x0, settings(QpSolver::Clarabel));
    let b = solve(p, &x0, settings(QpSolver::Banded));
    assert_eq!(
        a.status,
        SqpStatus::Converged,
        "{label}: Clarabel {:?}",
        a.status
    );
    assert_eq!(
        b.status,
        SqpStatus::Converged,
        "{label}: banded {:?}",
        b.status
    );
    let active = {
        let mut h = vec![0.0; p.num_inequalities()];
        p.inequalities(&b.x, &mut h);
        h.iter().filter(|v| **v > -1e-6).count()
    };
    assert!(
        active >= 5,
        "{label}: the test problem should have active rows, has {active}"
    );
    assert!(
        max_violation(p, &b.x) <= 1e-8,
        "{label}: banded solution violates by {}",
        max_violation(p, &b.x)
    );
    assert!(
        b.x[0] == 0.25,
        "{label}: the fixed variable moved to {}",
        b.x[0]
    );
    let dx =
        a.x.iter()
            .zip(&b.x)
            .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
    assert!(dx <= 1e-5, "{label}: solutions differ by {dx:e}");
    let df = (a.objective - b.objective).abs() / a.objective.abs().max(1.0);
    assert!(
        df <= 1e-8,
        "{label}: objectives {} vs {}",
        a.objective,
        b.objective
    );
    // (the multipliers themselves need not agree: the active rows of these random
    // problems can be degenerate; `Converged` already checks each solver's KKT conditions)
    let dm = a
        .multipliers
        .ineq
        .iter()
        .zip(&b.multipliers.ineq)
        .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
    eprintln!("{label}: {active} active rows, |dx| {dx:.1e}, |df| {df:.1e}, |dmu| {dm:.1e}, banded {} QPs", b.qp_solves);
}

#[test]
fn stage_qps_match_clarabel() {
    for seed in 1..=6 {
        compare(&Stages::new(seed, 20, 4, false), &format!("QP seed {seed}"));
    }
}

#[test]
fn stage_nlps_match_clarabel() {
    for seed in 11..=14 {
        compare(&Stages::new(seed, 16, 5, true), &format!("NLP seed {seed}"));
    }
}

#[test]
fn an_elimination_order_changes_nothing_but_the_factorisation() {
    for seed in [2, 5] {
        compare(
            &Stages::new(seed, 20, 4, false).reversed_within_stages(),
            &format!("reordered QP seed {seed}"),
        );
    }
    compare(
        &Stages::new(12, 16, 5, true).reversed_within_stages(),
        "reordered NLP seed 12",
    );
    // and the same iterates as without it, up to round-off
    let (plain, reordered) = (
        Stages::new(13, 16, 5, true),
        Stages::new(13, 16, 5, true).reversed_within_stages(),
    );
    let x0 = vec![0.25; plain.n()];
    let a = solve(&plain, &x0, settings(QpSolver::Banded));
    let b = solve(&reordered, &x0, settings(QpSolver::Banded));
    assert_eq!(
        a.sqp_iterations, b.sqp_iterations,
        "the order changed the SQP's path"
    );
    let dx =
        a.x.iter()
            .zip(&b.x)
            .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
    assert!(dx <= 1e-8, "the order moved the solution by {dx:e}");
}

#[test]
fn an_invalid_elimination_order_is_rejected() {
    let cases: [(Vec<usize>, &str); 3] = [
        ((0..79).collect(), "79 entries"),
        (
            (0..80).map(|i| if i == 7 { 3 } else { i }).collect(),
            "variable 3 appears twice",
        ),
        (
            (0..80).map(|i| if i == 0 { 80 } else { i }).collect(),
            "entry 0 is variable 80",
        ),
    ];
    for (order, expected) in cases {
        let mut p = Stages::new(1, 20, 4, false);
        p.order = Some(order);
        match SqpSolver::new(&p, settings(QpSolver::Banded)) {
            Err(e @ SqpError::InvalidEliminationOrder { n: 80, .. }) => {
                assert!(
                    e.to_string().contains(expected),
                    "{e} should say {expected}"
                )
            }
            other => panic!("expected InvalidEliminationOrder, got {:?}", other.err()),
        }
    }
}

#[test]
fn hock_schittkowski_inequality_problems_with_the_banded_solver() {
    for p in common::hs_set().into_iter().filter(|p| p.meq == 0) {
        let res = solve(&p, &p.x0, settings(QpSolver::Banded));
        assert_eq!(res.status, SqpStatus::Converged, "{}", p.name);
        let err = (res.objective - p.fstar).abs() / p.fstar.abs().max(1.0);
        assert!(
            err <= 1e-6,
            "{}: f = {} vs f* = {}",
            p.name,
            res.objective,
            p.fstar
        );
    }
}

/// `x0 + x1 <= -1` and `x0 + x1 >= 1` through a nonlinear row: no feasible point. The
/// banded QP must report its linearisation infeasible so that the SQP goes elastic and
/// ends with `LocallyInfeasible`, as with Clarabel.
struct Contradiction;

impl NlpProblem for Contradiction {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_inequalities(&self) -> usize {
        2
    }
    fn objective(&self, x: &[f64]) -> f64 {
        0.5 * (x[0] * x[0] + x[1] * x[1])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        g.copy_from_slice(x);
    }
    fn inequalities(&self, x: &[f64], h: &mut [f64]) {
        h[0] = x[0] + x[1] + 1.0;
        h[1] = 1.0 - x[0] - x[1] + 0.1 * x[0] * x[0];
    }
    fn inequality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        vec![(0, 0), (0, 1), (1, 0), (1, 1)]
    }
    fn inequality_jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[1.0, 1.0, -1.0 + 0.2 * x[0], -1.0]);
    }
    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        vec![(0, 0), (1, 1)]
    }
    fn hessian_values(&self, _x: &[f64], s: f64, _l: &[f64], mu: &[f64], v: &mut [f64]) {
        v[0] = s + 0.2 * mu[1];
        v[1] = s;
    }
}

#[test]
fn infeasible_problem_is_reported_like_clarabel() {
    let x0 = [0.3, -0.2];
    let a = solve(&Contradiction, &x0, settings(QpSolver::Clarabel));
    let b = solve(&Contradiction, &x0, settings(QpSolver::Banded));
    assert_eq!(
        a.status,
        SqpStatus::LocallyInfeasible,
        "Clarabel: {:?}",
        a.status
    );
    assert_eq!(
        b.status,
        SqpStatus::LocallyInfeasible,
        "banded: {:?}",
        b.status
    );
    // both end at a least-infeasible point: the two rows' violations sum to their minimum
    let viol = |x: &[f64]| {
        let mut h = [0.0; 2];
        Contradiction.inequalities(x, &mut h);
        h[0].max(0.0) + h[1].max(0.0)
    };
    assert!(
        (viol(&a.x) - viol(&b.x)).abs() <= 1e-4,
        "violations {} vs {}",
        viol(&a.x),
        viol(&b.x)
    );
}

/// `x <= -1` and `x >= 1` with a nonlinear objective: every linearisation is infeasible,
/// so every SQP step comes from the elastic QP, until the l1 violation is stationary
/// (anywhere in `[-1, 1]`).
struct LinearContradiction;

impl NlpProblem for LinearContradiction {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_inequalities(&self) -> usize {
        2
    }
    fn objective(&self, x: &[f64]) -> f64 {
        x[0].powi(4) + (x[1] - 0.5).powi(2)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        g[0] = 4.0 * x[0].powi(3);
        g[1] = 2.0 * (x[1] - 0.5);
    }
    fn inequalities(&self, x: &[f64], h: &mut [f64]) {
        h[0] = x[0] + 1.0;
        h[1] = 1.0 - x[0];
    }
    fn inequality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        vec![(0, 0), (1, 0)]
    }
    fn inequality_jacobian_values(&self, _x: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[1.0, -1.0]);
    }
    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        vec![(0, 0), (1, 1)]
    }
    fn hessian_values(&self, x: &[f64], s: f64, _l: &[f64], _mu: &[f64], v: &mut [f64]) {
        v[0] = s * 12.0 * x[0] * x[0];
        v[1] = s * 2.0;
    }
}

/// The elastic budget: started far outside, the infeasible problem takes elastic steps
/// and ends `LocallyInfeasible`; with `max_leading_elastic_iterations = 1` it stops after
/// its first (elastic) iteration with `MaxIterations`. A problem that needs no elastic step
/// is unaffected by the smallest budget; zero is rejected by name.
#[test]
fn leading_elastic_budget_stops_an_infeasible_solve_early() {
    let x0 = [5.0, 0.0];
    for solver in [QpSolver::Clarabel, QpSolver::Banded] {
        let full = solve(
            &LinearContradiction,
            &x0,
            SqpSettings {
                record_history: true,
                ..settings(solver)
            },
        );
        assert_eq!(full.status, SqpStatus::LocallyInfeasible, "{solver:?}");
        assert!(
            !full.history.is_empty() && full.history.iter().all(|r| r.elastic),
            "{solver:?}: {:?}",
            full.history
        );
        let cut = solve(
            &LinearContradiction,
            &x0,
            SqpSettings {
                record_history: true,
                max_leading_elastic_iterations: 1,
                ..settings(solver)
            },
        );
        assert_eq!(cut.status, SqpStatus::MaxIterations, "{solver:?}");
        assert_eq!(cut.sqp_iterations, 1, "{solver:?}");
        assert!(cut.history[0].elastic);
    }
    let p = Stages::new(3, 12, 4, false);
    let x0 = vec![0.25; p.n()];
    let a = solve(&p, &x0, settings(QpSolver::Banded));
    let b = solve(
        &p,
        &x0,
        SqpSettings {
            max_leading_elastic_iterations: 1,
            ..settings(QpSolver::Banded)
        },
    );
    assert_eq!((a.status, a.sqp_iterations), (b.status, b.sqp_iterations));
    match SqpSolver::new(
        &p,
        SqpSettings {
            max_leading_elastic_iterations: 0,
            ..settings(QpSolver::Banded)
        },
    ) {
        Err(SqpError::InvalidSettings { name, .. }) => {
            assert_eq!(name, "max_leading_elastic_iterations")
        }
        other => panic!("expected InvalidSettings, got {:?}", other.err()),
    }
}

#[test]
fn equality_constraints_are_rejected_with_a_named_setting() {
    let p = common::hs7();
    let err = SqpSolver::new(&p, settings(QpSolver::Banded))
        .and_then(|mut s| s.solve(&p, &p.x0).map(|_| ()));
    match err {
        Err(SqpError::InvalidSettings { name, .. }) => assert_eq!(name, "qp.solver"),
        other => panic!("expected InvalidSettings for qp.solver, got {other:?}"),
    }
}

/// 8000 variables and one row coupling the first and the last: the band would be dense,
/// unless the elimination order puts the two side by side.
struct WideRow {
    order: Option<Vec<usize>>,
}

impl NlpProblem for WideRow {
    fn elimination_order(&self) -> Option<Vec<usize>> {
        self.order.clone()
    }
    fn num_variables(&self) -> usize {
        8000
    }
    fn num_inequalities(&self) -> usize {
        1
    }
    fn objective(&self, x: &[f64]) -> f64 {
        0.5 * x.iter().map(|v| v * v).sum::<f64>()
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        g.copy_from_slice(x);
    }
    fn inequalities(&self, x: &[f64], h: &mut [f64]) {
        h[0] = 1.0 - x[0] - x[7999];
    }
    fn inequality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        vec![(0, 0), (0, 7999)]
    }
    fn inequality_jacobian_values(&self, _x: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[-1.0, -1.0]);
    }
    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        (0..8000).map(|i| (i, i)).collect()
    }
    fn hessian_values(&self, _x: &[f64], s: f64, _l: &[f64], _m: &[f64], v: &mut [f64]) {
        v.fill(s);
    }
}

#[test]
fn a_too_wide_band_is_rejected_and_clarabel_solves_it() {
    let x0 = vec![0.0; 8000];
    let wide = WideRow { order: None };
    let mut solver = SqpSolver::new(&wide, settings(QpSolver::Banded)).expect("solver");
    match solver.solve(&wide, &x0) {
        Err(SqpError::InvalidSettings { name, reason }) => {
            assert_eq!(name, "qp.solver");
            assert!(reason.contains("5e7"), "{reason}");
        }
        other => panic!("expected InvalidSettings for qp.solver, got {other:?}"),
    }
    let res = solve(&wide, &x0, settings(QpSolver::Clarabel));
    assert_eq!(res.status, SqpStatus::Converged);
    assert!((res.x[0] - 0.5).abs() < 1e-6 && (res.x[7999] - 0.5).abs() < 1e-6);
    // eliminating variable 7999 right after variable 0 makes the band one wide
    let ordered = WideRow {
        order: Some([0, 7999].into_iter().chain(1..7999).collect()),
    };
    let res = solve(&ordered, &x0, settings(QpSolver::Banded));
    assert_eq!(res.status, SqpStatus::Converged);
    assert!(
        (res.x[0] - 0.5).abs() < 1e-6 && (res.x[7999] - 0.5).abs() < 1e-6,
        "x0 {} x7999 {}",
        res.x[0],
        res.x[7999]
    );
    assert!(res.x[1..7999].iter().all(|v| v.abs() < 1e-9));
}

fn interior_point_settings() -> SqpSettings {
    SqpSettings {
        method: NlpMethod::InteriorPoint,
        ..settings(QpSolver::Banded)
    }
}

/// The interior-point method on the NLP (`NlpMethod::InteriorPoint`) converges to the
/// SQP's solutions of the stage problems, linear and nonlinear rows alike, with every row
/// satisfied and the fixed variable in place, one factorisation per Newton iteration.
#[test]
fn the_interior_point_method_finds_the_sqp_solutions() {
    let problems = [
        (Stages::new(3, 20, 4, false), "QP seed 3"),
        (Stages::new(6, 20, 4, false), "QP seed 6"),
        (Stages::new(11, 16, 5, true), "NLP seed 11"),
        (Stages::new(14, 16, 5, true), "NLP seed 14"),
    ];
    for (p, label) in problems {
        let x0 = vec![0.25; p.n()];
        let sqp = solve(&p, &x0, settings(QpSolver::Banded));
        let ipm = solve(&p, &x0, interior_point_settings());
        assert_eq!(
            sqp.status,
            SqpStatus::Converged,
            "{label}: SQP {:?}",
            sqp.status
        );
        assert_eq!(
            ipm.status,
            SqpStatus::Converged,
            "{label}: interior point {:?}",
            ipm.status
        );
        assert!(
            max_violation(&p, &ipm.x) <= 1e-8,
            "{label}: violation {}",
            max_violation(&p, &ipm.x)
        );
        assert!(
            ipm.x[0] == 0.25,
            "{label}: the fixed variable moved to {}",
            ipm.x[0]
        );
        let dx = sqp
            .x
            .iter()
            .zip(&ipm.x)
            .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
        let df = (sqp.objective - ipm.objective).abs() / sqp.objective.abs().max(1.0);
        assert!(
            dx <= 1e-5 && df <= 1e-8,
            "{label}: |dx| {dx:e}, objectives {} vs {}",
            sqp.objective,
            ipm.objective
        );
        assert_eq!(
            ipm.factorisations(),
            ipm.newton_iterations,
            "{label}: one factorisation per Newton iteration"
        );
        assert_eq!(
            (ipm.method, ipm.sqp_iterations, ipm.qp_iterations),
            (NlpMethod::InteriorPoint, 0, 0),
            "{label}: the interior-point method runs no SQP iteration and no QP"
        );
        eprintln!(
            "{label}: interior point {} iterations, SQP {} QP iterations",
            ipm.newton_iterations, sqp.qp_iterations
        );
    }
}

#[test]
fn hock_schittkowski_inequality_problems_with_the_interior_point_method() {
    for p in common::hs_set().into_iter().filter(|p| p.meq == 0) {
        let res = solve(&p, &p.x0, interior_point_settings());
        assert_eq!(res.status, SqpStatus::Converged, "{}", p.name);
        let err = (res.objective - p.fstar).abs() / p.fstar.abs().max(1.0);
        assert!(
            err <= 1e-6,
            "{}: f = {} vs f* = {}",
            p.name,
            res.objective,
            p.fstar
        );
    }
}

/// A warm start at the solution with its multipliers converges at once; started from the
/// multipliers of a nearby problem, in a few iterations.
#[test]
fn the_interior_point_method_restarts_at_its_solution() {
    let p = Stages::new(12, 16, 5, true);
    let mut solver = SqpSolver::new(&p, interior_point_settings()).expect("solver");
    let first = solver.solve(&p, &vec![0.25; p.n()]).expect("solve");
    assert_eq!(first.status, SqpStatus::Converged);
    let again = solver
        .solve_warm(&p, &first.x, &first.multipliers)
        .expect("solve");
    assert_eq!(again.status, SqpStatus::Converged);
    assert!(
        again.newton_iterations <= 3,
        "{} iterations from the solution",
        again.newton_iterations
    );
    let df = (again.objective - first.objective).abs() / first.objective.abs().max(1.0);
    assert!(
        df <= 1e-8,
        "objective moved from {} to {}",
        first.objective,
        again.objective
    );
}

/// `interior_point_centred_warm_start`: a warm start from the solution and multipliers
/// of a nearby problem (another seed of the same stage shape, as an NMPC horizon starts
/// from the previous one) converges to the cold solution with and without the centring,
/// and a cold start is left as it is.
#[test]
fn a_centred_warm_start_converges_to_the_same_solution() {
    let centred = SqpSettings {
        interior_point_centred_warm_start: true,
        ..interior_point_settings()
    };
    for (seed, nearby) in [(12, 13), (11, 14)] {
        let (p, q) = (
            Stages::new(seed, 16, 5, true),
            Stages::new(nearby, 16, 5, true),
        );
        let x0 = vec![0.25; p.n()];
        let previous = solve(&q, &x0, interior_point_settings());
        let cold = solve(&p, &x0, interior_point_settings());
        assert_eq!(cold.status, SqpStatus::Converged);
        let cold_centred = solve(&p, &x0, centred.clone());
        assert_eq!(
            (cold_centred.newton_iterations, cold_centred.x.clone()),
            (cold.newton_iterations, cold.x.clone()),
            "seed {seed}: the cold start changed"
        );
        for s in [interior_point_settings(), centred.clone()] {
            let label = if s.interior_point_centred_warm_start {
                "centred"
            } else {
                "plain"
            };
            let mut solver = SqpSolver::new(&p, s).expect("solver");
            let warm = solver
                .solve_warm(&p, &previous.x, &previous.multipliers)
                .expect("solve");
            assert_eq!(warm.status, SqpStatus::Converged, "seed {seed}, {label}");
            assert!(
                max_violation(&p, &warm.x) <= 1e-8,
                "seed {seed}, {label}: violation {}",
                max_violation(&p, &warm.x)
            );
            let dx = cold
                .x
                .iter()
                .zip(&warm.x)
                .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
            let df = (cold.objective - warm.objective).abs() / cold.objective.abs().max(1.0);
            assert!(
                dx <= 1e-5 && df <= 1e-8,
                "seed {seed}, {label}: |dx| {dx:e}, objectives {} vs {}",
                cold.objective,
                warm.objective
            );
            eprintln!(
                "seed {seed}, {label}: {} iterations from the nearby solution (cold {})",
                warm.newton_iterations, cold.newton_iterations
            );
        }
    }
}

/// An infeasible problem is never reported converged, and its iterate is finite.
#[test]
fn the_interior_point_method_does_not_pretend_on_an_infeasible_problem() {
    for x0 in [[0.3, -0.2], [5.0, 5.0]] {
        let r = solve(&Contradiction, &x0, interior_point_settings());
        assert_ne!(r.status, SqpStatus::Converged, "from {x0:?}");
        assert!(r.x.iter().all(|v| v.is_finite()), "from {x0:?}: {:?}", r.x);
        assert!(
            r.residuals.feasibility > 1e-3,
            "from {x0:?}: violation {}",
            r.residuals.feasibility
        );
    }
}

/// The interior-point method needs the banded normal equations and a Hessian it can use
/// as it is (no BFGS updates): other settings are rejected by name.
#[test]
fn the_interior_point_method_rejects_settings_it_cannot_use() {
    let p = Stages::new(1, 6, 3, false);
    let x0 = vec![0.25; p.n()];
    let cases = [
        (
            SqpSettings {
                method: NlpMethod::InteriorPoint,
                ..settings(QpSolver::Clarabel)
            },
            "QpSolver::Banded",
        ),
        (
            SqpSettings {
                hessian: HessianMode::DampedBfgs,
                ..interior_point_settings()
            },
            "BFGS",
        ),
    ];
    for (s, expected) in cases {
        let mut solver = SqpSolver::new(&p, s).expect("solver");
        match solver.solve(&p, &x0) {
            Err(e @ SqpError::InvalidSettings { name: "method", .. }) => {
                assert!(e.to_string().contains(expected), "{e}")
            }
            other => panic!("expected InvalidSettings for method, got {other:?}"),
        }
    }
}

/// `interior_point_stall_iterations`: on the contradictory rows the violation never
/// halves, so with the setting at 2 the solve ends after 2 iterations with
/// `NoFeasibilityProgress`; by default it runs on until its multipliers diverge
/// (`LocallyInfeasible`, 3 iterations). A feasible start never stalls: the stage NLP from
/// a feasible point converges with the setting at 1.
#[test]
fn a_stalled_infeasible_start_is_given_up_when_asked() {
    let x0 = [0.3, -0.2];
    let stalled = solve(
        &Contradiction,
        &x0,
        SqpSettings {
            interior_point_stall_iterations: 2,
            ..interior_point_settings()
        },
    );
    assert_eq!(stalled.status, SqpStatus::NoFeasibilityProgress);
    assert_eq!(stalled.newton_iterations, 2);
    let full = solve(&Contradiction, &x0, interior_point_settings());
    assert_eq!(full.status, SqpStatus::LocallyInfeasible);
    assert!(full.newton_iterations > 2);
    let p = Stages::new(11, 16, 5, true);
    let x0 = vec![0.25; p.n()];
    assert_eq!(max_violation(&p, &x0), 0.0);
    let r = solve(
        &p,
        &x0,
        SqpSettings {
            interior_point_stall_iterations: 1,
            ..interior_point_settings()
        },
    );
    assert_eq!(r.status, SqpStatus::Converged);
}

/// The interior-point method as a solver of its own gives, bit for bit, what an
/// `SqpSolver` with `method: InteriorPoint` hands it.
#[test]
fn the_interior_point_solver_is_what_the_method_setting_runs() {
    let p = Stages::new(12, 16, 5, true);
    let x0 = vec![0.25; p.n()];
    let via_sqp_solver = solve(&p, &x0, interior_point_settings());
    let mut ip = InteriorPointSolver::new(&p, interior_point_settings()).expect("solver");
    let own = ip.solve(&p, &x0).expect("solve");
    assert_eq!(own.status, SqpStatus::Converged);
    assert_eq!(
        (own.status, own.newton_iterations, &own.x),
        (
            via_sqp_solver.status,
            via_sqp_solver.newton_iterations,
            &via_sqp_solver.x
        )
    );
}
