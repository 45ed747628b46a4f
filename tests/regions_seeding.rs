//! Algorithms 1 and 2 on hand-made maps whose closest pairs and edge order are known.

use mmr_core::geometry::ConvexPolygon;
use mmr_core::regions::seeding::{closest_pairs, connect_static_obstacles, targeted_seeds};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> ConvexPolygon {
    ConvexPolygon::new(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]]).unwrap()
}

/// Three boxes on a line: gaps 0.5 (0-1) and 1.0 (1-2); 0-2 is 2.5 apart.
fn three_boxes() -> Vec<ConvexPolygon> {
    vec![
        rect(0.0, 0.0, 1.0, 1.0),
        rect(1.5, 0.0, 2.5, 1.0),
        rect(3.5, 0.0, 4.5, 1.0),
    ]
}

#[test]
fn closest_pairs_are_exact_and_centred_on_parallel_faces() {
    let edges = closest_pairs(&three_boxes());
    let lengths: Vec<f64> = edges.iter().map(|e| e.length_m).collect();
    assert_eq!(
        edges.iter().map(|e| e.obstacles).collect::<Vec<_>>(),
        vec![[0, 1], [0, 2], [1, 2]]
    );
    for (l, want) in lengths.iter().zip([0.5, 2.5, 1.0]) {
        assert!((l - want).abs() < 1e-9, "length {l} != {want}");
    }
    // Parallel faces: the pair sits in the middle of the faces (y = 0.5).
    for e in &edges {
        assert!(
            (e.points[0][1] - 0.5).abs() < 1e-9 && (e.points[1][1] - 0.5).abs() < 1e-9,
            "{e:?}"
        );
    }
    assert!((edges[0].midpoint()[0] - 1.25).abs() < 1e-9);
}

#[test]
fn algorithm_2_grows_from_the_shortest_edge() {
    let obstacles = three_boxes();
    let edges = closest_pairs(&obstacles);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    // Start: (0,1). Round 1: obstacle 0 takes (0,2), obstacle 1 takes (1,2). Then 2 has no
    // edge left and every obstacle is connected.
    let ec = connect_static_obstacles(3, &edges, &mut rng);
    let pairs: Vec<[usize; 2]> = ec.iter().map(|e| e.obstacles).collect();
    assert_eq!(pairs, vec![[0, 1], [0, 2], [1, 2]]);
    let seeds = targeted_seeds(&obstacles, &mut rng);
    let order: Vec<f64> = seeds.iter().map(|(_, e)| e.length_m).collect();
    assert!(
        order.windows(2).all(|w| w[0] <= w[1]),
        "seeds not sorted by edge length: {order:?}"
    );
    assert!((seeds[0].0[0] - 1.25).abs() < 1e-9 && (seeds[1].0[0] - 3.0).abs() < 1e-9);
}

/// Two tight pairs far apart plus a loner: after the first round the new obstacles are all
/// connected, so Algorithm 2 must draw an unconnected obstacle at random; whatever it draws,
/// every obstacle ends up with an edge and the same seed gives the same result.
#[test]
fn algorithm_2_draws_unconnected_obstacles_reproducibly() {
    let obstacles = vec![
        rect(0.0, 0.0, 1.0, 1.0),
        rect(1.1, 0.0, 2.1, 1.0),
        rect(0.0, 1.2, 2.1, 2.0),
        rect(8.0, 8.0, 9.0, 9.0),
        rect(9.3, 8.0, 10.0, 9.0),
    ];
    let edges = closest_pairs(&obstacles);
    // Shortest is (0,1) = 0.1; 0 -> (0,2) 0.2, 1 -> (1,2) 0.2: only 2 is new; 2's shortest
    // remaining edge leads back to nothing new (all its short edges are used), so 3 or 4 is
    // drawn at random.
    let a = connect_static_obstacles(5, &edges, &mut ChaCha8Rng::seed_from_u64(11));
    let b = connect_static_obstacles(5, &edges, &mut ChaCha8Rng::seed_from_u64(11));
    assert_eq!(a, b);
    for o in 0..5 {
        assert!(
            a.iter().any(|e| e.obstacles.contains(&o)),
            "obstacle {o} not connected: {a:?}"
        );
    }
    assert_eq!(a[0].obstacles, [0, 1]);
    assert!(
        a.iter().any(|e| e.obstacles == [3, 4]),
        "the far pair's 0.3 m gap must be an edge: {a:?}"
    );
}

/// The targeted seeds come from a search that computes each obstacle's edges only out to
/// the radius Algorithm 2 reaches into them (a spatial index of the obstacles' boxes, the
/// radius doubling). They must be exactly the seeds of the paper's all-pairs statement:
/// `closest_group_pairs` over every pair, `connect_static_obstacles` over that list,
/// sorted. Random maps with scattered boxes and rotated polygons, obstacles made of two
/// pieces, overlapping obstacles, and a regular grid (many edges of equal length, where
/// the ties decide), each with the same random stream for both.
#[test]
fn the_seeds_searched_near_each_obstacle_are_those_of_all_pairs() {
    use mmr_core::regions::seeding::{closest_group_pairs, targeted_group_seeds};
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut maps: Vec<(Vec<ConvexPolygon>, Vec<usize>, usize)> = Vec::new();
    for case in 0..40 {
        let n = rng.random_range(2..60);
        let side = rng.random_range(5.0..80.0);
        let mut pieces = Vec::new();
        let mut groups = Vec::new();
        let mut group = 0;
        while group < n {
            let (x, y) = (rng.random_range(0.0..side), rng.random_range(0.0..side));
            let (w, h) = (rng.random_range(0.05..4.0), rng.random_range(0.05..4.0));
            let angle: f64 = rng.random_range(0.0..std::f64::consts::PI);
            let (s, c) = angle.sin_cos();
            let corner = |u: f64, v: f64| [x + c * u - s * v, y + s * u + c * v];
            pieces.push(
                ConvexPolygon::new(&[
                    corner(0.0, 0.0),
                    corner(w, 0.0),
                    corner(w, h),
                    corner(0.0, h),
                ])
                .unwrap(),
            );
            groups.push(group);
            // some obstacles of two pieces (an L), from case 10 on
            if case >= 10 && rng.random_range(0.0..1.0) < 0.3 {
                pieces.push(rect(x, y - 1.0, x + 0.3, y));
                groups.push(group);
            }
            group += 1;
        }
        maps.push((pieces, groups, n));
    }
    // a shelf grid: rows and columns of equal gaps
    let mut grid = Vec::new();
    for i in 0..12 {
        for j in 0..8 {
            let (x, y) = (6.4 * i as f64, 3.4 * j as f64);
            grid.push(rect(x, y, x + 4.0, y + 1.0));
        }
    }
    let n = grid.len();
    maps.push((grid, (0..n).collect(), n));
    for (k, (pieces, groups, count)) in maps.iter().enumerate() {
        let mut all_rng = ChaCha8Rng::seed_from_u64(k as u64);
        let edges = closest_group_pairs(pieces, groups, *count);
        let mut want = connect_static_obstacles(*count, &edges, &mut all_rng);
        want.sort_by(|a, b| a.length_m.total_cmp(&b.length_m));
        let mut near_rng = ChaCha8Rng::seed_from_u64(k as u64);
        let got = targeted_group_seeds(pieces, groups, *count, &mut near_rng);
        let got: Vec<_> = got.into_iter().map(|(_, e)| e).collect();
        assert_eq!(got, want, "map {k}: {} obstacles", count);
    }
}
