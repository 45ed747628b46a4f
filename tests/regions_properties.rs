//! Property tests of the free-space decomposition on random maps of convex obstacles,
//! checked with parry independently of how the regions were built.

use mmr_core::geometry::{ConvexPolygon, Point2};
use mmr_core::regions::{decompose, FreeRegion, SeedKind};
use mmr_core::scenario::{Scenario, Task, World};
use parry2d_f64::math::Isometry;
use parry2d_f64::query;
use proptest::prelude::*;

/// A convex obstacle: the hull of a few points around a centre.
fn obstacle() -> impl Strategy<Value = Vec<Point2>> {
    (
        0.5..9.5f64,
        0.5..9.5f64,
        0.15..1.2f64,
        0.15..1.2f64,
        0.0..std::f64::consts::PI,
        3usize..7,
    )
        .prop_map(|(cx, cy, rx, ry, rot, n)| {
            (0..n)
                .map(|k| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                    let (x, y) = (rx * a.cos(), ry * a.sin());
                    let (s, c) = rot.sin_cos();
                    [
                        (cx + c * x - s * y).clamp(0.0, 10.0),
                        (cy + s * x + c * y).clamp(0.0, 10.0),
                    ]
                })
                .collect()
        })
}

fn free_point(obstacles: &[ConvexPolygon], from: Point2, step: Point2) -> Option<Point2> {
    (0..200)
        .map(|k| [from[0] + step[0] * k as f64, from[1] + step[1] * k as f64])
        .find(|&p| {
            p[0] > 0.0
                && p[0] < 10.0
                && p[1] > 0.0
                && p[1] < 10.0
                && obstacles.iter().all(|o| o.distance_to_point(p) > 1e-6)
        })
}

fn scenario_for(obstacles: Vec<Vec<Point2>>, seed: u64) -> Option<Scenario> {
    let polys: Vec<ConvexPolygon> = obstacles
        .iter()
        .filter_map(|o| ConvexPolygon::new(o).ok())
        .collect();
    if polys.len() != obstacles.len() {
        return None;
    }
    let s = free_point(&polys, [0.05, 0.05], [0.049, 0.031])?;
    let g = free_point(&polys, [9.95, 9.95], [-0.049, -0.031])?;
    let text = format!("world: {{bounds: [0, 0, 10, 10]}}\ntask: {{start: [{}, {}, 0], goal: [{}, {}, 0]}}\nrandom_seed: {seed}\n", s[0], s[1], g[0], g[1]);
    let mut scenario = Scenario::from_yaml_str(&text, "<test>").ok()?;
    scenario.world = World::new([0.0, 0.0, 10.0, 10.0], obstacles);
    scenario.task = Task {
        start: [s[0], s[1], 0.0],
        goal: [g[0], g[1], 0.0],
        goal_tolerance_m: 0.1,
    };
    scenario.regions.max_random_seeds = 12;
    scenario.validate().ok()?;
    Some(scenario)
}

fn check_region(r: &FreeRegion, obstacles: &[ConvexPolygon]) -> Result<(), TestCaseError> {
    // Convex and bounded: a valid convex polygon inside the world bounds.
    let poly = ConvexPolygon::new(&r.vertices)
        .map_err(|e| TestCaseError::fail(format!("region not convex: {e}")))?;
    for v in poly.vertices() {
        prop_assert!(
            v[0] >= -1e-9 && v[0] <= 10.0 + 1e-9 && v[1] >= -1e-9 && v[1] <= 10.0 + 1e-9,
            "vertex {v:?} outside bounds"
        );
    }
    prop_assert!((poly.area() - r.area_m2).abs() < 1e-9 * (1.0 + r.area_m2));
    // Contains its seed.
    prop_assert!(
        r.contains(r.seed, 1e-9),
        "seed {:?} outside its region",
        r.seed
    );
    prop_assert!(poly.contains(r.seed, 1e-9));
    // The ellipse lies inside: its support value on every face is within the offset.
    for h in r.half_planes() {
        prop_assert!(
            r.ellipse.support(h.normal) <= h.offset + 1e-6,
            "ellipse crosses a face by {}",
            r.ellipse.support(h.normal) - h.offset
        );
    }
    // Its interior meets no obstacle (parry's contact: penetration below 1e-7 m).
    let shape = poly
        .to_parry()
        .ok_or_else(|| TestCaseError::fail("parry rejected region"))?;
    let id = Isometry::identity();
    for (i, o) in obstacles.iter().enumerate() {
        let os = o
            .to_parry()
            .ok_or_else(|| TestCaseError::fail("parry rejected obstacle"))?;
        if let Ok(Some(c)) = query::contact(&id, &shape, &id, &os, 0.0) {
            prop_assert!(
                c.dist > -1e-7,
                "region overlaps obstacle {i} by {} m",
                -c.dist
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    #[test]
    fn regions_are_convex_bounded_seeded_and_obstacle_free(obstacles in prop::collection::vec(obstacle(), 1..9), seed in 0u64..1000) {
        let Some(scenario) = scenario_for(obstacles, seed) else { return Ok(()); };
        let polys = scenario.obstacle_polygons().map_err(|e| TestCaseError::fail(e.to_string()))?;
        let free = decompose(&scenario).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(!free.regions.is_empty());
        for (k, r) in free.regions.iter().enumerate() {
            check_region(r, &polys).map_err(|e| {
                TestCaseError::fail(format!("region {k}: {e}\nscenario:\n{}", scenario.to_yaml().unwrap_or_default()))
            })?;
        }
        // Every used targeted seed belongs to its own region, skipped ones say why.
        for s in &free.targeted_seeds {
            match s.region {
                Some(k) => prop_assert!(free.regions[k].contains(s.point, 1e-9)),
                None => prop_assert!(s.skipped.is_some()),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, .. ProptestConfig::default() })]

    /// `regions.max_extent_m`: every region grown from a seed lies in its window (the seed's
    /// box grown by half the extent, here smaller than the 10 m map) and keeps every other
    /// property of a region; with an extent of twice the map the regions are those of an
    /// unbounded one.
    #[test]
    fn regions_stay_in_their_windows_and_a_window_past_the_map_changes_nothing(
        obstacles in prop::collection::vec(obstacle(), 1..9),
        seed in 0u64..1000,
        extent in 2.0..9.0f64,
    ) {
        let Some(mut scenario) = scenario_for(obstacles, seed) else { return Ok(()); };
        let polys = scenario.obstacle_polygons().map_err(|e| TestCaseError::fail(e.to_string()))?;
        scenario.regions.max_extent_m = 20.0;
        let unbounded = {
            let mut s = scenario.clone();
            s.regions.max_extent_m = 1000.0;
            decompose(&s).map_err(|e| TestCaseError::fail(e.to_string()))?
        };
        let twice = decompose(&scenario).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(&twice.regions, &unbounded.regions);
        scenario.regions.max_extent_m = extent;
        let free = decompose(&scenario).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let half = 0.5 * extent;
        for (k, r) in free.regions.iter().enumerate() {
            check_region(r, &polys).map_err(|e| TestCaseError::fail(format!("region {k}: {e}")))?;
            // the seed's box: the targeted seed's connecting edge, else the seed point
            let edge = free.targeted_seeds.iter().find(|s| s.region == Some(k)).map(|s| s.edge.points);
            let [a, b] = match (r.kind, edge) {
                (SeedKind::Corridor, _) => continue,
                (_, Some(points)) => points,
                (_, None) => [r.seed, r.seed],
            };
            for v in &r.vertices {
                prop_assert!(
                    v[0] >= a[0].min(b[0]) - half - 1e-9 && v[0] <= a[0].max(b[0]) + half + 1e-9
                        && v[1] >= a[1].min(b[1]) - half - 1e-9 && v[1] <= a[1].max(b[1]) + half + 1e-9,
                    "region {k} ({:?}) has vertex {v:?} outside its window about {a:?}..{b:?} (extent {extent} m)",
                    r.kind
                );
            }
        }
    }
}
