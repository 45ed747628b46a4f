//! Team configuration: defaults, serde and typed validation errors.

use mmr_core::formation::*;
use std::f64::consts::PI;

#[test]
fn defaults_are_the_paper_setup_and_validate() {
    let t = TeamConfig::default();
    t.validate().unwrap();
    assert_eq!(t.n_robots(), 5);
    assert_eq!(t.object.vertices.len(), 5);
    for (k, g) in t.object.grasps.iter().enumerate() {
        assert!((g.point[0].hypot(g.point[1]) - 0.35).abs() < 1e-12);
        assert!((g.angle - 2.0 * PI * k as f64 / 5.0).abs() < 1e-12);
    }
    let r = &t.robot;
    assert_eq!(r.q1, Limits::symmetric(PI));
    assert_eq!(r.q3, Limits::symmetric(PI / 2.0));
    assert_eq!(r.input_bounds().1, [0.3, 0.3, 0.6, 0.6, 0.1, 0.6]);
    TeamConfig::hardware().validate().unwrap();
    let m = FormationModel::new(&t).unwrap();
    let rv = 0.15f64.hypot(0.12);
    assert!((m.r_base() - rv).abs() < 1e-15 && (m.r_v() - rv).abs() < 1e-15);
    assert!((m.r_obj() - 0.35).abs() < 1e-12);
    assert!((m.r_arm() - 0.5 * (0.22 - rv)).abs() < 1e-12);
}

#[test]
fn serde_round_trip_and_unknown_fields() {
    let t = TeamConfig::default();
    let s = serde_json::to_string(&t).unwrap();
    let back: TeamConfig = serde_json::from_str(&s).unwrap();
    assert_eq!(back, t);
    let mut v: serde_json::Value = serde_json::from_str(&s).unwrap();
    v["robot"]["bogus"] = serde_json::json!(1.0);
    assert!(serde_json::from_value::<TeamConfig>(v).is_err());
    // The margin may be omitted (serde default 0).
    let mut v: serde_json::Value = serde_json::from_str(&s).unwrap();
    v.as_object_mut().unwrap().remove("self_collision_margin_m");
    assert_eq!(serde_json::from_value::<TeamConfig>(v).unwrap(), t);
}

fn err(t: &TeamConfig) -> FormationError {
    t.validate().unwrap_err()
}

#[test]
fn validation_errors_name_field_and_value() {
    let d = TeamConfig::default();

    let mut t = d.clone();
    t.robot.footprint = vec![
        [-0.1, -0.1],
        [0.1, -0.1],
        [0.0, -0.05],
        [0.1, 0.1],
        [-0.1, 0.1],
    ];
    assert!(
        matches!(err(&t), FormationError::NonConvex { ref field, .. } if field == "robot.footprint")
    );

    let mut t = d.clone();
    t.object.vertices = vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
    assert!(
        matches!(err(&t), FormationError::Degenerate { ref field, .. } if field == "object.vertices")
    );

    let mut t = d.clone();
    t.object.vertices.truncate(2);
    assert!(matches!(
        err(&t),
        FormationError::TooFewVertices { count: 2, .. }
    ));

    let mut t = d.clone();
    t.robot.footprint = vec![[0.1, 0.1], [0.3, 0.1], [0.3, 0.3], [0.1, 0.3]];
    assert!(matches!(err(&t), FormationError::OriginOutside { .. }));

    let mut t = d.clone();
    t.robot.q3 = Limits::new(0.5, -0.5);
    match err(&t) {
        FormationError::InvalidLimits {
            field,
            lower,
            upper,
        } => {
            assert_eq!(field, "robot.q3");
            assert_eq!((lower, upper), (0.5, -0.5));
        }
        e => panic!("{e}"),
    }

    let mut t = d.clone();
    t.robot.base_velocity.omega.upper = f64::NAN;
    match err(&t) {
        FormationError::NonFinite { field, .. } => {
            assert_eq!(field, "robot.base_velocity.omega.upper")
        }
        e => panic!("{e}"),
    }

    let mut t = d.clone();
    t.object.grasps.clear();
    assert_eq!(err(&t), FormationError::NoRobots);

    let mut t = d.clone();
    t.object.grasps[2].point = [2.0, 2.0];
    assert!(matches!(
        err(&t),
        FormationError::GraspOffObject { robot: 2, .. }
    ));

    let mut t = d.clone();
    t.object.grasps.swap(1, 3);
    assert!(matches!(err(&t), FormationError::GraspOrder { .. }));

    let mut t = d.clone();
    t.robot.q2 = Limits::new(0.03, 0.15);
    assert!(matches!(err(&t), FormationError::InfeasibleQ2Range { .. }));

    let mut t = d.clone();
    t.robot.q2.lower = -0.1;
    assert!(matches!(err(&t), FormationError::OutOfRange { .. }));

    let mut t = d.clone();
    t.self_collision_margin_m = -1.0;
    assert!(matches!(err(&t), FormationError::OutOfRange { .. }));

    // A regular "2-gon" is a degenerate polygon; two robots use the plate instead.
    let t = TeamConfig {
        object: ObjectConfig::regular_polygon(2, 0.3),
        ..d.clone()
    };
    assert!(matches!(err(&t), FormationError::TooFewVertices { .. }));

    // Clockwise polygons are accepted (normalised to CCW by the model).
    let mut t = d.clone();
    t.robot.footprint.reverse();
    t.validate().unwrap();
    let m = FormationModel::new(&t).unwrap();
    assert_eq!(m.footprint(), &RobotConfig::default().footprint[..]);

    // Errors display the field and value.
    let mut t = d;
    t.robot.q1 = Limits::new(1.0, 0.0);
    let msg = err(&t).to_string();
    assert!(
        msg.contains("robot.q1") && msg.contains('1') && msg.contains('0'),
        "{msg}"
    );
}

#[test]
fn layout_indices() {
    let l = FormationLayout::with_offset(3, 10);
    assert_eq!(l.len(), 21);
    assert_eq!(l.range(), 10..31);
    assert_eq!((l.px(), l.py(), l.psi()), (10, 11, 12));
    assert_eq!(l.robot(2), 25);
    assert_eq!(
        [l.x(1), l.y(1), l.phi(1), l.q1(1), l.q2(1), l.q3(1)],
        [19, 20, 21, 22, 23, 24]
    );
    assert_eq!(l.state(1, RobotState::Q2), 23);
    let v: Vec<f64> = (0..31).map(f64::from).collect();
    assert_eq!(
        l.robot_states(&v, 1).unwrap(),
        [19.0, 20.0, 21.0, 22.0, 23.0, 24.0]
    );
    assert_eq!(l.object_pose(&v).unwrap(), [10.0, 11.0, 12.0]);
    assert!(l.robot_states(&v, 3).is_none() && l.robot_states(&v[..25], 2).is_none());
    assert_eq!(l.input_len(), 18);
    assert_eq!(l.input(2, 4), 16);
}

#[test]
fn joint_and_input_checks() {
    let m = FormationModel::new(&TeamConfig::default()).unwrap();
    let b = m.admissible_box(0).unwrap();
    let x = m
        .formation_from_object_pose([0.0; 3], &[[0.0, 0.21, 0.0]; 5])
        .unwrap();
    m.check_joint_limits(&x, 0.0).unwrap();
    let x = m
        .formation_from_object_pose([0.0; 3], &[[0.0, 0.21, b.q3.upper + 0.01]; 5])
        .unwrap();
    assert!(matches!(
        m.check_joint_limits(&x, 0.0),
        Err(FormationError::JointLimitViolated {
            robot: 0,
            joint: "q3",
            ..
        })
    ));
    m.check_physical_joint_limits(&x, 0.0).unwrap();
    let mut u = vec![0.0; 30];
    m.check_inputs(&u, 0.0).unwrap();
    u[6 + 4] = 0.2;
    assert!(matches!(
        m.check_inputs(&u, 0.0),
        Err(FormationError::JointLimitViolated {
            robot: 1,
            joint: "u.q2dot",
            ..
        })
    ));
    assert!(matches!(
        m.check_inputs(&u[..5], 0.0),
        Err(FormationError::DimensionMismatch { .. })
    ));
    assert_eq!(m.admissible_boxes().len(), 5);
    let (lo, hi) = b.bounds();
    assert_eq!(lo, [b.q1.lower, b.q2.lower, b.q3.lower]);
    assert_eq!(hi, [b.q1.upper, b.q2.upper, b.q3.upper]);
}
