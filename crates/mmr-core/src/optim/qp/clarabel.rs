//! The Clarabel back-end of the step QP: the QP in Clarabel's conic form
//! `min ½ yᵀPy + qᵀy  s.t.  A y + s = b, s ∈ K` on a fixed CSC pattern (row layout in the
//! [parent module](super)), built once and then updated through `update_P/q/A/b`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::{BoundLayout, Changed, QpOutcome, QpStatus};
use crate::optim::problem::PatternEntry;
use crate::optim::settings::QpSettings;
use crate::optim::sparse::CscPattern;
use crate::optim::status::SqpError;

/// The step QP in Clarabel's form, with the Clarabel solver once built.
pub(crate) struct ClarabelQp {
    pub(super) n: usize,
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
    DefaultSettings::<f64> {
        verbose: s.verbose,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        tol_feas: tol.min(s.tol_feas),
        tol_gap_abs: tol.min(s.tol_gap_abs),
        tol_gap_rel: tol.min(s.tol_gap_rel),
        max_iter: s.max_iter,
        iterative_refinement_enable: s.iterative_refinement_enable,
        iterative_refinement_reltol: s.iterative_refinement_reltol,
        iterative_refinement_abstol: s.iterative_refinement_abstol,
        iterative_refinement_max_iter: s.iterative_refinement_max_iter,
        equilibrate_enable: s.equilibrate_enable,
        direct_solve_method: s.direct_solve_method.clone(),
        ..DefaultSettings::<f64>::default()
    }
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

    fn status_ok(status: QpStatus, settings: &QpSettings) -> bool {
        matches!(status, QpStatus::Solved)
            || (settings.accept_almost_solved && status == QpStatus::AlmostSolved)
            || matches!(
                status,
                QpStatus::PrimalInfeasible | QpStatus::AlmostPrimalInfeasible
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

    fn run(&mut self) -> (QpStatus, u32) {
        match self.solver.as_mut() {
            Some(s) => {
                s.solve();
                (QpStatus::from(s.solution.status), s.solution.iterations)
            }
            None => (QpStatus::Unsolved, 0),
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

impl From<SolverStatus> for QpStatus {
    /// Clarabel's status, variant for variant.
    fn from(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Unsolved => QpStatus::Unsolved,
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::PrimalInfeasible => QpStatus::PrimalInfeasible,
            SolverStatus::DualInfeasible => QpStatus::DualInfeasible,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::AlmostPrimalInfeasible => QpStatus::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible => QpStatus::AlmostDualInfeasible,
            SolverStatus::MaxIterations => QpStatus::MaxIterations,
            SolverStatus::MaxTime => QpStatus::MaxTime,
            SolverStatus::NumericalError => QpStatus::NumericalError,
            SolverStatus::InsufficientProgress => QpStatus::InsufficientProgress,
            SolverStatus::CallbackTerminated => QpStatus::CallbackTerminated,
        }
    }
}
