//! World-frame shapes and collision circles of a formation configuration.

use mmr_core::formation::*;
use parry2d_f64::math::Isometry;
use parry2d_f64::query;
use parry2d_f64::shape::Ball;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_x(m: &FormationModel, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let n = m.n_robots();
    let arms: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            [
                rng.random_range(-3.0..3.0),
                rng.random_range(0.03..0.22),
                rng.random_range(-1.5..1.5),
            ]
        })
        .collect();
    m.formation_from_object_pose(
        [
            rng.random_range(-4.0..4.0),
            rng.random_range(-4.0..4.0),
            rng.random_range(-3.0..3.0),
        ],
        &arms,
    )
    .unwrap()
}

#[test]
fn circles_contain_their_bodies() {
    let m = FormationModel::new(&TeamConfig::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for _ in 0..200 {
        let x = random_x(&m, &mut rng);
        let oc = m.object_circle(&x).unwrap();
        for v in m.object_polygon_world(&x).unwrap() {
            assert!((v[0] - oc.centre[0]).hypot(v[1] - oc.centre[1]) <= oc.radius + 1e-12);
        }
        for i in 0..5 {
            let bc = m.base_circle(&x, i).unwrap();
            for v in m.base_footprint_world(&x, i).unwrap() {
                assert!((v[0] - bc.centre[0]).hypot(v[1] - bc.centre[1]) <= bc.radius + 1e-12);
            }
            // Base circle + arm circle cover the arm segment for any q2 <= q2max.
            let ac = m.arm_circle(&x, i).unwrap();
            let (a, b) = m.arm_segment(&x, i).unwrap();
            for k in 0..=50 {
                let t = k as f64 / 50.0;
                let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                let in_base = (p[0] - bc.centre[0]).hypot(p[1] - bc.centre[1]) <= bc.radius + 1e-12;
                let in_arm = (p[0] - ac.centre[0]).hypot(p[1] - ac.centre[1]) <= ac.radius + 1e-12;
                assert!(in_base || in_arm);
            }
        }
    }
}

#[test]
fn parry_shapes_agree_with_point_lists() {
    let m = FormationModel::new(&TeamConfig::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let id = Isometry::identity();
    for _ in 0..100 {
        let x = random_x(&m, &mut rng);
        for i in 0..5 {
            let world = m.base_shape_world(&x, i).unwrap();
            let iso = m.base_isometry(&x, i).unwrap();
            let probe = Ball::new(0.05);
            let c = [rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0)];
            let piso = Isometry::translation(c[0], c[1]);
            let d1 = query::distance(&id, &world, &piso, &probe).unwrap();
            let d2 = query::distance(&iso, m.base_shape(), &piso, &probe).unwrap();
            assert!((d1 - d2).abs() < 1e-9);
            let seg = m.arm_segment_shape(&x, i).unwrap();
            let ee = m.ee_position(&x, i).unwrap();
            assert!((seg.b.x - ee[0]).abs() < 1e-15 && (seg.b.y - ee[1]).abs() < 1e-15);
        }
        let ow = m.object_shape_world(&x).unwrap();
        let oiso = m.object_isometry(&x).unwrap();
        let p = parry2d_f64::math::Point::new(x[0] + 0.1, x[1]);
        use parry2d_f64::query::PointQuery;
        assert_eq!(
            ow.contains_point(&id, &p),
            m.object_shape().contains_point(&oiso, &p)
        );
    }
}

#[test]
fn arm_centre_jacobian_and_hessian_match_finite_differences() {
    let t = TeamConfig::default();
    let m = FormationModel::with_layout_offset(&t, 2).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let total = 2 + m.layout().len();
    for _ in 0..30 {
        let v: Vec<f64> = (0..total).map(|_| rng.random_range(-2.0..2.0)).collect();
        let i = rng.random_range(0..5);
        let w = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        let h = 1e-6;
        let jac = m.arm_centre_jacobian(&v, i).unwrap();
        let mut dense = vec![[0.0; 2]; total];
        for (c, d) in &jac {
            dense[*c] = *d;
        }
        let mut hess = vec![vec![0.0; total]; total];
        for (r, c, x) in m.arm_centre_hessian(&v, i, w).unwrap() {
            assert!(r >= c);
            hess[r][c] += x;
            if r != c {
                hess[c][r] += x;
            }
        }
        let wgrad = |v: &[f64]| {
            let mut g = vec![0.0; total];
            for (c, d) in m.arm_centre_jacobian(v, i).unwrap() {
                g[c] = w[0] * d[0] + w[1] * d[1];
            }
            g
        };
        for c in 0..total {
            let (mut vp, mut vm) = (v.clone(), v.clone());
            vp[c] += h;
            vm[c] -= h;
            let (pp, pm) = (
                m.arm_circle(&vp, i).unwrap().centre,
                m.arm_circle(&vm, i).unwrap().centre,
            );
            for k in 0..2 {
                let fd = (pp[k] - pm[k]) / (2.0 * h);
                assert!((fd - dense[c][k]).abs() < 1e-7);
            }
            let (gp, gm) = (wgrad(&vp), wgrad(&vm));
            for r in 0..total {
                let fd = (gp[r] - gm[r]) / (2.0 * h);
                assert!((fd - hess[r][c]).abs() < 1e-6);
            }
        }
        // Base and object centres: constant Jacobians.
        assert_eq!(
            m.base_centre_jacobian(i),
            vec![(m.layout().x(i), [1.0, 0.0]), (m.layout().y(i), [0.0, 1.0])]
        );
        assert_eq!(
            m.object_centre_jacobian(),
            vec![(2, [1.0, 0.0]), (3, [0.0, 1.0])]
        );
    }
    assert!(matches!(
        m.arm_circle(&[0.0; 5], 0),
        Err(FormationError::DimensionMismatch { .. })
    ));
    assert!(m.arm_circle(&vec![0.0; total], 7).is_err());
}
