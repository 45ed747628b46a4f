//! The case-1 map: each doorway is covered by a targeted region containing the whole door
//! segment, and the decomposition reaches its coverage target.

use mmr_core::regions::{decompose, SeedKind};
use mmr_core::scenario::Scenario;

fn case1() -> Scenario {
    Scenario::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/case1.yaml"
    ))
    .unwrap()
}

#[test]
fn both_doorways_are_covered_by_targeted_regions() {
    let scenario = case1();
    let free = decompose(&scenario).unwrap();
    // Door segments across the middle of the wall thickness: 1.5 m and 1.85 m.
    let doors = [([2.25, 3.0], [3.75, 3.0]), ([5.0, 5.0], [5.0, 6.85])];
    for (a, b) in doors {
        let covering: Vec<usize> = (0..free.regions.len())
            .filter(|&k| {
                let r = &free.regions[k];
                r.kind == SeedKind::Targeted
                    && (0..=20).all(|i| {
                        let t = i as f64 / 20.0;
                        r.contains(
                            [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])],
                            2.0 * mmr_core::regions::TARGETED_SEGMENT_INSET_M,
                        )
                    })
            })
            .collect();
        assert!(
            !covering.is_empty(),
            "no targeted region contains the door {a:?}-{b:?}"
        );
    }
    assert!(free.coverage >= scenario.regions.coverage_target);
    // The seeds of Algorithm 1 are sorted by edge length and the door gaps are among them.
    let lengths: Vec<f64> = free
        .targeted_seeds
        .iter()
        .map(|s| s.edge.length_m)
        .collect();
    assert!(lengths.windows(2).all(|w| w[0] <= w[1]));
    assert!(
        lengths.iter().any(|l| (l - 1.5).abs() < 1e-9)
            && lengths.iter().any(|l| (l - 1.85).abs() < 1e-9)
    );
}

#[test]
fn same_seed_same_regions() {
    let scenario = case1();
    let a = decompose(&scenario).unwrap();
    let b = decompose(&scenario).unwrap();
    assert_eq!(a.regions, b.regions);
}
