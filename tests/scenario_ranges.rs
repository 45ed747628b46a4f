//! Every numeric scenario field has a physical range checked at load time: a value out of
//! it is refused with an error naming the field, the value and the range (never a panic,
//! a hang or a solver message later). Each case here is one class of issue-reported input.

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

/// `GOOD` with `section:\n  key: value` appended (or the replacement made) is refused as
/// an invalid value of `field`, and the message names the field and the value as written.
fn refused(text: &str, field: &str, value: &str) -> String {
    let e = err(text);
    let message = e.to_string();
    assert_eq!(e.field(), Some(field), "{message}");
    assert!(message.contains(&format!("`{field}`")), "{message}");
    assert!(
        message.contains(value),
        "the message should show the value {value}: {message}"
    );
    message
}

fn with(section: &str) -> String {
    format!("{GOOD}{section}")
}

#[test]
fn huge_horizon_is_refused_before_allocating_it() {
    let m = refused(
        &with("nmpc:\n  horizon_s: 1e308\n"),
        "nmpc.horizon_s",
        "1e308",
    );
    assert!(m.contains("[0.01, 60] s"), "{m}");
    // in range but too many steps of Tc: N_h bounded
    let m = refused(
        &with("planner:\n  step_s: 0.01\nnmpc:\n  horizon_s: 50\n  execution_s: 2\n"),
        "nmpc.horizon_s",
        "5000 steps",
    );
    assert!(m.contains("[1, 400]"), "{m}");
}

#[test]
fn tiny_steps_and_speeds_are_refused_not_looped_on() {
    refused(
        &with("planner:\n  step_s: 1e-320\n"),
        "planner.step_s",
        "1e-320",
    );
    refused(
        &with("planner:\n  operating_speed_mps: 1e-320\n"),
        "planner.operating_speed_mps",
        "1e-320",
    );
    refused(
        &with("planner:\n  d_safe_m: 1e-320\n"),
        "planner.d_safe_m",
        "1e-320",
    );
    // each in range, together too many reference steps for this world
    let m = refused(
        &with("planner:\n  step_s: 0.01\n  operating_speed_mps: 0.01\n"),
        "planner.step_s",
        "141421 steps",
    );
    assert!(m.contains("100000"), "{m}");
}

#[test]
fn sample_and_seed_counts_are_bounded() {
    refused(
        &with("regions:\n  coverage_samples: 1000000000\n"),
        "regions.coverage_samples",
        "1000000000",
    );
    refused(
        &with("regions:\n  max_random_seeds: 100000000\n"),
        "regions.max_random_seeds",
        "100000000",
    );
    refused(
        &with("regions:\n  iris:\n    max_iterations: 1000000\n"),
        "regions.iris.max_iterations",
        "1000000",
    );
}

#[test]
fn values_beyond_physics_are_refused_with_their_range() {
    refused(
        &GOOD.replace(
            "goal: [9, 9, 0]",
            "goal: [9, 9, 0]\n  goal_tolerance_m: 1e308",
        ),
        "task.goal_tolerance_m",
        "1e308",
    );
    refused(
        &GOOD.replace(
            "goal: [9, 9, 0]",
            "goal: [9, 9, 0]\n  goal_tolerance_m: .nan",
        ),
        "task.goal_tolerance_m",
        "NaN",
    );
    refused(
        &GOOD.replace(
            "goal: [9, 9, 0]",
            "goal: [9, 9, 0]\n  goal_tolerance_m: -0.1",
        ),
        "task.goal_tolerance_m",
        "-0.1",
    );
    refused(
        &with("planner:\n  d_safe_m: 1e308\n"),
        "planner.d_safe_m",
        "1e308",
    );
    refused(
        &with("nmpc:\n  weight_terminal: 1e308\n"),
        "nmpc.weight_terminal",
        "1e308",
    );
    refused(
        &with("nmpc:\n  weight_input: [0.05, 0.05, 0.25, 2.5, -1, 2.5]\n"),
        "nmpc.weight_input[4]",
        "-1",
    );
    refused(
        &with("nmpc:\n  time_limit_s: 1e308\n"),
        "nmpc.time_limit_s",
        "1e308",
    );
    refused(
        &with("nmpc:\n  sensing_range_m: .inf\n"),
        "nmpc.sensing_range_m",
        "inf",
    );
    refused(
        &GOOD.replace("[0, 0, 10, 10]", "[0, 0, 1e308, 10]"),
        "world.bounds[2]",
        "1e308",
    );
    refused(
        &GOOD.replace("[0, 0, 10, 10]", "[0, 0, 5000, 10]"),
        "world.bounds",
        "5000",
    );
    refused(
        &GOOD.replace("start: [1, 1, 0]", "start: [1, 1, 1e308]"),
        "task.start[2]",
        "1e308",
    );
}

#[test]
fn dynamic_obstacles_in_range() {
    let dynamic = |d: &str| with(&format!("dynamic_obstacles:\n  - {d}\n"));
    refused(
        &dynamic("{position: [3, 5], velocity: [0.1, 0], radius: -0.2}"),
        "dynamic_obstacles[0].radius",
        "-0.2",
    );
    refused(
        &dynamic("{position: [3, 5], velocity: [0.1, 0], radius: 50}"),
        "dynamic_obstacles[0].radius",
        "50",
    );
    refused(
        &dynamic("{position: [3, 1e308], velocity: [0.1, 0], radius: 0.2}"),
        "dynamic_obstacles[0].position[1]",
        "1e308",
    );
    refused(
        &dynamic("{position: [3, 5], velocity: [1e308, 0], radius: 0.2}"),
        "dynamic_obstacles[0].velocity[0]",
        "1e308",
    );
    refused(
        &dynamic("{position: [3, 5], velocity: [0.1, 0], radius: 0.2, motion: {type: circular, angular_rate_radps: 1e9}}"),
        "dynamic_obstacles[0].motion.angular_rate_radps",
        "1e9",
    );
}

/// A regular `n`-gon object of circumradius `r` grasped at its vertices.
fn polygon_team(n: usize, r: f64) -> String {
    let vertices: Vec<String> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            format!("[{}, {}]", r * a.cos(), r * a.sin())
        })
        .collect();
    let grasps: Vec<String> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            format!("{{point: [{}, {}], angle: {a}}}", r * a.cos(), r * a.sin())
        })
        .collect();
    format!(
        "team:\n  object:\n    vertices: [{}]\n    grasps: [{}]\n",
        vertices.join(", "),
        grasps.join(", ")
    )
}

#[test]
fn a_team_that_cannot_exist_is_bad_input() {
    for n in [12, 50] {
        let e = err(&with(&polygon_team(n, 0.35)));
        assert!(
            matches!(e.inner(), ScenarioError::Team { .. }),
            "n = {n}: {e}"
        );
        assert!(
            e.to_string().contains("field `team`") && e.to_string().contains(&format!("of {n}")),
            "{e}"
        );
    }
    // nine robots fit around the same object: a team that exists loads (whether it
    // passes a world's doors is the planner's answer)
    Scenario::from_yaml_str(&with(&polygon_team(9, 0.35)), "n9.yaml").unwrap();
    let e = err(&with("team:\n  self_collision_margin_m: 5\n"));
    assert!(
        matches!(e.inner(), ScenarioError::Team { .. })
            && e.to_string().contains("self_collision_margin_m")
            && e.to_string().contains('5'),
        "{e}"
    );
    let e = err(&with("team:\n  robot:\n    base_velocity: {vx: {lower: -1e308, upper: 0.3}, vy: {lower: -0.3, upper: 0.3}, omega: {lower: -0.6, upper: 0.6}}\n"));
    assert!(
        e.to_string().contains("robot.base_velocity.vx.lower") && e.to_string().contains("1e308"),
        "{e}"
    );
    let e = err(&with(
        "team:\n  robot:\n    footprint: [[0, 0], [1e-9, 0], [0, 1e-9]]\n",
    ));
    assert!(e.to_string().contains("robot.footprint"), "{e}");
    // the same tiny triangle as a static obstacle is refused too (one rule for both)
    let e = err(&GOOD.replace(
        "[[4, 4], [6, 4], [6, 6], [4, 6]]",
        "[[4, 4], [4.000000001, 4], [4, 4.000000001]]",
    ));
    assert!(e.to_string().contains("world.obstacles[0]"), "{e}");
}

#[test]
fn headings_are_wrapped() {
    let s = Scenario::from_yaml_str(
        &GOOD.replace("goal: [9, 9, 0]", "goal: [9, 9, 1e9]"),
        "wrap.yaml",
    )
    .unwrap();
    let psi = s.task.goal[2];
    assert!(
        psi > -std::f64::consts::PI && psi <= std::f64::consts::PI,
        "{psi}"
    );
    assert!(
        ((1e9_f64 - psi) / std::f64::consts::TAU).fract().abs() < 1e-6
            || ((1e9_f64 - psi) / std::f64::consts::TAU).fract().abs() > 1.0 - 1e-6
    );
    let s = Scenario::from_yaml_str(
        &GOOD.replace("start: [1, 1, 0]", "start: [1, 1, -3.5]"),
        "wrap.yaml",
    )
    .unwrap();
    assert!(
        (s.task.start[2] - (-3.5 + std::f64::consts::TAU)).abs() < 1e-12,
        "{}",
        s.task.start[2]
    );
}

#[test]
fn type_errors_speak_the_scenario_language() {
    for (text, field) in [
        (
            with("regions:\n  coverage_samples: 1.5\n"),
            "regions.coverage_samples",
        ),
        (
            with("regions:\n  coverage_samples: -1\n"),
            "regions.coverage_samples",
        ),
        (with("random_seed: 1e30\n"), "random_seed"),
        (
            with("nmpc:\n  max_failed_horizons: true\n"),
            "nmpc.max_failed_horizons",
        ),
    ] {
        let e = err(&text);
        let m = e.to_string();
        assert_eq!(e.field(), Some(field), "{m}");
        for rust in ["u64", "usize", "u32", "f64", "i64"] {
            assert!(!m.contains(rust), "Rust type name {rust} in {m}");
        }
        assert!(m.contains("whole number"), "{m}");
    }
}
