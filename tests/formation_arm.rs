//! Table 1 arm: standard DH forward kinematics and the Appendix RPR mapping.

use mmr_core::formation::arm::wrap_pi;
use mmr_core::formation::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn pos(t: &parry2d_f64::na::Matrix4<f64>) -> [f64; 3] {
    [t[(0, 3)], t[(1, 3)], t[(2, 3)]]
}

#[test]
fn dh_chain_matches_closed_form() {
    let arm = ArmModel::paper_sim();
    let chain = arm.dh_chain();
    assert_eq!(chain.dof(), 5);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..100 {
        let q: [f64; 5] = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let t = chain.forward(&q).unwrap();
        assert_eq!(t, arm.forward(&q));
        // Closed form of the wrist centre (frame 4 origin) and the gripper offset.
        let rho = 0.1 * q[1].cos() + 0.125 * (q[1] + q[2]).cos();
        let zw = 0.07 + 0.1 * q[1].sin() + 0.125 * (q[1] + q[2]).sin();
        let th = q[1] + q[2] + q[3];
        let a = [th.sin() * q[0].cos(), th.sin() * q[0].sin(), -th.cos()];
        let p = pos(&t);
        let w = [
            rho * q[0].cos() + 0.12 * a[0],
            rho * q[0].sin() + 0.12 * a[1],
            zw + 0.12 * a[2],
        ];
        for k in 0..3 {
            assert!((p[k] - w[k]).abs() < 1e-12, "{p:?} vs {w:?}");
        }
    }
    assert!(matches!(
        chain.forward(&[0.0; 4]),
        Err(FormationError::DimensionMismatch { .. })
    ));
}

#[test]
fn literal_table1_is_degenerate() {
    // As printed, only q_f3 - q_f4 + q_f5 moves the EE, and the horizontal reach is a
    // function of the height alone: no prismatic range exists.
    let chain = DhChain::table1_as_printed();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for _ in 0..100 {
        let q: [f64; 5] = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let p = pos(&chain.forward(&q).unwrap());
        let th = q[2] - q[3] + q[4];
        assert!((p[2] - (0.07 + 0.12 * th.sin())).abs() < 1e-12);
        let reach = p[0].hypot(p[1]);
        assert!((reach - (0.12 * th.cos()).hypot(0.025)).abs() < 1e-12);
        assert!(reach <= 0.1226);
    }
}

#[test]
fn rpr_round_trips() {
    let arm = ArmModel::paper_sim();
    let h = DEFAULT_EE_HEIGHT_M;
    let (lo, hi) = arm.reach_at_height(h).unwrap();
    assert!((lo - 0.025).abs() < 1e-12 && (hi - 0.225).abs() < 1e-12);
    let (dlo, dhi) = arm.default_q2_limits().unwrap();
    assert!((dlo - 0.030).abs() < 1e-12 && (dhi - 0.220).abs() < 1e-12);
    assert_eq!(RobotConfig::default().q2, Limits::new(dlo, dhi));
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..500 {
        // rpr -> q_f -> rpr identity (various heights)
        let height = rng.random_range(-0.12..0.05);
        let (lo, hi) = arm.reach_at_height(height).unwrap();
        let q1 = rng.random_range(-3.1..3.1);
        let q2 = rng.random_range(lo.max(1e-3)..hi);
        let q3 = rng.random_range(-3.1..3.1);
        let qf = arm.from_rpr(q1, q2, q3, height).unwrap();
        assert!(qf[2] <= 0.0, "elbow-up branch");
        let r = arm.to_rpr(&qf);
        assert!(
            (wrap_pi(r.q1 - q1)).abs() < 1e-9 && (r.q2 - q2).abs() < 1e-9,
            "{r:?}"
        );
        assert!(
            (wrap_pi(r.q3 - q3)).abs() < 1e-9 && (r.height - height).abs() < 1e-9,
            "{r:?}"
        );
        // q_f -> rpr -> q_f gives the same EE pose (top-down q_f from the inverse, then
        // perturbed along the elbow-up family: re-solving reproduces the pose).
        let t0 = arm.forward(&qf);
        let back = arm.from_rpr(r.q1, r.q2, r.q3, r.height).unwrap();
        let t1 = arm.forward(&back);
        assert!((t0 - t1).abs().max() < 1e-9);
    }
    // q_f -> rpr -> q_f from top-down joint vectors sampled in joint space.
    for _ in 0..500 {
        let q2f = rng.random_range(-0.5..1.5);
        let q3f = rng.random_range(-2.5..-0.05);
        let qf = [
            rng.random_range(-3.0..3.0),
            q2f,
            q3f,
            -(q2f + q3f),
            rng.random_range(-3.0..3.0),
        ];
        let r = arm.to_rpr(&qf);
        if r.q2 < 1e-3 {
            continue;
        }
        let back = arm.from_rpr(r.q1, r.q2, r.q3, r.height).unwrap();
        let (t0, t1) = (arm.forward(&qf), arm.forward(&back));
        assert!((t0 - t1).abs().max() < 1e-9, "{qf:?} -> {r:?} -> {back:?}");
    }
}

#[test]
fn out_of_reach_and_hardware_variant() {
    let arm = ArmModel::paper_sim();
    let h = DEFAULT_EE_HEIGHT_M;
    assert!(matches!(
        arm.from_rpr(0.0, 0.3, 0.0, h),
        Err(FormationError::OutOfReach { .. })
    ));
    assert!(matches!(
        arm.from_rpr(0.0, 0.01, 0.0, h),
        Err(FormationError::OutOfReach { .. })
    ));
    assert!(matches!(
        arm.from_rpr(0.0, 0.1, 0.0, 0.5),
        Err(FormationError::OutOfReach { .. })
    ));
    assert!(matches!(
        arm.from_rpr(f64::NAN, 0.1, 0.0, h),
        Err(FormationError::NonFinite { .. })
    ));
    let hw = ArmModel::hardware();
    assert_eq!(hw.dh_chain().dof(), 4);
    let qf = hw.from_rpr(0.3, 0.2, 0.0, h).unwrap();
    let r = hw.to_rpr(&qf);
    assert!((r.q1 - 0.3).abs() < 1e-12 && (r.q2 - 0.2).abs() < 1e-12 && r.q3.abs() < 1e-12);
    assert!(matches!(
        hw.from_rpr(0.3, 0.2, 0.1, h),
        Err(FormationError::YawNotReachable { .. })
    ));
    // Joint 5 is ignored by the hardware arm.
    let mut qf2 = qf;
    qf2[4] = 1.0;
    assert_eq!(hw.forward(&qf), hw.forward(&qf2));
}
