//! The simulator's sensing model (`sensing:` in a scenario): every field range-checked
//! with an error naming it; the ideal default is the ideal loop, step for step; with noise
//! and delay the team plans from the estimate, and what is recorded (states, grasp error,
//! margins) is the true team's.

use mmr_core::formation::FormationModel;
use mmr_core::scenario::Scenario;
use mmr_core::simulation::{simulate, Outcome, SimulationResult};
use mmr_core::{global_plan, reference, regions};
use std::path::PathBuf;

fn text(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    std::fs::read_to_string(path).unwrap()
}

fn with_sensing(name: &str, sensing: &str) -> Scenario {
    Scenario::from_yaml_str(&format!("{}\nsensing: {sensing}\n", text(name)), name).unwrap()
}

fn run(s: &Scenario) -> SimulationResult {
    let free = regions::decompose(s).unwrap();
    let plan = global_plan::plan(s, &free).unwrap();
    let reference = reference::for_plan(s, &free, &plan);
    simulate(s, &free, &plan, &reference).unwrap()
}

#[test]
fn sensing_fields_out_of_range_are_refused_naming_the_field() {
    for (sensing, field, value) in [
        ("{noise_m: 0.5}", "sensing.noise_m", "0.5"),
        ("{noise_m: -0.001}", "sensing.noise_m", "-0.001"),
        ("{noise_rad: 0.2}", "sensing.noise_rad", "0.2"),
        ("{noise_rad: .nan}", "sensing.noise_rad", "NaN"),
        ("{delay_s: 0.31}", "sensing.delay_s", "0.31"),
        ("{delay_s: -1}", "sensing.delay_s", "-1"),
    ] {
        let full = format!("{}\nsensing: {sensing}\n", text("hardware_2mmr.yaml"));
        let e = Scenario::from_yaml_str(&full, "test").unwrap_err();
        let m = e.to_string();
        assert_eq!(e.field(), Some(field), "{m}");
        assert!(m.contains(value) && m.contains("must be in ["), "{m}");
    }
    let full = format!("{}\nsensing: {{noise: 0.01}}\n", text("hardware_2mmr.yaml"));
    let m = Scenario::from_yaml_str(&full, "test")
        .unwrap_err()
        .to_string();
    assert!(m.contains("sensing") && m.contains("noise"), "{m}");
}

#[test]
fn ideal_sensing_is_the_ideal_loop_and_is_not_written() {
    let plain = Scenario::from_yaml_str(&text("hardware_2mmr.yaml"), "plain").unwrap();
    let seeded = with_sensing("hardware_2mmr.yaml", "{seed: 9, noise_m: 0, delay_s: 0}");
    assert!(seeded.sensing.is_ideal());
    assert!(!seeded.to_yaml().unwrap().contains("\nsensing:"));
    let (a, b) = (run(&plain), run(&seeded));
    assert_eq!(a.outcome, b.outcome);
    assert_eq!(a.steps, b.steps);
}

#[test]
fn noisy_delayed_team_holds_the_true_grasp_and_reaches() {
    let s = with_sensing(
        "hardware_2mmr.yaml",
        "{noise_m: 0.005, noise_rad: 0.005, delay_s: 0.05, seed: 3}",
    );
    let r = run(&s);
    assert_eq!(r.outcome, Outcome::ReachedGoal);
    let model = FormationModel::new(&s.team).unwrap();
    let (lo, hi) = s.team.robot.input_bounds();
    let mut worst: f64 = 0.0;
    for step in &r.steps {
        // the recorded residual is that of the recorded (true) states at their fitted pose
        let mut x = step.object.to_vec();
        for q in &step.robots {
            x.extend_from_slice(q);
        }
        let residual = model.grasp_residual(&x).unwrap();
        assert!((residual - step.grasp_residual).abs() < 1e-12);
        worst = worst.max(residual);
        assert!(step.static_margin_m > 0.0 && step.dynamic_margin_m > 0.0);
        for u in &step.controls {
            for k in 0..6 {
                assert!(u[k] >= lo[k] - 1e-12 && u[k] <= hi[k] + 1e-12, "{u:?}");
            }
        }
    }
    // the true robots are separate bodies: noise and delay open the grasp a little (an
    // ideal run holds it to 1e-4), and the estimate and feedback keep it within 5 mm
    assert!(
        worst > 1e-4,
        "grasp error {worst}: the truth is not recorded"
    );
    assert!(worst <= 5e-3, "grasp error {worst}");
    assert_eq!(r.summary.max_grasp_residual, worst);
}

#[test]
fn a_different_noise_seed_is_a_different_run() {
    let a = run(&with_sensing(
        "hardware_2mmr.yaml",
        "{noise_m: 0.005, seed: 1}",
    ));
    let b = run(&with_sensing(
        "hardware_2mmr.yaml",
        "{noise_m: 0.005, seed: 2}",
    ));
    let c = run(&with_sensing(
        "hardware_2mmr.yaml",
        "{noise_m: 0.005, seed: 1}",
    ));
    assert_ne!(a.steps, b.steps);
    assert_eq!(a.steps, c.steps);
}
