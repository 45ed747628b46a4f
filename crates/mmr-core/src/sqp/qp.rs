//! The QP subproblems: the Clarabel wrapper, and the dispatch to it or to the banded
//! solver ([`super::banded`]).
//!
//! Clarabel solves `min ½ yᵀPy + qᵀy  s.t.  A y + s = b, s ∈ K`. The SQP step QP in the
//! variable `d` has the rows (top to bottom)
//!
//! | rows | cone | meaning |
//! |---|---|---|
//! | equalities | zero | `J_g d = -g` (elastic: `J_g d - p + n = -g`) |
//! | fixed variables | zero | `d_j = 0` when `lower_j == upper_j` |
//! | inequalities | nonneg | `J_h d <= -h` (elastic: `J_h d - t <= -h`) |
//! | finite upper bounds | nonneg | `d_j <= upper_j - x_j` |
//! | finite lower bounds | nonneg | `-d_j <= x_j - lower_j` |
//! | elastic only | nonneg | `p, n, t >= 0` |
//!
//! The elastic QP adds `ρ (1ᵀp + 1ᵀn + 1ᵀt)` to the objective. The pattern of `P` and `A`
//! is fixed, so a built Clarabel solver is reused through `update_P/q/A/b` (presolve and
//! structural-zero dropping are off, which these updates require).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::banded::{bandwidth, BandedQp};
use super::problem::PatternEntry;
use super::settings::{QpSettings, QpSolver};
use super::sparse::CscPattern;
use super::status::SqpError;

/// Largest band matrix (`n x (bandwidth + 1)` entries, 400 MB) the banded QP solver builds.
const MAX_BAND_ENTRIES: usize = 50_000_000;

/// Magnitude from which a bound counts as infinite.
pub(crate) const INF_BOUND: f64 = 1e20;

/// Which variables carry which bound rows.
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct BoundLayout {
    pub fixed: Vec<usize>,
    pub upper: Vec<usize>,
    pub lower: Vec<usize>,
}

impl BoundLayout {
    pub fn classify(lower: &[f64], upper: &[f64]) -> Self {
        let mut l = BoundLayout::default();
        for (j, (&lo, &up)) in lower.iter().zip(upper).enumerate() {
            if lo == up {
                l.fixed.push(j);
                continue;
            }
            if up < INF_BOUND {
                l.upper.push(j);
            }
            if lo > -INF_BOUND {
                l.lower.push(j);
            }
        }
        l
    }
}

/// What changed since the last QP solve (decides which `update_*` calls are made).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Changed {
    pub p: bool,
    pub a: bool,
    pub q: bool,
    pub b: bool,
}

impl Changed {
    pub const ALL: Changed = Changed {
        p: true,
        a: true,
        q: true,
        b: true,
    };
    pub const B: Changed = Changed {
        p: false,
        a: false,
        q: false,
        b: true,
    };
    pub const Q: Changed = Changed {
        p: false,
        a: false,
        q: true,
        b: false,
    };
}

/// Outcome of one QP solve.
#[derive(Clone, Copy, Debug)]
pub(crate) struct QpOutcome {
    pub status: SolverStatus,
    pub iterations: u32,
    pub rebuilds: usize,
}

pub(crate) struct ClarabelQp {
    n: usize,
    meq: usize,
    mineq: usize,
    r_ineq: usize,
    r_up: usize,
    r_lo: usize,
    layout: BoundLayout,
    p: CscMatrix<f64>,
    a: CscMatrix<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    jg_pos: Vec<usize>,
    jh_pos: Vec<usize>,
    solver: Option<DefaultSolver<f64>>,
    /// Tolerance the solver currently runs with.
    tol: f64,
}

fn clarabel_settings(s: &QpSettings, tol: f64) -> DefaultSettings<f64> {
    let mut c = DefaultSettings::<f64>::default();
    c.verbose = s.verbose;
    c.presolve_enable = false;
    c.input_sparse_dropzeros = false;
    c.tol_feas = tol.min(s.tol_feas);
    c.tol_gap_abs = tol.min(s.tol_gap_abs);
    c.tol_gap_rel = tol.min(s.tol_gap_rel);
    c.max_iter = s.max_iter;
    c.iterative_refinement_enable = s.iterative_refinement_enable;
    c.iterative_refinement_reltol = s.iterative_refinement_reltol;
    c.iterative_refinement_abstol = s.iterative_refinement_abstol;
    c.iterative_refinement_max_iter = s.iterative_refinement_max_iter;
    c.equilibrate_enable = s.equilibrate_enable;
    c.direct_solve_method = s.direct_solve_method.clone();
    c
}

impl ClarabelQp {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        n: usize,
        meq: usize,
        mineq: usize,
        layout: &BoundLayout,
        jg_pattern: &[PatternEntry],
        jh_pattern: &[PatternEntry],
        hess_pattern: &CscPattern,
        elastic: bool,
    ) -> Self {
        let nfix = layout.fixed.len();
        let r_ineq = meq + nfix;
        let r_up = r_ineq + mineq;
        let r_lo = r_up + layout.upper.len();
        let r_el = r_lo + layout.lower.len();
        let nslack = if elastic { 2 * meq + mineq } else { 0 };
        let nv = n + nslack;
        let nrows = r_el + nslack;

        // P: the n x n Hessian pattern, padded with empty slack columns
        let mut colptr = hess_pattern.colptr.clone();
        let last = *colptr.last().unwrap_or(&0);
        colptr.extend(std::iter::repeat_n(last, nslack));
        let p = CscMatrix::new(
            nv,
            nv,
            colptr,
            hess_pattern.rowval.clone(),
            vec![0.0; hess_pattern.nnz()],
        );

        // A
        let mut entries: Vec<PatternEntry> = Vec::new();
        let mut constants: Vec<(PatternEntry, f64)> = Vec::new();
        entries.extend_from_slice(jg_pattern);
        entries.extend(jh_pattern.iter().map(|&(r, c)| (r_ineq + r, c)));
        for (k, &j) in layout.fixed.iter().enumerate() {
            constants.push(((meq + k, j), 1.0));
        }
        for (k, &j) in layout.upper.iter().enumerate() {
            constants.push(((r_up + k, j), 1.0));
        }
        for (k, &j) in layout.lower.iter().enumerate() {
            constants.push(((r_lo + k, j), -1.0));
        }
        if elastic {
            for i in 0..meq {
                constants.push(((i, n + i), -1.0));
                constants.push(((i, n + meq + i), 1.0));
            }
            for i in 0..mineq {
                constants.push(((r_ineq + i, n + 2 * meq + i), -1.0));
            }
            for k in 0..nslack {
                constants.push(((r_el + k, n + k), -1.0));
            }
        }
        entries.extend(constants.iter().map(|&(e, _)| e));
        let pat = CscPattern::from_entries(nrows, nv, &entries);
        let jg_pos = pat.positions(jg_pattern);
        let jh_pos = pat.positions(
            &jh_pattern
                .iter()
                .map(|&(r, c)| (r_ineq + r, c))
                .collect::<Vec<_>>(),
        );
        let mut a = pat.to_clarabel();
        for &((r, c), v) in &constants {
            if let Some(pos) = pat.position(r, c) {
                a.nzval[pos] = v;
            }
        }
        let mut cones = Vec::new();
        if meq + nfix > 0 {
            cones.push(SupportedConeT::ZeroConeT(meq + nfix));
        }
        if nrows > meq + nfix {
            cones.push(SupportedConeT::NonnegativeConeT(nrows - meq - nfix));
        }
        Self {
            n,
            meq,
            mineq,
            r_ineq,
            r_up,
            r_lo,
            layout: layout.clone(),
            p,
            a,
            q: vec![0.0; nv],
            b: vec![0.0; nrows],
            cones,
            jg_pos,
            jh_pos,
            solver: None,
            tol: f64::INFINITY,
        }
    }

    pub fn set_hessian(&mut self, values: &[f64]) {
        self.p.nzval.copy_from_slice(values);
    }

    pub fn set_jacobians(&mut self, jg_vals: &[f64], jh_vals: &[f64]) {
        for &p in self.jg_pos.iter().chain(&self.jh_pos) {
            self.a.nzval[p] = 0.0;
        }
        for (&p, &v) in self.jg_pos.iter().zip(jg_vals) {
            self.a.nzval[p] += v;
        }
        for (&p, &v) in self.jh_pos.iter().zip(jh_vals) {
            self.a.nzval[p] += v;
        }
    }

    pub fn set_q(&mut self, grad: &[f64], rho: f64) {
        self.q[..self.n].copy_from_slice(grad);
        for v in &mut self.q[self.n..] {
            *v = rho;
        }
    }

    /// Constraint rows: `g`, `h` are the constants of the linearisation.
    pub fn set_b(&mut self, g: &[f64], h: &[f64], x: &[f64], lower: &[f64], upper: &[f64]) {
        for i in 0..self.meq {
            self.b[i] = -g[i];
        }
        for (k, &j) in self.layout.fixed.iter().enumerate() {
            self.b[self.meq + k] = upper[j] - x[j];
        }
        for i in 0..self.mineq {
            self.b[self.r_ineq + i] = -h[i];
        }
        for (k, &j) in self.layout.upper.iter().enumerate() {
            self.b[self.r_up + k] = (upper[j] - x[j]).max(0.0);
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            self.b[self.r_lo + k] = (x[j] - lower[j]).max(0.0);
        }
        // elastic sign rows keep b = 0
    }

    fn build(&mut self, settings: &QpSettings) -> Result<(), SqpError> {
        let s = DefaultSolver::new(
            &self.p,
            &self.q,
            &self.a,
            &self.b,
            &self.cones,
            clarabel_settings(settings, self.tol),
        )
        .map_err(|e| SqpError::QpSetup(e.to_string()))?;
        self.solver = Some(s);
        Ok(())
    }

    fn push_updates(&mut self, changed: Changed) -> bool {
        let Some(s) = self.solver.as_mut() else {
            return false;
        };
        (!changed.p || s.update_P(&self.p.nzval).is_ok())
            && (!changed.a || s.update_A(&self.a.nzval).is_ok())
            && (!changed.q || s.update_q(&self.q).is_ok())
            && (!changed.b || s.update_b(&self.b).is_ok())
    }

    fn status_ok(status: SolverStatus, settings: &QpSettings) -> bool {
        matches!(status, SolverStatus::Solved)
            || (settings.accept_almost_solved && status == SolverStatus::AlmostSolved)
            || matches!(
                status,
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
            )
    }

    /// Solves the QP with the current data. Reuses the Clarabel solver via data updates
    /// when possible; rebuilds it (fresh equilibration) if the updates are refused or the
    /// solve fails numerically, once.
    ///
    /// `tol` caps Clarabel's `tol_feas`/`tol_gap_*` (adaptive accuracy); a change of the
    /// cap is passed on with `update_settings`.
    pub fn solve(
        &mut self,
        settings: &QpSettings,
        changed: Changed,
        tol: f64,
    ) -> Result<QpOutcome, SqpError> {
        if tol != self.tol {
            self.tol = tol;
            if let Some(s) = self.solver.as_mut() {
                if s.update_settings(clarabel_settings(settings, tol)).is_err() {
                    self.solver = None;
                }
            }
        }
        let mut rebuilds = 0;
        if !self.push_updates(changed) {
            self.build(settings)?;
            rebuilds += 1;
        }
        let (status, iterations) = self.run();
        if Self::status_ok(status, settings) || rebuilds > 0 {
            return Ok(QpOutcome {
                status,
                iterations,
                rebuilds,
            });
        }
        // numerical trouble with a reused solver: rebuild (new scaling) and retry once
        self.build(settings)?;
        rebuilds += 1;
        let (status2, it2) = self.run();
        Ok(QpOutcome {
            status: status2,
            iterations: iterations + it2,
            rebuilds,
        })
    }

    fn run(&mut self) -> (SolverStatus, u32) {
        match self.solver.as_mut() {
            Some(s) => {
                s.solve();
                (s.solution.status, s.solution.iterations)
            }
            None => (SolverStatus::Unsolved, 0),
        }
    }

    /// Primal solution (length `n + slacks`).
    pub fn y(&self) -> &[f64] {
        match self.solver.as_ref() {
            Some(s) => &s.solution.x,
            None => &[],
        }
    }

    /// Sum of elastic slacks (linearised l1 infeasibility of the step).
    pub fn slack_sum(&self) -> f64 {
        let y = self.y();
        if y.len() <= self.n {
            return 0.0;
        }
        y[self.n..].iter().map(|v| v.max(0.0)).sum()
    }

    /// Copies the step and the multipliers out of the last solution.
    /// `slack` receives the QP slacks `-h - J_h d (+ t)` of the inequality rows.
    #[allow(clippy::too_many_arguments)]
    pub fn extract(
        &self,
        d: &mut [f64],
        lam: &mut [f64],
        mu: &mut [f64],
        slack: &mut [f64],
        zl: &mut [f64],
        zu: &mut [f64],
    ) {
        let Some(s) = self.solver.as_ref() else {
            return;
        };
        let (x, z) = (&s.solution.x, &s.solution.z);
        d.copy_from_slice(&x[..self.n]);
        lam.copy_from_slice(&z[..self.meq]);
        for (i, m) in mu.iter_mut().enumerate() {
            *m = z[self.r_ineq + i].max(0.0);
        }
        for (i, sl) in slack.iter_mut().enumerate() {
            *sl = s.solution.s[self.r_ineq + i];
        }
        zl.fill(0.0);
        zu.fill(0.0);
        for (k, &j) in self.layout.fixed.iter().enumerate() {
            let v = z[self.meq + k];
            if v >= 0.0 {
                zu[j] = v;
            } else {
                zl[j] = -v;
            }
        }
        for (k, &j) in self.layout.upper.iter().enumerate() {
            zu[j] += z[self.r_up + k].max(0.0);
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            zl[j] += z[self.r_lo + k].max(0.0);
        }
    }
}

/// The step QP, solved by Clarabel or by the banded interior-point method
/// ([`QpSolver`](super::QpSolver)).
pub(crate) enum QpSubproblem {
    Clarabel(ClarabelQp),
    Banded(Box<BandedQp>),
}

impl QpSubproblem {
    /// Builds the QP for the chosen solver. The banded solver needs a problem without
    /// equality constraints.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        solver: QpSolver,
        n: usize,
        meq: usize,
        mineq: usize,
        layout: &BoundLayout,
        jg_pattern: &[PatternEntry],
        jh_pattern: &[PatternEntry],
        hess_pattern: &CscPattern,
        band_pos: &[usize],
        elastic: bool,
    ) -> Result<Self, SqpError> {
        match solver {
            QpSolver::Clarabel => Ok(Self::Clarabel(ClarabelQp::new(
                n,
                meq,
                mineq,
                layout,
                jg_pattern,
                jh_pattern,
                hess_pattern,
                elastic,
            ))),
            QpSolver::Banded => {
                if meq > 0 {
                    return Err(SqpError::InvalidSettings {
                        name: "qp.solver",
                        reason: "the banded QP solver handles inequality constraints only; use QpSolver::Clarabel",
                    });
                }
                let bw =
                    bandwidth(jh_pattern, mineq, hess_pattern, band_pos).min(n.saturating_sub(1));
                if n.saturating_mul(bw + 1) > MAX_BAND_ENTRIES {
                    return Err(SqpError::InvalidSettings {
                        name: "qp.solver",
                        reason: "the banded QP solver's band matrix (variables x bandwidth) would exceed 5e7 entries: order the variables stage by stage (NlpProblem::elimination_order) or use QpSolver::Clarabel",
                    });
                }
                Ok(Self::Banded(Box::new(BandedQp::new(
                    n,
                    mineq,
                    layout,
                    jh_pattern,
                    hess_pattern,
                    band_pos,
                    bw,
                    elastic,
                ))))
            }
        }
    }

    pub fn set_hessian(&mut self, values: &[f64]) {
        match self {
            Self::Clarabel(q) => q.set_hessian(values),
            Self::Banded(q) => q.set_hessian(values),
        }
    }

    pub fn set_jacobians(&mut self, jg_vals: &[f64], jh_vals: &[f64]) {
        match self {
            Self::Clarabel(q) => q.set_jacobians(jg_vals, jh_vals),
            Self::Banded(q) => q.set_jacobian(jh_vals),
        }
    }

    pub fn set_q(&mut self, grad: &[f64], rho: f64) {
        match self {
            Self::Clarabel(q) => q.set_q(grad, rho),
            Self::Banded(q) => q.set_q(grad, rho),
        }
    }

    pub fn set_b(&mut self, g: &[f64], h: &[f64], x: &[f64], lower: &[f64], upper: &[f64]) {
        match self {
            Self::Clarabel(q) => q.set_b(g, h, x, lower, upper),
            Self::Banded(q) => q.set_b(h, x, lower, upper),
        }
    }

    pub fn solve(
        &mut self,
        settings: &QpSettings,
        changed: Changed,
        tol: f64,
    ) -> Result<QpOutcome, SqpError> {
        match self {
            Self::Clarabel(q) => q.solve(settings, changed, tol),
            Self::Banded(q) => Ok(q.solve(settings, tol)),
        }
    }

    /// The step `d` of the last solution (length `n`).
    pub fn step(&self) -> &[f64] {
        match self {
            Self::Clarabel(q) => {
                let y = q.y();
                &y[..q.n.min(y.len())]
            }
            Self::Banded(q) => q.step(),
        }
    }

    /// Multiplier guess `(μ, z_lower, z_upper)` for the next solves, used by the banded
    /// solver's start point (Clarabel, a homogeneous embedding, takes no warm start).
    pub fn set_dual_hint(&mut self, hint: Option<(&[f64], &[f64], &[f64])>) {
        if let Self::Banded(q) = self {
            q.set_dual_hint(hint);
        }
    }

    pub fn slack_sum(&self) -> f64 {
        match self {
            Self::Clarabel(q) => q.slack_sum(),
            Self::Banded(q) => q.slack_sum(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub fn extract(
        &self,
        d: &mut [f64],
        lam: &mut [f64],
        mu: &mut [f64],
        slack: &mut [f64],
        zl: &mut [f64],
        zu: &mut [f64],
    ) {
        match self {
            Self::Clarabel(q) => q.extract(d, lam, mu, slack, zl, zu),
            Self::Banded(q) => q.extract(d, mu, slack, zl, zu),
        }
    }
}
