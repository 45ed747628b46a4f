//! Loading and decomposing a ROS occupancy map: the office floor of the tests (20 m x 20 m
//! at 5 cm, 400 x 400 cells, with noise specks and an unknown block) read from its YAML and
//! PGM, outlined, simplified and split into convex obstacles, as `Scenario::from_file`
//! and `Scenario::static_obstacles` do it. Target: <= 100 ms.
//! Run: `cargo bench -p mmr-core --bench occupancy`.

#[path = "../tests/common/office.rs"]
mod office;

use criterion::{criterion_group, criterion_main, Criterion};
use mmr_core::scenario::Scenario;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("mmr-occupancy-bench-{}", std::process::id()));
    office::write_office_map(&dir);
    let path = dir.join("office_scenario.yaml");
    std::fs::write(&path, office::office_scenario_text("office.yaml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let load = || -> usize {
        let s = Scenario::from_file(black_box(&path)).unwrap_or_else(|e| panic!("{e}"));
        s.static_obstacles()
            .unwrap_or_else(|e| panic!("{e}"))
            .pieces
            .len()
    };
    eprintln!("office map: {} convex obstacles", load());
    c.bench_function("occupancy_office_load_and_decompose", |b| b.iter(load));
    std::fs::remove_dir_all(dir).ok();
}

criterion_group!(benches, bench);
criterion_main!(benches);
