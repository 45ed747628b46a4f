//! The NMPC horizon problem (grasp-reduced coordinates) against finite differences and
//! against the formation model: cost residuals, gradient, rate/static/dynamic inequality
//! Jacobians and the Lagrangian Hessian agree with finite differences; the expanded states satisfy the
//! grasp constraints exactly; the eliminated inputs are the first-order model; the active
//! set counts the rows and bounds at their limits.

use mmr_core::formation::{FormationModel, TeamConfig};
use mmr_core::nmpc::{HorizonProblem, PredictedCircle, Weights};
use mmr_core::optim::{check_derivatives, DerivativeCheckSettings, NlpProblem};

fn problem(team: &TeamConfig) -> (HorizonProblem, Vec<f64>) {
    let model = FormationModel::new(team).unwrap();
    let n = model.n_robots();
    let arms = vec![[0.1, 0.2, 0.05]; n];
    let x0 = model
        .formation_from_object_pose([1.0, 2.0, 0.3], &arms)
        .unwrap();
    let nh = 4;
    let weights = Weights {
        input: [0.05, 0.05, 0.25, 2.5, 2.5, 2.5],
        tracking: [0.01, 0.01],
        terminal: 1e3,
    };
    let mut p =
        HorizonProblem::new(model.clone(), nh, 0.25, 4, 2, 0.05, 0.1, weights, &x0).unwrap();
    p.set_reference(&[[1.1, 2.0], [1.2, 2.1], [1.3, 2.1], [1.4, 2.2]])
        .unwrap();
    for k in 1..=nh {
        p.set_polygon(
            k,
            &[([1.0, 0.0], 4.0), ([0.0, 1.0], 4.0), ([-0.6, -0.8], 1.0)],
        )
        .unwrap();
    }
    // one active obstacle close by, one inactive slot
    let circles: Vec<PredictedCircle> = (1..=nh)
        .map(|k| PredictedCircle {
            centre: [1.6 + 0.05 * k as f64, 2.3],
            radius: 0.25,
        })
        .collect();
    p.set_dynamic(0, Some(&circles)).unwrap();
    p.set_dynamic(1, None).unwrap();
    // a point off the start, with varied joints, so every term is non-trivial
    let mut z = Vec::new();
    for k in 1..=nh {
        let x = model
            .formation_from_object_pose(
                [
                    1.0 + 0.05 * k as f64,
                    2.0 + 0.02 * k as f64,
                    0.3 + 0.04 * k as f64,
                ],
                &vec![[0.15, 0.21, 0.1]; n],
            )
            .unwrap();
        let mut zk = p.reduce(&x).unwrap();
        for (j, v) in zk.iter_mut().enumerate() {
            *v += 1e-3 * ((j * 7 + k * 3) % 11) as f64;
        }
        z.extend(zk);
    }
    (p, z)
}

#[test]
fn nmpc_derivatives_match_finite_differences() {
    for team in [TeamConfig::default(), TeamConfig::hardware()] {
        let (p, z) = problem(&team);
        let m = p.num_inequalities();
        let mu: Vec<f64> = (0..m).map(|i| 0.5 + (i % 5) as f64 * 0.3).collect();
        let settings = DerivativeCheckSettings {
            mu: Some(mu),
            tolerance: 1e-5,
            ..Default::default()
        };
        let report = check_derivatives(&p, &z, &settings).unwrap();
        assert!(report.passed(), "{report:#?}");
        assert!(
            report.gradient.checked
                && report.inequality_jacobian.checked
                && report.residual_jacobian.checked
                && report.hessian.checked
        );
        // the obstacle rows are active and really depend on the arm joints
        let mut h = vec![0.0; p.num_inequalities()];
        p.inequalities(&z, &mut h);
        assert!(
            h.iter().any(|v| *v > 0.0),
            "the test point should violate some obstacle row"
        );
    }
}

#[test]
fn expanded_states_hold_the_grasp_exactly() {
    for team in [TeamConfig::default(), TeamConfig::hardware()] {
        let (p, z) = problem(&team);
        let model = p.model();
        for (k, x) in p.states(&z).iter().enumerate() {
            assert!(model.grasp_residual(x).unwrap() < 1e-12, "step {k}");
        }
        // reduce . expand is the identity
        let x1 = &p.states(&z)[1];
        let back = p.expand(&p.reduce(x1).unwrap()).unwrap();
        for (a, b) in back.iter().zip(x1) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}

#[test]
fn eliminated_inputs_are_the_first_order_model() {
    let (p, z) = problem(&TeamConfig::default());
    let states = p.states(&z);
    let u = p.controls(&z);
    for k in 0..p.steps() {
        for j in 0..u[k].len() {
            let next = states[k][3 + j] + p.step_s() * u[k][j];
            assert!((next - states[k + 1][3 + j]).abs() < 1e-12);
        }
    }
}

#[test]
fn objective_is_the_paper_cost() {
    // f = sum u' W_u u + sum_{k<Nh} e' W_e e + W_Nh |e^Nh|^2, from the expanded states
    let (p, z) = problem(&TeamConfig::hardware());
    let w = p.weights();
    let states = p.states(&z);
    let u = p.controls(&z);
    let mut f = 0.0;
    for uk in &u {
        for (j, v) in uk.iter().enumerate() {
            f += w.input[j % 6] * v * v;
        }
    }
    for k in 1..=p.steps() {
        let e = [
            states[k][0] - p.reference()[k - 1][0],
            states[k][1] - p.reference()[k - 1][1],
        ];
        f += if k == p.steps() {
            w.terminal * (e[0] * e[0] + e[1] * e[1])
        } else {
            w.tracking[0] * e[0] * e[0] + w.tracking[1] * e[1] * e[1]
        };
    }
    assert!(
        (p.objective(&z) - f).abs() <= 1e-10 * f.abs().max(1.0),
        "{} vs {f}",
        p.objective(&z)
    );
}

/// The clearance back-off tightens exactly the obstacle rows, by exactly its value per
/// step: a static row grows by `delta_k`, a dynamic row `(r + d)^2 - dist^2` by
/// `(r + d + eps_k)^2 - (r + d)^2`; rate rows are untouched; bad input is rejected.
#[test]
fn backoff_tightens_the_obstacle_rows_by_its_value() {
    let (mut p, z) = problem(&TeamConfig::hardware());
    let n = p.model().n_robots();
    let m = p.num_inequalities();
    let mut h0 = vec![0.0; m];
    p.inequalities(&z, &mut h0);
    let (delta, eps) = ([0.005, 0.01, 0.01, 0.02], [0.0, 0.03, 0.03, 0.03]);
    p.set_backoff(&delta, &eps).unwrap();
    assert_eq!(p.backoff(), (&delta[..], &eps[..]));
    let mut h1 = vec![0.0; m];
    p.inequalities(&z, &mut h1);
    let (ra, rb, _) = p.inequality_blocks();
    let per_step = (n + 1) * p.faces_per_step();
    for i in 0..ra {
        assert_eq!(h0[i], h1[i], "rate row {i} changed");
    }
    for i in ra..ra + rb {
        let k = (i - ra) / per_step;
        let expected = if h0[i] == -1.0 { 0.0 } else { delta[k] };
        assert!(
            (h1[i] - h0[i] - expected).abs() < 1e-12,
            "static row {i} (step {}): {} -> {}",
            k + 1,
            h0[i],
            h1[i]
        );
    }
    // slot 0 is sensed: its rows for step k hold (r + d)^2 - dist^2
    let rows_per = 2 * n + 1;
    for k in 0..p.steps() {
        for j in 0..rows_per {
            let i = ra + rb + k * rows_per + j;
            let dist2_plus = h0[i]; // (r + d)^2 - dist^2
                                    // circle j: base j < n, the object j = n, arm j - n - 1 > n
            let r = if j < n {
                p.model().r_base()
            } else if j == n {
                p.model().r_obj()
            } else {
                p.model().r_arm()
            };
            let rs = 0.25 + r + p.d_safe_dyn();
            let expected = (rs + eps[k]).powi(2) - rs * rs;
            assert!(
                (h1[i] - dist2_plus - expected).abs() < 1e-12,
                "dynamic row {i} (step {}): {} -> {}",
                k + 1,
                h0[i],
                h1[i]
            );
        }
    }
    assert!(p.set_backoff(&delta[..3], &eps).is_err());
    let e = p
        .set_backoff(&[0.0, -0.01, 0.0, 0.0], &eps)
        .unwrap_err()
        .to_string();
    assert!(e.contains("static clearance back-off of step 2"), "{e}");
    let e = p
        .set_backoff(&delta, &[0.0, 0.0, f64::NAN, 0.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("dynamic clearance back-off of step 3"), "{e}");
}

#[test]
fn active_set_marks_rows_and_bounds_at_their_limits() {
    let tol = 1e-4;
    for team in [TeamConfig::default(), TeamConfig::hardware()] {
        let (p, mut z) = problem(&team);
        let (m, nv) = (p.num_inequalities(), p.num_variables());
        let (mut lower, mut upper) = (vec![0.0; nv], vec![0.0; nv]);
        p.variable_bounds(&mut lower, &mut upper);
        let free: Vec<usize> = (0..nv).filter(|&j| lower[j] < upper[j]).collect();
        let finite: Vec<usize> = free
            .iter()
            .copied()
            .filter(|&j| lower[j] > -1e19 && upper[j] < 1e19)
            .collect();
        assert!(finite.len() >= 2, "the test needs two bounded variables");
        // start strictly inside every bound
        for &j in &free {
            z[j] = z[j].clamp(lower[j] + 10.0 * tol, upper[j] - 10.0 * tol);
        }
        let active = p.active_set(&z, tol);
        assert_eq!(
            active.len(),
            m + 2 * free.len(),
            "rows, then a lower and an upper flag per free variable"
        );
        let mut h = vec![0.0; m];
        p.inequalities(&z, &mut h);
        for (i, &v) in h.iter().enumerate() {
            assert_eq!(active[i], v >= -tol, "row {i}: h = {v}");
        }
        assert!(
            active[..m].iter().any(|&a| a),
            "the violated obstacle rows are active"
        );
        assert!(
            active[m..].iter().all(|&a| !a),
            "no bound is active inside the bounds"
        );
        // one variable onto its lower bound, another within the tolerance of its upper one
        let (a, b) = (finite[0], finite[finite.len() / 2]);
        z[a] = lower[a];
        z[b] = upper[b] - 0.5 * tol;
        let moved = p.active_set(&z, tol);
        let ka = free.iter().position(|&j| j == a).unwrap();
        let kb = free.iter().position(|&j| j == b).unwrap();
        for (k, &flag) in moved[m..].iter().enumerate() {
            let expected = (k == 2 * ka) || (k == 2 * kb + 1);
            assert_eq!(
                flag,
                expected,
                "bound flag {k} (variable {}, {})",
                free[k / 2],
                if k % 2 == 0 { "lower" } else { "upper" }
            );
        }
    }
}

/// `limit_step`: a step whose inputs exceed the limits (a long stride in every reduced
/// coordinate) is shortened to a fraction within them, holding the grasp exactly, and the
/// fraction is the largest one (a little more exceeds a limit); a step within them is kept.
#[test]
fn limited_steps_are_within_the_input_limits_and_hold_the_grasp() {
    for team in [TeamConfig::default(), TeamConfig::hardware()] {
        let (p, _) = problem(&team);
        let model = FormationModel::new(&team).unwrap();
        let n = model.n_robots();
        let a = model
            .formation_from_object_pose([1.0, 2.0, 0.3], &vec![[0.1, 0.2, 0.05]; n])
            .unwrap();
        let za = p.reduce(&a).unwrap();
        let mut checked = 0;
        for trial in 0..40 {
            // strides from well within to several times beyond the limits
            let scale = 0.005 * (1.0 + trial as f64);
            let zb: Vec<f64> = za
                .iter()
                .enumerate()
                .map(|(j, v)| v + scale * (((j * 13 + trial * 7) % 9) as f64 - 4.0) / 4.0)
                .collect();
            let b = p.expand(&zb).unwrap();
            let (c, lambda) = p.limit_step(&a, &b).unwrap();
            assert!(
                p.step_input_excess(&a, &c) <= 0.0,
                "trial {trial}: inputs beyond the limits after limiting"
            );
            assert!(
                model.grasp_residual(&c).unwrap() < 1e-9,
                "trial {trial}: grasp residual {}",
                model.grasp_residual(&c).unwrap()
            );
            if p.step_input_excess(&a, &b) <= 0.0 {
                assert_eq!(
                    (lambda, c.clone()),
                    (1.0, b.clone()),
                    "a step within the limits is kept"
                );
            } else {
                checked += 1;
                assert!(lambda < 1.0);
                let more: Vec<f64> = za
                    .iter()
                    .zip(&zb)
                    .map(|(p0, q)| p0 + (lambda + 1e-6) * (q - p0))
                    .collect();
                assert!(
                    p.step_input_excess(&a, &p.expand(&more).unwrap()) > 0.0,
                    "trial {trial}: lambda {lambda} is not the largest"
                );
            }
        }
        assert!(checked > 10, "too few strides beyond the limits: {checked}");
        // a start off the grasp manifold (a measured state) by 0.1 m: even no reduced
        // motion from it is beyond the base limit (0.4 m/s in one Tc), so the step is
        // scaled in formation coordinates, and ends within the limits
        let mut off = a.clone();
        off[model.layout().x(0)] += 0.1;
        assert!(p.step_input_excess(&off, &p.expand(&za).unwrap()) > 0.0);
        let zb: Vec<f64> = za.iter().map(|v| v + 0.3).collect();
        let b = p.expand(&zb).unwrap();
        let (c, lambda) = p.limit_step(&off, &b).unwrap();
        assert!(lambda > 0.0 && lambda < 1.0, "lambda {lambda}");
        assert!(p.step_input_excess(&off, &c) <= 0.0);
        let scaled: Vec<f64> = off
            .iter()
            .zip(&b)
            .map(|(s, e)| s + lambda * (e - s))
            .collect();
        assert!(
            c.iter()
                .zip(&scaled)
                .skip(3)
                .all(|(x, y)| (x - y).abs() < 1e-12),
            "the robots' entries are the scaled step"
        );
    }
}

/// The dual shift follows the problem's own row layout: the rows of a horizon one step
/// later (started from the state the first one reaches at its step 1, the obstacle
/// predictions moved on a step, the plan shifted) evaluate to the first horizon's rows
/// moved by `HorizonProblem::shift_multipliers`, and the variables to its bounds' blocks
/// moved alike. The plan ends at rest and the last prediction is held, so that the held
/// last block is also the later horizon's.
#[test]
fn the_dual_shift_moves_every_row_to_the_same_constraint_a_step_later() {
    use mmr_core::optim::Multipliers;
    let team = TeamConfig::default();
    let (p, mut z) = problem(&team);
    let nh = 4;
    let dim = z.len() / nh;
    // at rest over the last step
    let (head, last) = z.split_at_mut(3 * dim);
    last.copy_from_slice(&head[2 * dim..]);
    let states = p.states(&z);
    let model = FormationModel::new(&team).unwrap();
    let weights = Weights {
        input: [0.05, 0.05, 0.25, 2.5, 2.5, 2.5],
        tracking: [10.0, 10.0],
        terminal: 1e3,
    };
    let mut q = HorizonProblem::new(model, nh, 0.25, 4, 2, 0.05, 0.1, weights, &states[1]).unwrap();
    for k in 1..=nh {
        q.set_polygon(
            k,
            &[([1.0, 0.0], 4.0), ([0.0, 1.0], 4.0), ([-0.6, -0.8], 1.0)],
        )
        .unwrap();
    }
    let circles: Vec<PredictedCircle> = [2, 3, 4, 4]
        .into_iter()
        .map(|k| PredictedCircle {
            centre: [1.6 + 0.05 * k as f64, 2.3],
            radius: 0.25,
        })
        .collect();
    q.set_dynamic(0, Some(&circles)).unwrap();
    q.set_dynamic(1, None).unwrap();
    let zq: Vec<f64> = z[dim..].iter().chain(&z[3 * dim..]).copied().collect();
    let (mut hp, mut hq) = (
        vec![0.0; p.num_inequalities()],
        vec![0.0; q.num_inequalities()],
    );
    p.inequalities(&z, &mut hp);
    q.inequalities(&zq, &mut hq);
    let shifted = p.shift_multipliers(
        &Multipliers {
            eq: Vec::new(),
            ineq: hp,
            lower: z.clone(),
            upper: z.clone(),
        },
        1,
    );
    assert_eq!(shifted.ineq.len(), hq.len());
    for (r, (a, b)) in shifted.ineq.iter().zip(&hq).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12,
            "row {r}: shifted {a}, a step later {b}"
        );
    }
    assert_eq!(shifted.lower, zq);
    assert_eq!(shifted.upper, zq);
}
