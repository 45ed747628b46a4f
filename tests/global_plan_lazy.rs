//! The lazy global planner against the exhaustive graph, its edge checks against dense
//! sampling, and the warehouse halls: the lazy A* finds a path exactly as short as
//! Dijkstra on the graph with every intersection optimised and every edge checked; every
//! path edge's grasp-consistent interpolation keeps every circle inside its region with
//! `d_safe`; a hall where a path certainly exists (free wall strips wider than the
//! formation's disc) gets one, with the start's and goal's regions joined.

use mmr_core::formation::FormationModel;
use mmr_core::global_plan::{plan, plan_with_mode, GlobalPlan, SearchMode, CLEARANCE_TOLERANCE_M};
use mmr_core::regions::{decompose, FreeRegions};
use mmr_core::scenario::Scenario;
use mmr_core::worlds::{generate, warehouse, WorldClass};

/// Every path edge, interpolated as the planner does (object pose and arm joints linear),
/// at 2000 points: every circle inside the edge's region with `d_safe`.
fn assert_path_edges_inside(s: &Scenario, free: &FreeRegions, p: &GlobalPlan, what: &str) {
    let model = FormationModel::new(&s.team).unwrap();
    let l = model.layout();
    let n = model.n_robots();
    let d = s.planner.d_safe_m;
    for (e, &k) in p.path_regions.iter().enumerate() {
        let a = p.nodes[p.path[e]].configuration();
        let b = p.nodes[p.path[e + 1]].configuration();
        let region = &free.regions[k];
        for j in 0..=2000 {
            let t = j as f64 / 2000.0;
            let lerp = |c: usize| a[c] + t * (b[c] - a[c]);
            let arms: Vec<[f64; 3]> = (0..n)
                .map(|i| [lerp(l.q1(i)), lerp(l.q2(i)), lerp(l.q3(i))])
                .collect();
            let x = model
                .formation_from_object_pose([lerp(l.px()), lerp(l.py()), lerp(l.psi())], &arms)
                .unwrap();
            let c = region.clearance([x[l.px()], x[l.py()]]);
            assert!(
                c >= model.r_obj() + d - 2.0 * CLEARANCE_TOLERANCE_M,
                "{what}: edge {e} at t = {t}: object clearance {c} in region {k}"
            );
            for i in 0..n {
                let c = region.clearance([x[l.x(i)], x[l.y(i)]]);
                assert!(
                    c >= model.r_base() + d - 2.0 * CLEARANCE_TOLERANCE_M,
                    "{what}: edge {e} at t = {t}: base {i} clearance {c} in region {k}"
                );
            }
        }
    }
}

fn lazy_matches_exhaustive(s: &Scenario, what: &str) -> bool {
    let free = decompose(s).unwrap();
    let lazy = plan(s, &free);
    let full = plan_with_mode(s, &free, SearchMode::Exhaustive);
    match (lazy, full) {
        (Ok(lazy), Ok(full)) => {
            assert!(
                (lazy.path_length_m - full.path_length_m).abs()
                    <= 1e-9 * (1.0 + full.path_length_m),
                "{what}: lazy path {} m, exhaustive {} m",
                lazy.path_length_m,
                full.path_length_m
            );
            assert!(
                lazy.evaluated_intersections <= full.evaluated_intersections,
                "{what}"
            );
            assert_path_edges_inside(s, &free, &lazy, what);
            true
        }
        (Err(_), Err(_)) => false,
        (l, f) => panic!(
            "{what}: lazy {:?}, exhaustive {:?}",
            l.map(|p| p.path_length_m),
            f.map(|p| p.path_length_m)
        ),
    }
}

#[test]
fn lazy_search_gives_the_exhaustive_path_length_on_generated_worlds() {
    let class = WorldClass::default();
    let mut planned = 0;
    for seed in 6000..6012 {
        let world = generate(seed, &class).unwrap();
        if lazy_matches_exhaustive(&world.scenario, &format!("seed {seed}")) {
            planned += 1;
        }
    }
    assert!(planned >= 6, "only {planned} of 12 worlds planned");
}

#[test]
fn lazy_search_gives_the_exhaustive_path_length_on_case1_and_a_shuffled_hall() {
    let case1 = Scenario::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/case1.yaml"
    ))
    .unwrap();
    assert!(lazy_matches_exhaustive(&case1, "case 1"));
    assert!(lazy_matches_exhaustive(
        &warehouse(20.0, Some(3)).unwrap(),
        "shuffled 20 m hall"
    ));
}

#[test]
fn warehouse_halls_where_a_path_certainly_exists_get_one() {
    // (the 100 m hall of shuffle 7 has its goal in a corner region too small for any other
    // formation: only the corridor pass joins it)
    for (side, shuffle) in [
        (12.0, None),
        (30.0, None),
        (30.0, Some(11)),
        (100.0, Some(7)),
    ] {
        let s = warehouse(side, shuffle).unwrap();
        let free = decompose(&s).unwrap();
        assert!(
            free.start_goal_joined,
            "{side} m hall {shuffle:?}: start and goal regions not joined"
        );
        let p = plan(&s, &free).unwrap_or_else(|e| panic!("{side} m hall {shuffle:?}: {e}"));
        // never shorter than the straight line, never longer than the way along the walls
        let (a, b) = (s.task.start, s.task.goal);
        let straight = (a[0] - b[0]).hypot(a[1] - b[1]);
        assert!(
            p.path_length_m >= straight - 1e-9,
            "{side} m: {} m",
            p.path_length_m
        );
        assert!(
            p.path_length_m <= (b[0] - a[0]).abs() + (b[1] - a[1]).abs() + 1e-6,
            "{side} m: {} m",
            p.path_length_m
        );
        assert_path_edges_inside(&s, &free, &p, &format!("{side} m hall {shuffle:?}"));
    }
}

#[test]
fn warehouse_layout_keeps_the_aisles_and_wall_strips_free() {
    use mmr_core::worlds::{AISLE_M, SHELF_DEPTH_M, SHELF_LENGTH_M, WALL_STRIP_M};
    for (side, shuffle, shelves) in [
        (12.0, None, Some(3)),
        (60.0, None, Some(153)),
        (100.0, None, Some(420)),
        (60.0, Some(5), None),
    ] {
        let s = warehouse(side, shuffle).unwrap();
        if let Some(n) = shelves {
            assert_eq!(s.world.obstacles.len(), n, "{side} m");
        }
        for o in &s.world.obstacles {
            let (x0, x1) = (
                o.iter().map(|v| v[0]).fold(f64::INFINITY, f64::min),
                o.iter().map(|v| v[0]).fold(f64::NEG_INFINITY, f64::max),
            );
            let (y0, y1) = (
                o.iter().map(|v| v[1]).fold(f64::INFINITY, f64::min),
                o.iter().map(|v| v[1]).fold(f64::NEG_INFINITY, f64::max),
            );
            assert!(
                x0 >= WALL_STRIP_M - 1e-9
                    && y0 >= WALL_STRIP_M - 1e-9
                    && x1 <= side - WALL_STRIP_M + 1e-9
                    && y1 <= side - WALL_STRIP_M + 1e-9,
                "{side} m: shelf {o:?} in a wall strip"
            );
            assert!(
                x1 - x0 <= SHELF_LENGTH_M + 1e-9 && (y1 - y0 - SHELF_DEPTH_M).abs() < 1e-9,
                "{o:?}"
            );
            // no other shelf closer than an aisle
            for p in &s.world.obstacles {
                if std::ptr::eq(o, p) {
                    continue;
                }
                let (px0, px1) = (
                    p.iter().map(|v| v[0]).fold(f64::INFINITY, f64::min),
                    p.iter().map(|v| v[0]).fold(f64::NEG_INFINITY, f64::max),
                );
                let (py0, py1) = (
                    p.iter().map(|v| v[1]).fold(f64::INFINITY, f64::min),
                    p.iter().map(|v| v[1]).fold(f64::NEG_INFINITY, f64::max),
                );
                let gap = (px0 - x1).max(x0 - px1).max(py0 - y1).max(y0 - py1);
                assert!(
                    gap >= AISLE_M - 1e-6,
                    "{side} m: shelves {o:?} and {p:?} {gap} m apart"
                );
            }
        }
    }
    assert!(warehouse(3.0, None).is_err());
    assert!(warehouse(f64::NAN, None).is_err());
}
