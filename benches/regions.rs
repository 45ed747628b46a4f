//! Free-space decomposition: one IRIS inflation (the case-1 door seed) and the whole case-1
//! decomposition. Run: `cargo bench -p mmr-core --bench regions`.

use criterion::{criterion_group, criterion_main, Criterion};
use mmr_core::geometry::Point2;
use mmr_core::regions::{decompose, iris};
use mmr_core::scenario::Scenario;
use std::hint::black_box;

fn case1() -> Scenario {
    match Scenario::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/case1.yaml"
    )) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn bench(c: &mut Criterion) {
    let scenario = case1();
    let obstacles = scenario.obstacle_polygons().unwrap_or_default();
    let vertices: Vec<&[Point2]> = obstacles.iter().map(|o| o.vertices()).collect();
    let mut ws = iris::IrisWorkspace::default();
    let free = decompose(&scenario).unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "case1: {} regions, coverage {:.3}",
        free.regions.len(),
        free.coverage
    );
    c.bench_function("iris_region_case1_door", |b| {
        b.iter(|| {
            iris::inflate(
                black_box([[3.0, 3.0], [3.0, 3.0]]),
                &vertices,
                scenario.world.bounds,
                &scenario.regions.iris,
                &mut ws,
            )
        })
    });
    let per_region: Vec<Point2> = free.regions.iter().map(|r| r.seed).collect();
    // The median over the regions of each region's median inflation time (criterion below
    // times the door region alone and all seeds together).
    let mut medians: Vec<f64> = per_region
        .iter()
        .map(|s| {
            let mut t: Vec<f64> = (0..41)
                .map(|_| {
                    let start = std::time::Instant::now();
                    let _ = black_box(iris::inflate(
                        [*s, *s],
                        &vertices,
                        scenario.world.bounds,
                        &scenario.regions.iris,
                        &mut ws,
                    ));
                    start.elapsed().as_secs_f64()
                })
                .collect();
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        })
        .collect();
    medians.sort_by(f64::total_cmp);
    eprintln!(
        "per-region median inflation time over the {} case-1 seeds: median {:.3} ms, max {:.3} ms",
        medians.len(),
        1e3 * medians[medians.len() / 2],
        1e3 * medians[medians.len() - 1]
    );
    c.bench_function("iris_all_case1_seeds_per_call", |b| {
        b.iter(|| {
            for s in &per_region {
                let _ = black_box(iris::inflate(
                    [*s, *s],
                    &vertices,
                    scenario.world.bounds,
                    &scenario.regions.iris,
                    &mut ws,
                ));
            }
        })
    });
    c.bench_function("decompose_case1", |b| {
        b.iter(|| decompose(black_box(&scenario)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
