//! Maps as users have them: non-convex obstacles (split and hull) and ROS occupancy-grid
//! maps. Runs are checked on the real shapes against the original non-convex polygons
//! (distances computed here, edge by edge, independent of the convex pieces the planner
//! used), and the map's convex obstacles against the map's cells.

#[path = "common/office.rs"]
mod office;

use mmr_core::formation::FormationModel;
use mmr_core::geometry::decompose::inside_even_odd;
use mmr_core::geometry::Point2;
use mmr_core::occupancy::{Cell, OccupancyGrid};
use mmr_core::regions::{self, seeding};
use mmr_core::scenario::{NonConvex, ObstacleSource, Scenario};
use mmr_core::simulation::{simulate, Outcome, SimulationResult};
use mmr_core::{global_plan, reference};
use std::path::PathBuf;

/// The real-shape margin may dip this far below `d_safe` between two `Tc` instants (m), as
/// in tests/simulation_cases.rs.
const STATIC_TOLERANCE_M: f64 = 5e-3;

fn scenario_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
}

fn scenario(name: &str, mode: NonConvex) -> Scenario {
    let mut s = Scenario::from_file(scenario_path(name)).unwrap();
    s.world.non_convex = mode;
    s.validate().unwrap();
    s
}

fn run(s: &Scenario) -> SimulationResult {
    let free = regions::decompose(s).unwrap();
    let plan = global_plan::plan(s, &free).unwrap();
    let r = reference::for_plan(s, &free, &plan);
    simulate(s, &free, &plan, &r).unwrap()
}

fn seg_dist(p: [Point2; 2], q: [Point2; 2]) -> f64 {
    let point_seg = |x: Point2, a: Point2, b: Point2| {
        let e = [b[0] - a[0], b[1] - a[1]];
        let l2 = e[0] * e[0] + e[1] * e[1];
        let t = if l2 > 0.0 {
            (((x[0] - a[0]) * e[0] + (x[1] - a[1]) * e[1]) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (x[0] - a[0] - t * e[0]).hypot(x[1] - a[1] - t * e[1])
    };
    let o = |a: Point2, b: Point2, c: Point2| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let crosses = o(q[0], q[1], p[0]) * o(q[0], q[1], p[1]) < 0.0
        && o(p[0], p[1], q[0]) * o(p[0], p[1], q[1]) < 0.0;
    if crosses {
        return 0.0;
    }
    point_seg(p[0], q[0], q[1])
        .min(point_seg(p[1], q[0], q[1]))
        .min(point_seg(q[0], p[0], p[1]))
        .min(point_seg(q[1], p[0], p[1]))
}

/// Distance (m) between a shape (a closed polygon, or a segment given as two points) and
/// the polygon `rings` (an outer ring and holes, even-odd), zero where they overlap.
fn shape_distance(shape: &[Point2], rings: &[&[Point2]]) -> f64 {
    if shape.iter().any(|&v| inside_even_odd(rings, v))
        || rings
            .iter()
            .any(|r| shape.len() > 2 && inside_even_odd(&[shape], r[0]))
    {
        return 0.0;
    }
    let edges = |ring: &[Point2]| -> Vec<[Point2; 2]> {
        let n = ring.len();
        if n == 2 {
            return vec![[ring[0], ring[1]]];
        }
        (0..n).map(|k| [ring[k], ring[(k + 1) % n]]).collect()
    };
    let mut d = f64::INFINITY;
    for e in edges(shape) {
        for r in rings {
            for f in edges(r) {
                d = d.min(seg_dist(e, f));
            }
        }
    }
    d
}

/// The smallest distance of the real shapes (object, bases, arm segments) of every step
/// of `r` to the original polygons (each a list of rings).
fn min_distance_to(s: &Scenario, r: &SimulationResult, polygons: &[Vec<Vec<Point2>>]) -> f64 {
    let model = FormationModel::new(&s.team).unwrap();
    let mut best = f64::INFINITY;
    for step in &r.steps {
        let mut x = step.object.to_vec();
        for q in &step.robots {
            x.extend_from_slice(q);
        }
        let mut shapes = vec![model.object_polygon_world(&x).unwrap()];
        for i in 0..model.n_robots() {
            shapes.push(model.base_footprint_world(&x, i).unwrap());
            let seg = model.arm_segment_shape(&x, i).unwrap();
            shapes.push(vec![[seg.a.x, seg.a.y], [seg.b.x, seg.b.y]]);
        }
        for poly in polygons {
            let rings: Vec<&[Point2]> = poly.iter().map(|r| r.as_slice()).collect();
            for sh in &shapes {
                best = best.min(shape_distance(sh, &rings));
            }
        }
    }
    best
}

fn listed_polygons(s: &Scenario) -> Vec<Vec<Vec<Point2>>> {
    s.world.obstacles.iter().map(|o| vec![o.clone()]).collect()
}

fn check_run(file: &str, mode: NonConvex) {
    let s = scenario(file, mode);
    let set = s.static_obstacles().unwrap();
    let original: f64 = s
        .world
        .obstacles
        .iter()
        .map(|o| mmr_core::geometry::polygon::signed_area(o).abs())
        .sum();
    let used: f64 = set.pieces.iter().map(|p| p.area()).sum();
    match mode {
        NonConvex::Split => {
            assert!(set.pieces.len() > 1, "{file}: the polygon is split");
            assert!(
                (used - original).abs() < 1e-9,
                "{file}: union area {used} vs {original}"
            );
            assert_eq!(set.hull_added_area_m2, 0.0);
        }
        NonConvex::Hull => {
            assert_eq!(set.pieces.len(), 1);
            assert!(set.hull_added_area_m2 > 0.5, "{file}");
            assert!((used - original - set.hull_added_area_m2).abs() < 1e-9);
        }
    }
    let r = run(&s);
    assert_eq!(r.outcome, Outcome::ReachedGoal, "{file} {mode:?}");
    let last = r.steps.last().unwrap().object;
    let g = s.task.goal;
    assert!((last[0] - g[0]).hypot(last[1] - g[1]) <= s.task.goal_tolerance_m);
    let d = min_distance_to(&s, &r, &listed_polygons(&s));
    assert!(
        d >= s.planner.d_safe_m - STATIC_TOLERANCE_M,
        "{file} {mode:?}: {d} m from the non-convex obstacle"
    );
}

#[test]
fn l_shape_split_reaches_the_goal_clear_of_the_l() {
    check_run("l_shape.yaml", NonConvex::Split);
}

#[test]
fn l_shape_hull_reaches_the_goal_clear_of_the_l() {
    check_run("l_shape.yaml", NonConvex::Hull);
}

#[test]
fn u_shape_split_reaches_the_goal_clear_of_the_u() {
    check_run("u_shape.yaml", NonConvex::Split);
}

#[test]
fn u_shape_hull_reaches_the_goal_clear_of_the_u() {
    check_run("u_shape.yaml", NonConvex::Hull);
}

/// Segments shared by two pieces of one obstacle (the seams of a split).
fn seams(pieces: &[&mmr_core::geometry::ConvexPolygon]) -> Vec<[Point2; 2]> {
    let mut out = Vec::new();
    for (a, p) in pieces.iter().enumerate() {
        for q in &pieces[a + 1..] {
            let pv = p.vertices();
            for k in 0..pv.len() {
                let e = [pv[k], pv[(k + 1) % pv.len()]];
                let mid = [(e[0][0] + e[1][0]) / 2.0, (e[0][1] + e[1][1]) / 2.0];
                if q.contains(mid, 1e-9) {
                    out.push(e);
                }
            }
        }
    }
    out
}

#[test]
fn no_targeted_seed_in_a_seam() {
    for file in ["l_shape.yaml", "u_shape.yaml"] {
        let s = scenario(file, NonConvex::Split);
        let set = s.static_obstacles().unwrap();
        let pieces: Vec<_> = set.pieces.iter().collect();
        let seam = seams(&pieces);
        assert!(!seam.is_empty(), "{file}");
        let near_seam = |p: Point2| seam.iter().any(|e| seg_dist(*e, [p, p]) < 1e-6);
        let free = regions::decompose(&s).unwrap();
        for t in &free.targeted_seeds {
            assert_ne!(t.edge.obstacles[0], t.edge.obstacles[1]);
            assert!(!near_seam(t.point), "{file}: seed {:?} in a seam", t.point);
            assert!(!inside_even_odd(&[&s.world.obstacles[0]], t.point) || t.skipped.is_some());
        }
        // the test bites: the pieces taken as separate obstacles put a seed in a seam
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
        let ungrouped = seeding::targeted_seeds(&set.pieces, &mut rng);
        assert!(
            ungrouped.iter().any(|(p, _)| near_seam(*p)),
            "{file}: ungrouped pieces seed no seam"
        );
    }
}

#[test]
fn self_intersecting_obstacle_names_the_obstacle_and_edges() {
    let text = "world:\n  bounds: [0, 0, 8, 8]\n  obstacles:\n    - [[1, 1], [2, 1], [2, 2], [1, 2]]\n    - [[3, 3], [5, 5], [5, 3], [3, 5]]\ntask: {start: [0.5, 0.5, 0], goal: [7, 7, 0]}\n";
    let e = Scenario::from_yaml_str(text, "bowtie.yaml").unwrap_err();
    let m = e.to_string();
    assert!(m.contains("bowtie.yaml:5:"), "{m}");
    assert!(m.contains("world.obstacles[1]"), "{m}");
    assert!(m.contains("edge 0") && m.contains("edge 2"), "{m}");
}

/// A fresh directory per call: tests run in parallel, and two that wrote the same map
/// into one directory could read each other's half-written file.
fn temp_dir(name: &str) -> PathBuf {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("mmr-maps-{}-{name}-{call}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn office() -> (PathBuf, Scenario) {
    let dir = temp_dir("office");
    office::write_office_map(&dir.join("maps"));
    let path = dir.join("office_scenario.yaml");
    std::fs::write(&path, office::office_scenario_text("maps/office.yaml")).unwrap();
    let s = Scenario::from_file(&path).unwrap();
    (dir, s)
}

#[test]
fn office_map_covers_every_occupied_cell_and_no_far_free_cell() {
    let (dir, s) = office();
    let grid = OccupancyGrid::from_yaml_file(&dir.join("maps/office.yaml")).unwrap();
    assert_eq!((grid.width, grid.height), (400, 400));
    let set = s.static_obstacles().unwrap();
    let pieces: Vec<_> = set
        .pieces
        .iter()
        .zip(&set.sources)
        .filter(|(_, src)| matches!(src, ObstacleSource::Map { .. }))
        .map(|(p, _)| p)
        .collect();
    assert!(pieces.len() > 60, "{} pieces", pieces.len());
    let res = grid.resolution_m;
    let tol = s.world.map_tolerance_cells * res;
    let n = grid.width;
    let blocked = |c: usize, r: usize| grid.cell(c, r) != Cell::Free;
    let covered = |p: Point2| pieces.iter().any(|q| q.contains(p, 1e-9));
    let (mut occupied, mut unknown, mut grown) = (0, 0, 0);
    for r in 0..n {
        for c in 0..n {
            let (x0, y0) = (c as f64 * res, (n - 1 - r) as f64 * res);
            let centre = [x0 + 0.5 * res, y0 + 0.5 * res];
            if blocked(c, r) {
                if grid.cell(c, r) == Cell::Unknown {
                    unknown += 1;
                } else {
                    occupied += 1;
                }
                let e = 1e-6 * res;
                for p in [
                    centre,
                    [x0 + e, y0 + e],
                    [x0 + res - e, y0 + e],
                    [x0 + e, y0 + res - e],
                    [x0 + res - e, y0 + res - e],
                ] {
                    assert!(
                        covered(p),
                        "blocked cell (column {c}, row {r}) not covered at {p:?}"
                    );
                }
            } else if covered(centre) {
                grown += 1;
                // the distance from the free cell's centre to the nearest blocked cell
                let mut d = f64::INFINITY;
                for rr in r.saturating_sub(4)..(r + 5).min(n) {
                    for cc in c.saturating_sub(4)..(c + 5).min(n) {
                        if blocked(cc, rr) {
                            let (bx, by) = (cc as f64 * res, (n - 1 - rr) as f64 * res);
                            let dx = (bx - centre[0]).max(centre[0] - bx - res).max(0.0);
                            let dy = (by - centre[1]).max(centre[1] - by - res).max(0.0);
                            d = d.min(dx.hypot(dy));
                        }
                    }
                }
                assert!(
                    d <= tol + 1e-9,
                    "free cell (column {c}, row {r}) covered {d} m from any occupied cell"
                );
            }
        }
    }
    assert!(occupied > 5000 && unknown > 1000, "{occupied} {unknown}");
    // the simplification did move outlines out somewhere (the column's slanted faces)
    assert!(grown > 0);
    // with unknown cells free the unknown block is no obstacle
    let mut free_unknown = s.clone();
    free_unknown.world.map_unknown = mmr_core::scenario::UnknownCells::Free;
    free_unknown.set_grid(&grid, "maps/office.yaml").unwrap();
    let b = office::UNKNOWN_BLOCK;
    let inside = [(b[0] + b[2]) / 2.0, (b[1] + b[3]) / 2.0];
    assert!(covered(inside));
    assert!(!free_unknown
        .obstacle_polygons()
        .unwrap()
        .iter()
        .any(|p| p.contains(inside, 0.0)));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn office_map_plans_and_runs_to_the_goal() {
    let (dir, s) = office();
    let r = run(&s);
    assert_eq!(r.outcome, Outcome::ReachedGoal);
    // the margins on the map's outlines (the shapes the map is), computed here
    let outline = s.world.map_outline.as_ref().unwrap();
    let polygons: Vec<Vec<Vec<Point2>>> = outline
        .components
        .iter()
        .map(|c| {
            std::iter::once(c.outer.clone())
                .chain(c.holes.iter().cloned())
                .collect()
        })
        .collect();
    let d = min_distance_to(&s, &r, &polygons);
    assert!(d >= s.planner.d_safe_m - STATIC_TOLERANCE_M, "{d} m");
    // and on the office's own polygons that the map was rasterized from, within a cell
    let original: Vec<Vec<Vec<Point2>>> = office::office_polygons()
        .into_iter()
        .map(|p| vec![p])
        .collect();
    let d = min_distance_to(&s, &r, &original);
    assert!(d >= s.planner.d_safe_m - STATIC_TOLERANCE_M, "{d} m");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn map_errors_name_the_file_and_the_field() {
    let dir = temp_dir("errors");
    std::fs::write(
        dir.join("bad.yaml"),
        "image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("s.yaml"),
        "world:\n  bounds: [0, 0, 5, 5]\n  occupancy_map: bad.yaml\ntask: {start: [1, 1, 0], goal: [4, 4, 0]}\n",
    )
    .unwrap();
    let m = Scenario::from_file(dir.join("s.yaml"))
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("world.occupancy_map") && m.contains("missing.pgm"),
        "{m}"
    );
    assert!(m.contains(":3:"), "{m}");
    std::fs::write(
        dir.join("bad.yaml"),
        "image: x.pgm\nresolution: -1\norigin: [0, 0, 0]\n",
    )
    .unwrap();
    let m = Scenario::from_file(dir.join("s.yaml"))
        .unwrap_err()
        .to_string();
    assert!(m.contains("bad.yaml") && m.contains("resolution"), "{m}");
    // a start inside an occupied cell names the map
    std::fs::write(dir.join("m.pgm"), {
        let mut v = b"P5\n10 10\n255\n".to_vec();
        v.extend(std::iter::repeat_n(0u8, 100));
        v
    })
    .unwrap();
    std::fs::write(
        dir.join("bad.yaml"),
        "image: m.pgm\nresolution: 0.1\norigin: [0.5, 0.5, 0]\n",
    )
    .unwrap();
    let m = Scenario::from_file(dir.join("s.yaml"))
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("task.start") && m.contains("occupancy map bad.yaml"),
        "{m}"
    );
    // [1, 1] is 0.5 m from the origin [0.5, 0.5]: column 5, row 4 from the top of 10
    assert!(m.contains("cell (column 5, row 4 from the top)"), "{m}");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn png_maps_read_like_pgm_maps_and_negate_flips() {
    let dir = temp_dir("png");
    let px = office::office_pixels();
    let n = office::SIDE_CELLS as u32;
    image::GrayImage::from_raw(n, n, px.clone())
        .unwrap()
        .save(dir.join("office.png"))
        .unwrap();
    let flipped: Vec<u8> = px.iter().map(|v| 255 - v).collect();
    image::GrayImage::from_raw(n, n, flipped)
        .unwrap()
        .save(dir.join("negated.png"))
        .unwrap();
    office::write_office_map(&dir);
    std::fs::write(
        dir.join("png.yaml"),
        "image: office.png\nresolution: 0.05\norigin: [0, 0, 0]\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("neg.yaml"),
        "image: negated.png\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 1\n",
    )
    .unwrap();
    let pgm = OccupancyGrid::from_yaml_file(&dir.join("office.yaml")).unwrap();
    let png = OccupancyGrid::from_yaml_file(&dir.join("png.yaml")).unwrap();
    let neg = OccupancyGrid::from_yaml_file(&dir.join("neg.yaml")).unwrap();
    assert_eq!(pgm.cells, png.cells);
    assert_eq!(pgm.cells, neg.cells);
    // row 0 of the image is the top of the map: the top wall's cells
    assert_eq!(pgm.cell(200, 0), Cell::Occupied);
    assert_eq!(pgm.cell(200, 10), Cell::Free);
    std::fs::remove_dir_all(dir).ok();
}
