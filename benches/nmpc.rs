//! One NMPC horizon (n = 5, N_h = 24) on case 1: the first horizon from the start formation
//! (cold) and the second one after executing `Te` of the first (warm start, the receding
//! horizon's steady state); the warm horizon for team sizes 2 to 5 on the case-1 map and
//! for 6, 8 and 10 on the scaling scenarios; the same warm horizon on the open-floor
//! scaling scenarios (`scaling/open_nK.yaml`, n = 2 to 10), where every team meets the same
//! loose geometry.
//! And one `rti` horizon (one QP) on case 1 (n = 5) and on the hardware setup (n = 2).
//! Every converged horizon runs with both methods, the default interior-point method
//! (`interior_point/...`) and the SQP (`sqp/...`); the warm case-1 horizon also with the
//! SQP on Clarabel QPs, for the ratio to the banded QP solver.
//! Run: `cargo bench -p mmr-core --bench nmpc`.

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkGroup, Criterion};
use mmr_core::formation::{ObjectConfig, TeamConfig};
use mmr_core::global_plan::GlobalPlan;
use mmr_core::nmpc::{NmpcNlpSolver, NmpcPlanner, ObstacleEstimate};
use mmr_core::pipeline;
use mmr_core::reference::ReferenceTrajectory;
use mmr_core::regions::FreeRegions;
use mmr_core::scenario::Scenario;

struct Offline {
    scenario: Scenario,
    free: FreeRegions,
    plan: GlobalPlan,
    reference: ReferenceTrajectory,
}

fn offline(team: Option<TeamConfig>) -> Offline {
    let mut o = offline_file("case1.yaml");
    if let Some(t) = team {
        o.scenario.team = t;
        let p = pipeline::offline(&o.scenario).unwrap_or_else(|e| panic!("{e}"));
        (o.free, o.plan, o.reference) = (p.regions, p.plan, p.reference);
    }
    o
}

fn offline_file(file: &str) -> Offline {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let scenario = match Scenario::from_file(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    let p = pipeline::offline(&scenario).unwrap_or_else(|e| panic!("{e}"));
    Offline {
        scenario,
        free: p.regions,
        plan: p.plan,
        reference: p.reference,
    }
}

/// The methods of the converged horizons, with their bench-name prefixes.
const METHODS: [(NmpcNlpSolver, &str); 2] = [
    (NmpcNlpSolver::InteriorPoint, "interior_point"),
    (NmpcNlpSolver::Sqp, "sqp"),
];

fn with_method(o: &Offline, method: NmpcNlpSolver) -> Offline {
    let mut scenario = o.scenario.clone();
    scenario.nmpc.nlp_solver = method;
    Offline {
        scenario,
        free: o.free.clone(),
        plan: o.plan.clone(),
        reference: o.reference.clone(),
    }
}

fn estimates(o: &Offline, t: f64) -> Vec<ObstacleEstimate> {
    o.scenario
        .dynamic_obstacles
        .iter()
        .map(|d| ObstacleEstimate {
            position: d.position_at(t),
            velocity: d.velocity_at(t),
            radius: d.radius,
        })
        .collect()
}

/// A planner that has solved the first horizon, and the state after executing `Te` of it.
fn after_first_horizon(o: &Offline) -> (NmpcPlanner, Vec<f64>, f64) {
    let x0 = o.plan.nodes[0].configuration();
    let mut p = NmpcPlanner::new(&o.scenario, &o.free, &o.plan, o.reference.clone(), &x0)
        .unwrap_or_else(|e| panic!("{e}"));
    let sol = p
        .plan(0.0, &x0, &estimates(o, 0.0))
        .unwrap_or_else(|e| panic!("{e}"));
    let ne = p.execution_steps();
    let te = ne as f64 * o.scenario.planner.step_s;
    (p, sol.states[ne.min(sol.states.len() - 1)].clone(), te)
}

/// An rti planner that has solved its first two horizons (the converged first one, and the
/// one where the hardware scenario's next polygon first enters, also solved to
/// convergence), and the state one `Tc` later: the next horizon is a single iteration.
fn after_two_rti_horizons(o: &Offline) -> (NmpcPlanner, Vec<f64>, f64) {
    let (mut p, x, t) = after_first_horizon(o);
    let sol = p
        .plan(t, &x, &estimates(o, t))
        .unwrap_or_else(|e| panic!("{e}"));
    let tc = o.scenario.planner.step_s;
    (p, sol.states[1].clone(), t + tc)
}

/// Benchmarks the second horizon of `o` (after executing `Te` of the first), the receding
/// horizon's steady state.
fn warm_horizon(g: &mut BenchmarkGroup<'_, WallTime>, id: String, o: &Offline) {
    g.bench_function(id, |b| {
        b.iter_batched(
            || after_first_horizon(o),
            |(mut p, x, t)| p.plan(t, &x, &estimates(o, t)).map(|s| s.factorisations),
            BatchSize::PerIteration,
        )
    });
}

fn bench(c: &mut Criterion) {
    let case1_default = offline(None);
    let x0 = case1_default.plan.nodes[0].configuration();
    let mut g = c.benchmark_group("nmpc_case1_n5");
    g.sample_size(10);
    for (method, name) in METHODS {
        let case1 = with_method(&case1_default, method);
        g.bench_function(format!("{name}/first_horizon_cold"), |b| {
            b.iter_batched(
                || {
                    NmpcPlanner::new(
                        &case1.scenario,
                        &case1.free,
                        &case1.plan,
                        case1.reference.clone(),
                        &x0,
                    )
                    .unwrap_or_else(|e| panic!("{e}"))
                },
                |mut p| {
                    p.plan(0.0, &x0, &estimates(&case1, 0.0))
                        .map(|s| s.factorisations)
                },
                BatchSize::PerIteration,
            )
        });
        warm_horizon(&mut g, format!("{name}/second_horizon_warm"), &case1);
    }
    // the same horizon by the SQP with Clarabel as the QP solver (nmpc.qp_solver: clarabel)
    let mut case1_clarabel = with_method(&case1_default, NmpcNlpSolver::Sqp);
    case1_clarabel.scenario.nmpc.qp_solver = mmr_core::nmpc::NmpcQpSolver::Clarabel;
    warm_horizon(
        &mut g,
        "sqp/second_horizon_warm_clarabel".to_string(),
        &case1_clarabel,
    );
    g.finish();

    let mut g = c.benchmark_group("nmpc_warm_horizon_by_team_size");
    g.sample_size(10);
    for n in [2usize, 3, 4, 5] {
        let object = if n == 2 {
            ObjectConfig::plate(0.5, 0.3, 0.5)
        } else {
            ObjectConfig::regular_polygon(n, 0.35)
        };
        let team = TeamConfig {
            object,
            ..TeamConfig::default()
        };
        let o = offline(Some(team));
        for (method, name) in METHODS {
            let o = with_method(&o, method);
            warm_horizon(&mut g, format!("{name}/n{n}"), &o);
        }
    }
    // larger teams: the scaling scenarios (case-1 map, doors widened for n >= 8)
    for n in [6usize, 8, 10] {
        let o = offline_file(&format!("scaling/n{n}.yaml"));
        for (method, name) in METHODS {
            let o = with_method(&o, method);
            warm_horizon(&mut g, format!("{name}/n{n}"), &o);
        }
    }
    g.finish();

    // the open floor: the same teams, one pillar, no doors
    let mut g = c.benchmark_group("nmpc_open_floor_warm_horizon_by_team_size");
    g.sample_size(20);
    for n in [2usize, 3, 4, 5, 6, 8, 10] {
        let o = offline_file(&format!("scaling/open_n{n}.yaml"));
        for (method, name) in METHODS {
            let o = with_method(&o, method);
            warm_horizon(&mut g, format!("{name}/n{n}"), &o);
        }
    }
    g.finish();

    // rti: one QP per replanning; the third horizon (a single iteration)
    let mut g = c.benchmark_group("nmpc_rti_horizon");
    g.sample_size(20);
    for (name, o) in [
        ("case1_n5", offline(None)),
        ("hardware_n2", offline_file("hardware_2mmr.yaml")),
    ] {
        let mut o = o;
        o.scenario.nmpc.mode = mmr_core::nmpc::NmpcMode::Rti;
        g.bench_function(name, |b| {
            b.iter_batched(
                || after_two_rti_horizons(&o),
                |(mut p, x, t)| {
                    let s = p
                        .plan(t, &x, &estimates(&o, t))
                        .unwrap_or_else(|e| panic!("{e}"));
                    assert_eq!(
                        s.sqp_iterations, 1,
                        "{name}: the benchmarked rti horizon should be one iteration"
                    );
                    s.sqp_iterations
                },
                BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
