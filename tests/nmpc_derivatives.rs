//! The NMPC horizon problem's derivative callbacks (cost residuals, grasp equalities,
//! rate/static/dynamic inequalities, Lagrangian Hessian) agree with finite differences.

use mmr_core::formation::{FormationModel, TeamConfig};
use mmr_core::nmpc::{HorizonProblem, PredictedCircle, Weights};
use mmr_core::sqp::{check_derivatives, DerivativeCheckSettings, NlpProblem};

fn problem(team: &TeamConfig) -> (HorizonProblem, Vec<f64>) {
    let model = FormationModel::new(team).unwrap();
    let n = model.n_robots();
    let arms = vec![[0.1, 0.2, 0.05]; n];
    let x0 = model.formation_from_object_pose([1.0, 2.0, 0.3], &arms).unwrap();
    let nh = 4;
    let weights = Weights { input: [0.05, 0.05, 0.25, 2.5, 2.5, 2.5], tracking: [0.01, 0.01], terminal: 1e3 };
    let mut p = HorizonProblem::new(model.clone(), nh, 0.25, 4, 2, 0.05, 0.1, weights, &x0).unwrap();
    p.set_reference(&[[1.1, 2.0], [1.2, 2.1], [1.3, 2.1], [1.4, 2.2]]).unwrap();
    for k in 1..=nh {
        p.set_polygon(k, &[([1.0, 0.0], 4.0), ([0.0, 1.0], 4.0), ([-0.6, -0.8], 1.0)]).unwrap();
    }
    // one active obstacle close by, one inactive slot
    let circles: Vec<PredictedCircle> = (1..=nh).map(|k| PredictedCircle { centre: [1.6 + 0.05 * k as f64, 2.3], radius: 0.25 }).collect();
    p.set_dynamic(0, Some(&circles)).unwrap();
    p.set_dynamic(1, None).unwrap();
    // a point off the grasp manifold and off the start, so every term is non-trivial
    let mut z = Vec::new();
    for k in 1..=nh {
        let mut x = model.formation_from_object_pose([1.0 + 0.05 * k as f64, 2.0 + 0.02 * k as f64, 0.3 + 0.04 * k as f64], &vec![[0.15, 0.21, 0.1]; n]).unwrap();
        for (j, v) in x.iter_mut().enumerate() {
            *v += 1e-3 * ((j * 7 + k * 3) % 11) as f64;
        }
        z.extend(x);
    }
    (p, z)
}

#[test]
fn nmpc_derivatives_match_finite_differences() {
    for team in [TeamConfig::default(), TeamConfig::hardware()] {
        let (p, z) = problem(&team);
        let m = p.num_inequalities();
        let mu: Vec<f64> = (0..m).map(|i| 0.5 + (i % 5) as f64 * 0.3).collect();
        let lambda: Vec<f64> = (0..p.num_equalities()).map(|i| -1.0 + (i % 7) as f64 * 0.4).collect();
        let settings = DerivativeCheckSettings { mu: Some(mu), lambda: Some(lambda), tolerance: 1e-5, ..Default::default() };
        let report = check_derivatives(&p, &z, &settings).unwrap();
        assert!(report.passed(), "{report:#?}");
        assert!(report.hessian.checked && report.inequality_jacobian.checked && report.residual_jacobian.checked);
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
