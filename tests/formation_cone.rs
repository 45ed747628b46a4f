//! Convex-cone self-collision limits (Eqns. convexcone, SCAextremum) and the object
//! overlap q2 bound, checked with parry on the real footprints.

use mmr_core::formation::*;
use parry2d_f64::query;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

fn team(n: usize) -> TeamConfig {
    if n == 2 {
        TeamConfig::plate_with_sim_robots()
    } else {
        TeamConfig {
            object: ObjectConfig::regular_polygon(n, 0.30),
            ..Default::default()
        }
    }
}

fn sample_in(rng: &mut ChaCha8Rng, l: Limits) -> f64 {
    if l.width() <= 0.0 {
        l.lower
    } else {
        rng.random_range(l.lower..=l.upper)
    }
}

/// Any base/base or base/object overlap, or a footprint vertex outside its cone.
fn violations(m: &FormationModel, x: &[f64]) -> (bool, bool, bool) {
    let n = m.n_robots();
    let obj_iso = m.object_isometry(x).unwrap();
    let mut bases = false;
    let mut object = false;
    let mut cone = false;
    for i in 0..n {
        let iso_i = m.base_isometry(x, i).unwrap();
        if query::intersection_test(&iso_i, m.base_shape(), &obj_iso, m.object_shape()).unwrap() {
            object = true;
        }
        for j in i + 1..n {
            let iso_j = m.base_isometry(x, j).unwrap();
            if query::intersection_test(&iso_i, m.base_shape(), &iso_j, m.base_shape()).unwrap() {
                bases = true;
            }
        }
        if let Some(c) = m.self_collision(i).unwrap().cone {
            let c = c.rotated(x[2]);
            for v in m.base_footprint_world(x, i).unwrap() {
                let e = c.eval([x[0], x[1]], v);
                if e[0] > 1e-9 || e[1] > 1e-9 {
                    cone = true;
                }
            }
        }
    }
    (bases, object, cone)
}

#[test]
fn limits_table_and_empty_cases() {
    // Expected default admissible q3 half-widths (rad) and q2 lower bounds (m).
    let expect: [(usize, f64, f64); 7] = [
        (2, 0.3046, 0.2014),
        (3, 1.1538, 0.1933),
        (4, 0.8766, 0.1933),
        (5, 0.5462, 0.1922),
        (6, 0.3028, 0.1922),
        (7, 0.1207, 0.1922),
        (8, 0.0178, 0.2111),
    ];
    for (n, q3, q2) in expect {
        let m = FormationModel::new(&team(n)).unwrap();
        let s = m.self_collision(0).unwrap();
        println!(
            "n={n}: q2 [{:.4}, {:.4}] q3 [{:.4}, {:.4}] cone [{:.4}, {:.4}] paper {:?}/{:?} r_obj {:.4}",
            s.q2.lower, s.q2.upper, s.q3.lower, s.q3.upper, s.cone_q3.lower, s.cone_q3.upper,
            s.paper_alpha_under, s.paper_alpha_bar, m.r_obj()
        );
        for i in 0..n {
            let b = m.admissible_box(i).unwrap();
            assert!(
                (b.q3.upper - q3).abs() < 2e-4 && (b.q3.lower + q3).abs() < 2e-4,
                "n={n}: {b:?}"
            );
            assert!((b.q2.lower - q2).abs() < 2e-4, "n={n}: {b:?}");
            assert!((b.q2.upper - 0.22).abs() < 1e-12);
        }
    }
    for n in [9, 10] {
        match FormationModel::new(&team(n)) {
            Err(FormationError::SelfCollisionInfeasible { n_robots, .. }) => {
                assert_eq!(n_robots, n)
            }
            other => panic!("n={n}: expected infeasible, got {other:?}"),
        }
    }
}

#[test]
fn paper_formula_matches_generalised_cone_at_q2max_and_is_unsafe_below() {
    // Pentagon: |r| sin(beta) = 0.176 < r_v, so the paper's q2max formula is not the
    // binding case; our cone interval must be strictly tighter than the paper's.
    let m = FormationModel::new(&team(5)).unwrap();
    let s = m.self_collision(0).unwrap();
    let (pu, pl) = (s.paper_alpha_bar.unwrap(), s.paper_alpha_under.unwrap());
    assert!(s.cone_q3.upper < pu - 1e-3 && s.cone_q3.lower > pl + 1e-3);
    // With q3 at the paper's bound and q2 at the admissible minimum a base leaves its cone.
    let b = m.admissible_box(0).unwrap();
    let mut found = false;
    for k in 0..360 {
        let q1 = -PI + 2.0 * PI * k as f64 / 360.0;
        let mut arms = vec![[0.0, 0.21, 0.0]; 5];
        arms[0] = [q1, b.q2.lower, 0.5 * (pu + s.cone_q3.upper)];
        let x = m
            .formation_from_object_pose([0.0, 0.0, 0.3], &arms)
            .unwrap();
        found |= violations(&m, &x).2;
    }
    assert!(
        found,
        "the paper's limit evaluated at q2max should be unsafe at q2min"
    );
    // The generalised formula reproduces the paper's expression when k is taken at q2max:
    // for a triangle |r| sin(beta) = 0.26 > r_v, so q2max binds and both agree.
    let m3 = FormationModel::new(&team(3)).unwrap();
    let s3 = m3.self_collision(0).unwrap();
    assert!((s3.cone_q3.upper - s3.paper_alpha_bar.unwrap()).abs() < 1e-9);
    assert!((s3.cone_q3.lower - s3.paper_alpha_under.unwrap()).abs() < 1e-9);
}

#[test]
fn sampled_admissible_formations_are_collision_free() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for n in 2..=8 {
        let m = FormationModel::new(&team(n)).unwrap();
        for _ in 0..400 {
            let pose = [
                rng.random_range(-5.0..5.0),
                rng.random_range(-5.0..5.0),
                rng.random_range(-PI..PI),
            ];
            let arms: Vec<[f64; 3]> = (0..n)
                .map(|i| {
                    let b = m.admissible_box(i).unwrap();
                    [
                        sample_in(&mut rng, b.q1),
                        sample_in(&mut rng, b.q2),
                        sample_in(&mut rng, b.q3),
                    ]
                })
                .collect();
            let x = m.formation_from_object_pose(pose, &arms).unwrap();
            m.check_grasp(&x, 1e-9).unwrap();
            m.check_joint_limits(&x, 1e-12).unwrap();
            let (bases, object, cone) = violations(&m, &x);
            assert!(
                !bases && !object && !cone,
                "n={n} X={x:?}: bases {bases} object {object} cone {cone}"
            );
        }
    }
}

#[test]
fn just_outside_the_limits_collisions_become_possible() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for n in [2, 3, 5, 6] {
        let m = FormationModel::new(&team(n)).unwrap();
        let b = m.admissible_box(0).unwrap();
        // (q2, q3) just outside the box on each side; q1 swept, others admissible.
        let probes = [
            (b.q2.lower, b.q3.upper + 0.05),
            (b.q2.lower, b.q3.lower - 0.05),
            (b.q2.lower - 0.02, 0.0),
        ];
        for (q2, q3) in probes {
            let mut hit = false;
            for k in 0..720 {
                let q1 = -PI + 2.0 * PI * k as f64 / 720.0;
                let mut arms: Vec<[f64; 3]> = (0..n)
                    .map(|i| {
                        let bi = m.admissible_box(i).unwrap();
                        [sample_in(&mut rng, bi.q1), bi.q2.upper, 0.0]
                    })
                    .collect();
                arms[0] = [q1, q2, q3];
                let x = m
                    .formation_from_object_pose([1.0, -2.0, 0.7], &arms)
                    .unwrap();
                let (bases, object, cone) = violations(&m, &x);
                hit |= bases || object || cone;
            }
            assert!(
                hit,
                "n={n}: probe q2={q2} q3={q3} never collided; limits are not tight"
            );
        }
    }
}

#[test]
fn cone_matrix_matches_paper_definition() {
    let m = FormationModel::new(&team(5)).unwrap();
    for i in 0..5 {
        let s = m.self_collision(i).unwrap();
        let c = s.cone.unwrap();
        let e = c.e_matrix();
        // E = [a_{i+1}^perp; -a_i^perp], grasp direction strictly inside.
        assert!((e[0][0] + c.a_ccw[1]).abs() < 1e-15 && (e[0][1] - c.a_ccw[0]).abs() < 1e-15);
        assert!((e[1][0] - c.a_cw[1]).abs() < 1e-15 && (e[1][1] + c.a_cw[0]).abs() < 1e-15);
        let g = m.config().object.grasps[i].point;
        let v = c.eval([0.0, 0.0], g);
        assert!(v[0] < 0.0 && v[1] < 0.0);
        assert!((s.beta1 - PI / 5.0).abs() < 1e-12 && (s.beta2 - PI / 5.0).abs() < 1e-12);
    }
    // Half-planes for two robots.
    let m2 = FormationModel::new(&team(2)).unwrap();
    let c = m2.self_collision(0).unwrap().cone.unwrap();
    assert!((c.a_cw[0] + c.a_ccw[0]).abs() < 1e-12 && (c.a_cw[1] + c.a_ccw[1]).abs() < 1e-12);
}

#[test]
fn margin_shrinks_limits_and_large_margin_is_an_error() {
    let base = FormationModel::new(&team(5))
        .unwrap()
        .admissible_box(0)
        .unwrap();
    let t = TeamConfig {
        self_collision_margin_m: 0.01,
        ..team(5)
    };
    let b = FormationModel::new(&t).unwrap().admissible_box(0).unwrap();
    assert!(b.q3.width() < base.q3.width() && b.q2.lower > base.q2.lower);
    let t = TeamConfig {
        self_collision_margin_m: 0.05,
        ..team(5)
    };
    assert!(matches!(
        FormationModel::new(&t),
        Err(FormationError::SelfCollisionInfeasible { .. })
    ));
}

#[test]
fn hardware_team_and_single_robot() {
    let m = FormationModel::new(&TeamConfig::hardware()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for i in 0..2 {
        let b = m.admissible_box(i).unwrap();
        assert_eq!((b.q3.lower, b.q3.upper), (0.0, 0.0));
        assert!(b.q2.lower > m.r_v() && b.q2.lower < b.q2.upper);
    }
    for _ in 0..200 {
        let arms: Vec<[f64; 3]> = (0..2)
            .map(|i| {
                let b = m.admissible_box(i).unwrap();
                [sample_in(&mut rng, b.q1), sample_in(&mut rng, b.q2), 0.0]
            })
            .collect();
        let x = m
            .formation_from_object_pose([0.0, 0.0, rng.random_range(-PI..PI)], &arms)
            .unwrap();
        assert_eq!(violations(&m, &x), (false, false, false));
    }
    // One robot: no cone, only the object bound.
    let mut t = TeamConfig::default();
    t.object.grasps.truncate(1);
    let m = FormationModel::new(&t).unwrap();
    let s = m.self_collision(0).unwrap();
    assert!(s.cone.is_none() && s.paper_alpha_bar.is_none());
    for _ in 0..200 {
        let b = m.admissible_box(0).unwrap();
        let arms = [[
            sample_in(&mut rng, b.q1),
            sample_in(&mut rng, b.q2),
            sample_in(&mut rng, b.q3),
        ]];
        let x = m
            .formation_from_object_pose([0.0, 0.0, 0.0], &arms)
            .unwrap();
        assert_eq!(violations(&m, &x), (false, false, false));
    }
}
