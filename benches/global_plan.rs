//! The whole offline stage on case 1: regions, formation optimizations, graph search and the
//! Bezier reference. Run: `cargo bench -p mmr-core --bench global_plan`.

use criterion::{criterion_group, criterion_main, Criterion};
use mmr_core::scenario::Scenario;
use mmr_core::{global_plan, reference, regions};
use std::hint::black_box;

fn offline(s: &Scenario) -> f64 {
    let free = match regions::decompose(s) {
        Ok(f) => f,
        Err(e) => panic!("{e}"),
    };
    let plan = match global_plan::plan(s, &free) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    let waypoints: Vec<[f64; 2]> = plan
        .path
        .iter()
        .map(|&k| [plan.nodes[k].object[0], plan.nodes[k].object[1]])
        .collect();
    let headings: Vec<f64> = plan.path.iter().map(|&k| plan.nodes[k].object[2]).collect();
    let r = reference::build(
        &waypoints,
        &headings,
        &free.regions,
        plan.object_radius_m + s.planner.d_safe_m,
        s.planner.operating_speed_mps,
        s.planner.step_s,
    );
    r.length_m
}

fn bench(c: &mut Criterion) {
    let s = match Scenario::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/case1.yaml"
    )) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    eprintln!("case1 smoothed path length {:.3} m", offline(&s));
    let mut g = c.benchmark_group("offline");
    g.sample_size(10);
    g.bench_function("case1_regions_plan_reference", |b| {
        b.iter(|| offline(black_box(&s)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
