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
