//! Grasp constraints (Eqn. gpco): values, analytic sparse Jacobian and Hessian checked
//! against central finite differences at random configurations.

use mmr_core::formation::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashSet;

fn random_vec(rng: &mut ChaCha8Rng, len: usize) -> Vec<f64> {
    (0..len).map(|_| rng.random_range(-3.0..3.0)).collect()
}

fn constraints(n: usize, offset: usize) -> GraspConstraints {
    let obj = if n == 2 {
        ObjectConfig::hardware_plate()
    } else {
        ObjectConfig::regular_polygon(n, 0.3)
    };
    GraspConstraints::new(FormationLayout::with_offset(n, offset), obj.grasps).unwrap()
}

#[test]
fn jacobian_matches_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (n, offset) in [(2, 0), (5, 4), (7, 1)] {
        let g = constraints(n, offset);
        let pat = g.jacobian_pattern();
        let total = offset + 3 + 6 * n + 2;
        for _ in 0..20 {
            let v = random_vec(&mut rng, total);
            let mut dense = vec![vec![0.0; total]; g.n_constraints()];
            for (r, c, x) in g.jacobian_triplets(&v).unwrap() {
                dense[r][c] += x;
            }
            let h = 1e-6;
            for c in 0..total {
                let (mut vp, mut vm) = (v.clone(), v.clone());
                vp[c] += h;
                vm[c] -= h;
                let (gp, gm) = (g.values(&vp).unwrap(), g.values(&vm).unwrap());
                for r in 0..g.n_constraints() {
                    let fd = (gp[r] - gm[r]) / (2.0 * h);
                    assert!(
                        (fd - dense[r][c]).abs() < 1e-7,
                        "n={n} r={r} c={c}: fd {fd} vs {}",
                        dense[r][c]
                    );
                    if dense[r][c] == 0.0 && fd.abs() > 1e-9 {
                        assert!(pat.contains(&(r, c)), "missing pattern entry ({r},{c})");
                    }
                }
            }
        }
        // Fixed pattern, no duplicates, columns inside the layout.
        let set: HashSet<_> = pat.iter().copied().collect();
        assert_eq!(set.len(), pat.len());
        assert_eq!(pat.len(), 16 * n);
        assert!(pat.iter().all(|&(_, c)| g.layout.range().contains(&c)));
    }
}

#[test]
fn hessian_matches_central_differences_of_the_jacobian() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for (n, offset) in [(2, 3), (5, 0)] {
        let g = constraints(n, offset);
        let total = offset + 3 + 6 * n;
        let pat = g.hessian_pattern();
        let set: HashSet<_> = pat.iter().copied().collect();
        assert_eq!(set.len(), pat.len());
        assert_eq!(pat.len(), 1 + 5 * n);
        assert!(pat.iter().all(|&(r, c)| r >= c), "lower triangle");
        for _ in 0..20 {
            let v = random_vec(&mut rng, total);
            let lam = random_vec(&mut rng, g.n_constraints());
            let mut dense = vec![vec![0.0; total]; total];
            for (r, c, x) in g.hessian_triplets(&v, &lam).unwrap() {
                dense[r][c] += x;
                if r != c {
                    dense[c][r] += x;
                }
            }
            // Gradient of lambda . g via the analytic Jacobian, differentiated numerically.
            let grad = |v: &[f64]| {
                let mut gr = vec![0.0; total];
                for (r, c, x) in g.jacobian_triplets(v).unwrap() {
                    gr[c] += lam[r] * x;
                }
                gr
            };
            let h = 1e-6;
            for c in 0..total {
                let (mut vp, mut vm) = (v.clone(), v.clone());
                vp[c] += h;
                vm[c] -= h;
                let (gp, gm) = (grad(&vp), grad(&vm));
                for r in 0..total {
                    let fd = (gp[r] - gm[r]) / (2.0 * h);
                    assert!(
                        (fd - dense[r][c]).abs() < 1e-6,
                        "n={n} ({r},{c}): fd {fd} vs {}",
                        dense[r][c]
                    );
                }
            }
        }
    }
}

#[test]
fn formation_from_object_pose_satisfies_grasp_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let m = FormationModel::new(&TeamConfig::default()).unwrap();
    for _ in 0..200 {
        let pose = [
            rng.random_range(-10.0..10.0),
            rng.random_range(-10.0..10.0),
            rng.random_range(-7.0..7.0),
        ];
        let arms: Vec<[f64; 3]> = (0..5)
            .map(|_| {
                [
                    rng.random_range(-3.0..3.0),
                    rng.random_range(0.0..0.3),
                    rng.random_range(-1.5..1.5),
                ]
            })
            .collect();
        let x = m.formation_from_object_pose(pose, &arms).unwrap();
        assert!(m.grasp_residual(&x).unwrap() < 1e-12);
        m.check_grasp(&x, 1e-12).unwrap();
        // q3 = 0 with outward gamma puts the base radially outward of its grasp.
        let arms0 = vec![[0.4, 0.2, 0.0]; 5];
        let x0 = m.formation_from_object_pose(pose, &arms0).unwrap();
        for i in 0..5 {
            let l = m.layout();
            let ee = m.ee_position(&x0, i).unwrap();
            let (bx, by) = (x0[l.x(i)] - pose[0], x0[l.y(i)] - pose[1]);
            let (ex, ey) = (ee[0] - pose[0], ee[1] - pose[1]);
            assert!((bx * ey - by * ex).abs() < 1e-12 && bx * ex + by * ey > 0.0);
            assert!(bx.hypot(by) > ex.hypot(ey));
        }
    }
    // A perturbed configuration is reported with the robot index.
    let mut x = m
        .formation_from_object_pose([0.0; 3], &[[0.0, 0.2, 0.0]; 5])
        .unwrap();
    let l = m.layout();
    x[l.q3(3)] += 0.01;
    match m.check_grasp(&x, 1e-6) {
        Err(FormationError::GraspViolated {
            robot, residual, ..
        }) => {
            assert_eq!(robot, 3);
            assert!((residual - 0.01).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        m.formation_from_object_pose([0.0; 3], &[[0.0; 3]; 4]),
        Err(FormationError::CountMismatch { .. })
    ));
    assert!(matches!(
        m.grasp_residual(&x[..10]),
        Err(FormationError::DimensionMismatch { .. })
    ));
}
