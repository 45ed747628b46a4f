//! Static obstacles that appear during a run (`world.appearing_obstacles`): the pallet of
//! `scenarios/pallet_drop.yaml` lands on the path the team planned, the team plans anew
//! from where it is and reaches the goal without touching it, while the same run without
//! the pallet drives through where it lies (so the test bites); bad entries are errors
//! naming the field.

use mmr_core::formation::FormationModel;
use mmr_core::pipeline;
use mmr_core::scenario::Scenario;
use mmr_core::simulation::{CollisionChecker, Outcome, ReplanReason, Step};
use std::path::PathBuf;

const STATIC_TOLERANCE_M: f64 = 5e-3;

fn pallet_drop_text() -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/pallet_drop.yaml");
    std::fs::read_to_string(path).unwrap()
}

fn pallet_drop() -> Scenario {
    Scenario::from_yaml_str(&pallet_drop_text(), "pallet_drop.yaml").unwrap()
}

/// The flat configuration `[p, psi, q_1 .. q_n]` of a logged step.
fn configuration(step: &Step) -> Vec<f64> {
    let mut x = step.object.to_vec();
    for r in &step.robots {
        x.extend_from_slice(r);
    }
    x
}

fn inside(polygon: &[[f64; 2]], p: [f64; 2]) -> bool {
    // convex, either winding: p on the same side of every edge
    let sides: Vec<f64> = (0..polygon.len())
        .map(|k| {
            let (a, b) = (polygon[k], polygon[(k + 1) % polygon.len()]);
            (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
        })
        .collect();
    sides.iter().all(|&s| s > 0.0) || sides.iter().all(|&s| s < 0.0)
}

#[test]
fn a_pallet_dropped_on_the_path_is_avoided_and_the_goal_reached() {
    let scenario = pallet_drop();
    let pallet = scenario.world.appearing_obstacles[0].clone();
    let (offline, result) = pipeline::run(&scenario).unwrap();
    // the pallet lies on the path planned offline
    assert!(
        offline
            .reference
            .samples
            .iter()
            .any(|s| inside(&pallet.vertices, s.position)),
        "the offline reference should cross the pallet"
    );
    assert_eq!(result.outcome, Outcome::ReachedGoal);
    assert_eq!(result.replans.len(), 1, "{:?}", result.replans);
    let replan = &result.replans[0];
    assert_eq!(replan.reason, ReplanReason::ObstacleAppeared);
    assert!((replan.t - pallet.t).abs() < 1e-9 && replan.error.is_none());
    assert!(replan.path_length_m.unwrap() > 0.0);

    // the real shapes, checked against the world that holds the pallet, from the moment
    // it appeared on
    let model = FormationModel::new(&scenario.team).unwrap();
    let with_pallet = scenario.with_obstacle(&pallet.vertices).unwrap();
    let checker = CollisionChecker::new(&with_pallet, &model).unwrap();
    let after: Vec<&Step> = result.steps.iter().filter(|s| s.t >= pallet.t).collect();
    assert!(after.len() > 10);
    let mut closest = f64::INFINITY;
    for step in &after {
        let m = checker
            .margins(&model, &configuration(step), step.t)
            .unwrap();
        closest = closest.min(m.static_m);
        assert!(m.static_m >= step.static_margin_m - 1e-9);
    }
    assert!(
        closest >= scenario.planner.d_safe_m - STATIC_TOLERANCE_M,
        "closest {closest} m"
    );
    assert!(result.summary.min_static_margin_m >= scenario.planner.d_safe_m - STATIC_TOLERANCE_M);

    // without the pallet the team drives through where it lies
    let mut without = scenario.clone();
    without.world.appearing_obstacles.clear();
    let (_, unaware) = pipeline::run(&without).unwrap();
    assert_eq!(unaware.outcome, Outcome::ReachedGoal);
    assert!(unaware.replans.is_empty());
    let hit = unaware
        .steps
        .iter()
        .filter(|s| s.t >= pallet.t)
        .map(|s| {
            checker
                .margins(&model, &configuration(s), s.t)
                .unwrap()
                .static_m
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        hit <= 0.0,
        "the run without the pallet should pass through it ({hit} m)"
    );
}

fn error_field(text: &str) -> String {
    let e = Scenario::from_yaml_str(text, "bad.yaml").unwrap_err();
    e.inner().field().unwrap_or_default().to_string()
}

#[test]
fn a_bad_appearing_obstacle_names_its_field() {
    let good = pallet_drop_text();
    let entry = "    - t: 10.0\n      vertices: [[4.9, 2.6], [6.1, 2.6], [6.1, 3.4], [4.9, 3.4]]\n";
    assert!(good.contains(entry));
    let with = |replacement: &str| good.replace(entry, replacement);
    let cases = [
        (
            "    - t: -1.0\n      vertices: [[4.9, 2.6], [6.1, 2.6], [6.1, 3.4], [4.9, 3.4]]\n",
            "world.appearing_obstacles[0].t",
        ),
        (
            "    - t: .nan\n      vertices: [[4.9, 2.6], [6.1, 2.6], [6.1, 3.4], [4.9, 3.4]]\n",
            "world.appearing_obstacles[0].t",
        ),
        (
            // an L: not convex
            "    - t: 10.0\n      vertices: [[4.0, 2.0], [6.0, 2.0], [6.0, 2.5], [4.5, 2.5], [4.5, 4.0], [4.0, 4.0]]\n",
            "world.appearing_obstacles[0].vertices",
        ),
        (
            "    - t: 10.0\n      vertices: [[4.9, 2.6], [6.1, 2.6]]\n",
            "world.appearing_obstacles[0].vertices",
        ),
        (
            "    - t: 10.0\n      vertices: [[9.5, 2.6], [10.5, 2.6], [10.5, 3.4], [9.5, 3.4]]\n",
            "world.appearing_obstacles[0].vertices",
        ),
        (
            "    - t: 10.0\n      radius: 0.5\n      vertices: [[4.9, 2.6], [6.1, 2.6], [6.1, 3.4], [4.9, 3.4]]\n",
            "world.appearing_obstacles[0].radius",
        ),
        ("    - vertices: [[4.9, 2.6], [6.1, 2.6], [6.1, 3.4]]\n", "world.appearing_obstacles[0]"),
    ];
    for (replacement, field) in cases {
        let text = with(replacement);
        assert_eq!(error_field(&text), field, "{replacement}");
        let e = Scenario::from_yaml_str(&text, "bad.yaml").unwrap_err();
        assert!(e.to_string().contains("bad.yaml:"), "located: {e}");
    }
    // at run time: the obstacle given to `with_obstacle` is checked the same way
    let e = pallet_drop()
        .with_obstacle(&[[4.0, 2.0], [6.0, 2.0], [5.0, 2.0]])
        .unwrap_err();
    assert_eq!(e.field(), Some("vertices"), "{e}");
}
