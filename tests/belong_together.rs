//! Objects computed from one scenario are refused with another (regions, plans), a run
//! does not start in a collision, and the online planner's arguments are checked: each
//! failure is an error naming what is wrong, never a panic or a silently dropped input.

use mmr_core::global_plan::{plan, PlanError};
use mmr_core::nmpc::{NmpcError, NmpcPlanner, ObstacleEstimate};
use mmr_core::reference;
use mmr_core::regions::decompose;
use mmr_core::scenario::{Scenario, ScenarioError};
use mmr_core::simulation::{simulate, SimulationError};

const WORLD: &str = "\
world:
  bounds: [0, 0, 10, 10]
  obstacles:
    - [[4, 4], [6, 4], [6, 6], [4, 6]]
task:
  start: [1.5, 1.5, 0]
  goal: [8.5, 8.5, 0]
";

fn scenario(extra: &str) -> Scenario {
    Scenario::from_yaml_str(&format!("{WORLD}{extra}"), "test.yaml").unwrap()
}

#[test]
fn regions_and_plans_of_another_scenario_are_refused() {
    let a =
        scenario("dynamic_obstacles:\n  - {position: [8, 2], velocity: [0, 0.05], radius: 0.2}\n");
    let b = Scenario::from_yaml_str(
        &format!("{WORLD}\n").replace(
            "[[4, 4], [6, 4], [6, 6], [4, 6]]",
            "[[3, 6], [7, 6], [7, 7], [3, 7]]",
        ),
        "b.yaml",
    )
    .unwrap();
    let free_a = decompose(&a).unwrap();
    let free_b = decompose(&b).unwrap();
    let plan_a = plan(&a, &free_a).unwrap();
    // a plan of a's regions with b
    match plan(&b, &free_a) {
        Err(PlanError::Scenario(ScenarioError::Mismatch { what, .. })) => {
            assert_eq!(what, "regions")
        }
        other => panic!("{other:?}"),
    }
    let reference = reference::for_plan(&a, &free_a, &plan_a);
    let x0 = plan_a.nodes[0].configuration();
    for (free, what) in [(&free_b, "plan"), (&free_a, "regions")] {
        let err = NmpcPlanner::new(&b, free, &plan_a, reference.clone(), &x0)
            .err()
            .expect("accepted objects of another scenario");
        match &err {
            NmpcError::Scenario(ScenarioError::Mismatch { what: w, .. }) => {
                assert_eq!(w, what, "{err}")
            }
            other => panic!("{other}"),
        }
        assert!(
            err.to_string().contains("computed for another scenario"),
            "{err}"
        );
        match simulate(&b, free, &plan_a, &reference) {
            Err(SimulationError::Nmpc(NmpcError::Scenario(ScenarioError::Mismatch { .. }))) => {}
            other => panic!("{:?}", other.map(|r| r.outcome)),
        }
    }
    // the task and the dynamic obstacles are not part of the identity: a replanning from
    // elsewhere (and the same world with other obstacles) keeps the regions
    let mut moved = a.clone();
    moved.task.start = [2.0, 1.5, 0.3];
    moved.dynamic_obstacles.clear();
    assert!(plan(&moved, &free_a).is_ok());
}

#[test]
fn a_dynamic_obstacle_on_the_start_formation_is_refused() {
    let s = scenario("dynamic_obstacles:\n  - {position: [8, 8], velocity: [0, 0], radius: 0.2}\n  - {position: [1.6, 1.5], velocity: [0.1, 0], radius: 0.3}\n");
    let free = decompose(&s).unwrap();
    let p = plan(&s, &free).unwrap();
    let reference = reference::for_plan(&s, &free, &p);
    match simulate(&s, &free, &p, &reference) {
        Err(SimulationError::Scenario(e)) => {
            assert_eq!(e.field(), Some("dynamic_obstacles[1]"), "{e}");
            assert!(
                e.to_string().contains("overlaps the start formation")
                    && e.to_string().contains("[1.6, 1.5]"),
                "{e}"
            );
        }
        other => panic!("{:?}", other.map(|r| r.outcome)),
    }
}

#[test]
fn horizon_arguments_are_checked_not_dropped() {
    let s =
        scenario("dynamic_obstacles:\n  - {position: [8, 2], velocity: [0, 0.05], radius: 0.2}\n");
    let free = decompose(&s).unwrap();
    let p = plan(&s, &free).unwrap();
    let reference = reference::for_plan(&s, &free, &p);
    let x0 = p.nodes[0].configuration();
    let mut planner = NmpcPlanner::new(&s, &free, &p, reference, &x0).unwrap();
    let o = ObstacleEstimate {
        position: [8.0, 2.0],
        velocity: [0.0, 0.05],
        radius: 0.2,
    };
    let input = |r: Result<_, NmpcError>| match r {
        Err(NmpcError::Input { argument, message }) => (argument, message),
        Err(other) => panic!("{other}"),
        Ok(_) => panic!("accepted"),
    };
    // one slot: a second obstacle would be ignored, so it is an error
    let (argument, message) = input(planner.plan(0.0, &x0, &[o, o]));
    assert_eq!(argument, "obstacles");
    assert!(
        message.contains("2 obstacle estimates for 1 slots"),
        "{message}"
    );
    let (argument, message) = input(planner.plan(f64::NAN, &x0, &[o]));
    assert_eq!(argument, "t");
    assert!(message.contains("NaN"), "{message}");
    let (argument, message) =
        input(planner.plan(0.0, &x0, &[ObstacleEstimate { radius: -0.1, ..o }]));
    assert_eq!(argument, "obstacles[0].radius");
    assert!(message.contains("-0.1"), "{message}");
    let (argument, message) = input(planner.plan(
        0.0,
        &x0,
        &[ObstacleEstimate {
            position: [1e308, 2.0],
            ..o
        }],
    ));
    assert_eq!(argument, "obstacles[0].position[0]");
    assert!(message.contains("1e308"), "{message}");
    // time does not run backwards once a horizon was usable
    let first = planner.plan(1.0, &x0, &[o]).unwrap();
    assert!(first.status.usable());
    let (argument, message) = input(planner.plan(0.5, &x0, &[o]));
    assert_eq!(argument, "t");
    assert!(message.contains("backwards"), "{message}");
}
