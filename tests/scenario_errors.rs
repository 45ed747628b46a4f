//! Every kind of bad scenario gives its own clear error naming the field (and the line and
//! column where the field is written).

use mmr_core::geometry::PolygonError;
use mmr_core::scenario::{Scenario, ScenarioError};

const GOOD: &str = "\
world:
  bounds: [0, 0, 10, 10]
  obstacles:
    - [[4, 4], [6, 4], [6, 6], [4, 6]]
task:
  start: [1, 1, 0]
  goal: [9, 9, 0]
";

fn err(text: &str) -> ScenarioError {
    match Scenario::from_yaml_str(text, "bad.yaml") {
        Ok(_) => panic!("accepted a bad scenario:\n{text}"),
        Err(e) => e,
    }
}

fn located(e: &ScenarioError) -> (usize, usize) {
    match e {
        ScenarioError::Located { line, column, .. } | ScenarioError::Parse { line, column, .. } => {
            (*line, *column)
        }
        other => panic!("error carries no location: {other:?}"),
    }
}

#[test]
fn minimal_scenario_gets_the_paper_defaults() {
    let s = Scenario::from_yaml_str(GOOD, "good.yaml").unwrap();
    assert_eq!(s.planner.d_safe_m, 0.05);
    assert_eq!(s.planner.d_safe_dyn_m, 0.1);
    assert_eq!(s.planner.operating_speed_mps, 0.15);
    assert_eq!(s.regions.coverage_target, 0.95);
    // The resolved scenario round-trips through YAML.
    let again = Scenario::from_yaml_str(&s.to_yaml().unwrap(), "again.yaml").unwrap();
    assert_eq!(s, again);
}

#[test]
fn unknown_field_names_path_line_and_column() {
    let e = err(&GOOD.replace("  goal: [9, 9, 0]", "  goal: [9, 9, 0]\n  speed: 3"));
    match &e {
        ScenarioError::Parse {
            path,
            line,
            message,
            ..
        } => {
            assert_eq!(path, "task.speed");
            assert_eq!(*line, 8);
            assert!(message.contains("speed"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let e = err(&format!("{GOOD}regions:\n  iris:\n    max_iters: 3\n"));
    assert!(
        matches!(&e, ScenarioError::Parse { path, .. } if path == "regions.iris.max_iters"),
        "{e}"
    );
}

#[test]
fn wrong_type_and_missing_field() {
    let e = err(&GOOD.replace("start: [1, 1, 0]", "start: [1, 1]"));
    assert!(
        matches!(&e, ScenarioError::Parse { path, .. } if path == "task.start"),
        "{e}"
    );
    let e = err("world:\n  bounds: [0, 0, 1, 1]\n");
    assert!(e.to_string().contains("task"), "{e}");
}

#[test]
fn self_intersecting_obstacle() {
    // a simple non-convex obstacle is split (world.non_convex); one whose edges cross is
    // refused, naming the obstacle and the two edges
    let s = Scenario::from_yaml_str(
        &GOOD.replace(
            "[[4, 4], [6, 4], [6, 6], [4, 6]]",
            "[[4, 4], [6, 4], [5, 5], [6, 6], [4, 6]]",
        ),
        "good.yaml",
    )
    .unwrap();
    assert_eq!(s.obstacle_polygons().unwrap().len(), 2);
    let e = err(&GOOD.replace(
        "[[4, 4], [6, 4], [6, 6], [4, 6]]",
        "[[4, 4], [6, 4], [4, 6], [6, 6]]",
    ));
    assert!(
        matches!(e.inner(), ScenarioError::Obstacle { field, source: PolygonError::SelfIntersecting { edges: [1, 3] } } if field == "world.obstacles[0]"),
        "{e}"
    );
    assert!(e.to_string().contains("edge 1 crosses edge 3"), "{e}");
    assert_eq!(located(&e), (4, 7));
    assert!(e.to_string().starts_with("bad.yaml:4:7:"), "{e}");
}

#[test]
fn degenerate_obstacle() {
    let e = err(&GOOD.replace(
        "[[4, 4], [6, 4], [6, 6], [4, 6]]",
        "[[4, 4], [5, 4], [6, 4]]",
    ));
    assert!(
        matches!(
            e.inner(),
            ScenarioError::Obstacle {
                source: PolygonError::Degenerate { .. },
                ..
            }
        ),
        "{e}"
    );
    let e = err(&GOOD.replace("[[4, 4], [6, 4], [6, 6], [4, 6]]", "[[4, 4], [6, 4]]"));
    assert!(
        matches!(
            e.inner(),
            ScenarioError::Obstacle {
                source: PolygonError::TooFewVertices(2),
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn obstacle_outside_bounds() {
    let e = err(&GOOD.replace("[6, 6], [4, 6]", "[6, 11], [4, 6]"));
    assert!(
        matches!(e.inner(), ScenarioError::InvalidValue { field, message } if field == "world.obstacles[0]" && message.contains("outside")),
        "{e}"
    );
}

#[test]
fn start_or_goal_inside_an_obstacle() {
    let e = err(&GOOD.replace("start: [1, 1, 0]", "start: [5, 5, 0]"));
    assert!(
        matches!(e.inner(), ScenarioError::NotInFreeSpace { field, message } if field == "task.start" && message.contains("obstacles[0]")),
        "{e}"
    );
    assert_eq!(located(&e).0, 6);
    let e = err(&GOOD.replace("goal: [9, 9, 0]", "goal: [19, 9, 0]"));
    assert!(
        matches!(e.inner(), ScenarioError::NotInFreeSpace { field, .. } if field == "task.goal"),
        "{e}"
    );
}

#[test]
fn negative_radius_and_nan() {
    let dynamic = format!(
        "{GOOD}dynamic_obstacles:\n  - {{position: [3, 5], velocity: [0.1, 0], radius: -0.2}}\n"
    );
    let e = err(&dynamic);
    assert!(
        matches!(e.inner(), ScenarioError::InvalidValue { field, .. } if field == "dynamic_obstacles[0].radius"),
        "{e}"
    );
    assert_eq!(located(&e).0, 9);
    let e = err(&GOOD.replace("goal: [9, 9, 0]", "goal: [9, .nan, 0]"));
    assert!(
        matches!(e.inner(), ScenarioError::InvalidValue { field, .. } if field == "task.goal[1]"),
        "{e}"
    );
    let e = err(&GOOD.replace("[6, 6], [4, 6]", "[6, .inf], [4, 6]"));
    assert!(
        matches!(
            e.inner(),
            ScenarioError::Obstacle {
                source: PolygonError::NonFinite { index: 2, .. },
                ..
            }
        ),
        "{e}"
    );
}

/// The scenario `GOOD` plus `extra` is rejected as an invalid value of `field`.
fn invalid_value(extra: &str, field: &str) -> ScenarioError {
    let e = err(&format!("{GOOD}{extra}"));
    assert!(
        matches!(e.inner(), ScenarioError::InvalidValue { field: f, .. } if f == field),
        "{extra:?}: {e}"
    );
    e
}

#[test]
fn bad_settings() {
    invalid_value(
        "regions:\n  coverage_target: 1.5\n",
        "regions.coverage_target",
    );
    for bad in ["0", "-5", ".inf", ".nan"] {
        invalid_value(
            &format!("regions:\n  max_extent_m: {bad}\n"),
            "regions.max_extent_m",
        );
    }
    invalid_value(
        "planner:\n  operating_speed_mps: 0\n",
        "planner.operating_speed_mps",
    );
    invalid_value("nmpc:\n  rti_backoff_m: -0.01\n", "nmpc.rti_backoff_m");
    for bad in ["0", "0.5", ".nan"] {
        invalid_value(
            &format!("nmpc:\n  qp_tolerance: {bad}\n"),
            "nmpc.qp_tolerance",
        );
    }
    invalid_value(
        "nmpc:\n  max_interior_point_iterations: 0\n",
        "nmpc.max_interior_point_iterations",
    );
    // the interior-point method runs on the banded normal equations
    let e = invalid_value("nmpc:\n  qp_solver: clarabel\n", "nmpc.nlp_solver");
    assert!(e.to_string().contains("qp_solver: banded"), "{e}");
    let e = err(&format!("{GOOD}nmpc:\n  nlp_solver: newton\n"));
    assert!(
        e.to_string().contains("interior_point") && e.to_string().contains("sqp"),
        "the error should list the variants: {e}"
    );
    let e = err(&GOOD.replace("bounds: [0, 0, 10, 10]", "bounds: [10, 0, 0, 10]"));
    assert!(
        matches!(e.inner(), ScenarioError::InvalidValue { field, .. } if field == "world.bounds"),
        "{e}"
    );
}

#[test]
fn missing_file_is_an_io_error() {
    assert!(matches!(
        Scenario::from_file("does/not/exist.yaml"),
        Err(ScenarioError::Io { .. })
    ));
}
