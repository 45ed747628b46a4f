//! The random-world generator (`mmr_core::worlds`): reproducible, every world validates,
//! obstacles stay off the start and goal formation discs, and the path certificate is a
//! proof: an `Exists` path keeps its clearance (checked here with parry, a separate
//! distance code), a 0.3 m door is `Blocked`.

use mmr_core::formation::FormationModel;
use mmr_core::scenario::{ObstacleMotion, Scenario};
use mmr_core::worlds::{
    self, formation_disc_radius, generate, PathCertificate, WorldClass, WorldError,
};
use parry2d_f64::math::{Isometry, Point};
use parry2d_f64::query::PointQuery;
use parry2d_f64::shape::ConvexPolygon;
use proptest::prelude::*;

fn parry_polygons(s: &Scenario) -> Vec<ConvexPolygon> {
    s.world
        .obstacles
        .iter()
        .map(|o| {
            ConvexPolygon::from_convex_hull(
                &o.iter().map(|v| Point::new(v[0], v[1])).collect::<Vec<_>>(),
            )
            .expect("obstacle polygon")
        })
        .collect()
}

/// Exact clearance of `p` from the obstacles (parry, 0 inside) and the bounds.
fn clearance(s: &Scenario, polys: &[ConvexPolygon], p: [f64; 2]) -> f64 {
    let b = s.world.bounds;
    let mut c = (p[0] - b[0])
        .min(b[2] - p[0])
        .min(p[1] - b[1])
        .min(b[3] - p[1]);
    for o in polys {
        c = c.min(o.distance_to_point(&Isometry::identity(), &Point::new(p[0], p[1]), true));
    }
    c
}

/// Every invariant of one generated world.
fn check_world(seed: u64, class: &WorldClass) {
    let w = generate(seed, class).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    let s = &w.scenario;
    assert_eq!(w.seed, seed);
    // validates, and survives another round trip unchanged
    s.validate().unwrap();
    let again = Scenario::from_yaml_str(&s.to_yaml().unwrap(), "again").unwrap();
    assert_eq!(
        &again, s,
        "seed {seed}: the YAML round trip changed the scenario"
    );
    let b = s.world.bounds;
    let side = b[2] - b[0];
    assert!(
        (class.size_m[0]..=class.size_m[1]).contains(&side),
        "seed {seed}: side {side}"
    );
    assert!((b[3] - b[1] - side).abs() < 1e-9, "seed {seed}: not square");
    let n = s.team.object.grasps.len();
    assert!(
        (class.robots[0]..=class.robots[1]).contains(&n),
        "seed {seed}: {n} robots"
    );
    let model = FormationModel::new(&s.team).unwrap();
    let disc = formation_disc_radius(&model, s.planner.d_safe_m).unwrap();
    let polys = parry_polygons(s);
    for o in &s.world.obstacles {
        for v in o {
            assert!(
                v[0] >= b[0] && v[0] <= b[2] && v[1] >= b[1] && v[1] <= b[3],
                "seed {seed}: vertex {v:?} outside the bounds"
            );
        }
    }
    // no obstacle (nor the bounds) covers the start or goal formation disc
    for pose in [s.task.start, s.task.goal] {
        let c = clearance(s, &polys, [pose[0], pose[1]]);
        assert!(
            c >= disc - 1e-9,
            "seed {seed}: clearance {c} at {pose:?} below the formation disc {disc}"
        );
    }
    let dynamic = s.dynamic_obstacles.len() - usize::from(class.follower);
    assert!(
        (class.dynamic_obstacles[0]..=class.dynamic_obstacles[1]).contains(&dynamic),
        "seed {seed}: {dynamic} moving discs"
    );
    for (k, d) in s.dynamic_obstacles.iter().enumerate() {
        assert_eq!(d.motion, ObstacleMotion::Linear);
        let speed = d.velocity[0].hypot(d.velocity[1]);
        if k < dynamic {
            assert!(
                d.radius >= class.dynamic_radius_m[0] - 1e-6
                    && d.radius <= class.dynamic_radius_m[1] + 1e-6,
                "seed {seed}: radius {}",
                d.radius
            );
            assert!(
                speed >= class.dynamic_speed_mps[0] - 1e-5
                    && speed <= class.dynamic_speed_mps[1] + 1e-5,
                "seed {seed}: speed {speed}"
            );
        }
        // at t = 0 no disc touches the start formation
        let start = [s.task.start[0], s.task.start[1]];
        let gap = (d.position[0] - start[0]).hypot(d.position[1] - start[1]) - d.radius - disc;
        assert!(
            gap > s.planner.d_safe_dyn_m,
            "seed {seed}: moving disc {k} starts {gap} m from the start formation"
        );
    }
    if let PathCertificate::Exists {
        disc_radius_m,
        path,
    } = &w.certificate
    {
        assert!((disc_radius_m - disc).abs() < 1e-12);
        assert_eq!(
            path.first().copied(),
            Some([s.task.start[0], s.task.start[1]])
        );
        assert_eq!(path.last().copied(), Some([s.task.goal[0], s.task.goal[1]]));
        // every point of the path, at 5 mm spacing, is at least R from every obstacle
        for seg in path.windows(2) {
            let len = (seg[1][0] - seg[0][0]).hypot(seg[1][1] - seg[0][1]);
            let k = (len / 0.005).ceil().max(1.0) as usize;
            for i in 0..=k {
                let f = i as f64 / k as f64;
                let p = [
                    seg[0][0] + f * (seg[1][0] - seg[0][0]),
                    seg[0][1] + f * (seg[1][1] - seg[0][1]),
                ];
                let c = clearance(s, &polys, p);
                assert!(
                    c >= disc_radius_m - 1e-9,
                    "seed {seed}: path point {p:?} has clearance {c} < R = {disc_radius_m}"
                );
            }
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_world() {
    let class = WorldClass::default();
    for seed in [0, 1, 17, 123456789] {
        let a = generate(seed, &class).unwrap();
        let b = generate(seed, &class).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.scenario.to_yaml().unwrap(), b.scenario.to_yaml().unwrap());
    }
    let (a, b) = (generate(1, &class).unwrap(), generate(2, &class).unwrap());
    assert_ne!(a.scenario.world, b.scenario.world);
}

#[test]
fn four_dozen_default_worlds_keep_every_invariant() {
    let class = WorldClass::default();
    let mut kinds = std::collections::BTreeMap::new();
    let mut sizes = std::collections::BTreeSet::new();
    for seed in 0..48 {
        check_world(seed, &class);
        let w = generate(seed, &class).unwrap();
        *kinds.entry(w.certificate.kind()).or_insert(0) += 1;
        sizes.insert(w.scenario.team.object.grasps.len());
    }
    // the default class is mostly solvable and draws every team size
    assert!(kinds.get("exists").copied().unwrap_or(0) >= 24, "{kinds:?}");
    assert_eq!(sizes.into_iter().collect::<Vec<_>>(), vec![2, 3, 4, 5, 6]);
}

#[test]
fn wider_classes_keep_every_invariant() {
    let cluttered = WorldClass {
        obstacles: [12, 20],
        walls: [2, 3],
        door_width_m: [1.0, 1.6],
        follower: true,
        ..WorldClass::default()
    };
    let open = WorldClass {
        obstacles: [0, 2],
        walls: [0, 0],
        dynamic_obstacles: [0, 0],
        robots: [8, 10],
        size_m: [12.0, 16.0],
        ..WorldClass::default()
    };
    for seed in 0..12 {
        check_world(seed, &cluttered);
        check_world(seed, &open);
        let w = generate(seed, &cluttered).unwrap();
        assert!(
            w.scenario.dynamic_obstacles.len() >= 2,
            "the follower is there"
        );
    }
}

#[test]
fn a_0_3_m_door_is_blocked_and_a_wide_one_exists() {
    let wall = |door: f64| {
        let (a, b) = (4.0 - 0.5 * door, 4.0 + 0.5 * door);
        format!(
            "world:\n  bounds: [0, 0, 8, 8]\n  obstacles:\n    - [[0, 3.9], [{a}, 3.9], [{a}, 4.1], [0, 4.1]]\n    - [[{b}, 3.9], [8, 3.9], [8, 4.1], [{b}, 4.1]]\ntask:\n  start: [2, 1.5, 0]\n  goal: [6, 6.5, 0]\n"
        )
    };
    let narrow = Scenario::from_yaml_str(&wall(0.3), "narrow").unwrap();
    match worlds::certify(&narrow, 0.05).unwrap() {
        PathCertificate::Blocked {
            gap_width_m,
            formation_width_m,
        } => {
            assert!(gap_width_m < formation_width_m);
            assert!((0.3..0.5).contains(&gap_width_m), "{gap_width_m}");
        }
        other => panic!("a 0.3 m door must be blocked, got {other:?}"),
    }
    let wide = Scenario::from_yaml_str(&wall(2.5), "wide").unwrap();
    assert_eq!(worlds::certify(&wide, 0.05).unwrap().kind(), "exists");
    // in between the grid cannot tell: the default formation's disc is about 1.6 m wide,
    // its narrowest width about 1.4 m
    let middle = Scenario::from_yaml_str(&wall(1.5), "middle").unwrap();
    assert_eq!(worlds::certify(&middle, 0.05).unwrap().kind(), "unknown");
}

#[test]
fn bad_classes_name_their_field() {
    let cases: Vec<(WorldClass, &str)> = vec![
        (
            WorldClass {
                size_m: [10.0, 8.0],
                ..WorldClass::default()
            },
            "size_m",
        ),
        (
            WorldClass {
                size_m: [f64::NAN, 8.0],
                ..WorldClass::default()
            },
            "size_m",
        ),
        (
            WorldClass {
                obstacles: [5, 2],
                ..WorldClass::default()
            },
            "obstacles",
        ),
        (
            WorldClass {
                door_width_m: [-1.0, 2.0],
                ..WorldClass::default()
            },
            "door_width_m",
        ),
        (
            WorldClass {
                robots: [1, 3],
                ..WorldClass::default()
            },
            "robots",
        ),
        (
            WorldClass {
                robots: [2, 12],
                ..WorldClass::default()
            },
            "robots",
        ),
        (
            WorldClass {
                certificate_grid_m: 0.0,
                ..WorldClass::default()
            },
            "certificate_grid_m",
        ),
        (
            WorldClass {
                rectangle_fraction: 1.5,
                ..WorldClass::default()
            },
            "rectangle_fraction",
        ),
        (
            WorldClass {
                wall_thickness_m: 0.0,
                ..WorldClass::default()
            },
            "wall_thickness_m",
        ),
        (
            WorldClass {
                dynamic_speed_mps: [0.1, 0.05],
                ..WorldClass::default()
            },
            "dynamic_speed_mps",
        ),
    ];
    for (class, field) in cases {
        match generate(0, &class) {
            Err(WorldError::InvalidClass { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected an InvalidClass error, got {other:?}"),
        }
    }
    // a room too small for the formations is an error, not a panic
    let tiny = WorldClass {
        size_m: [2.0, 2.0],
        ..WorldClass::default()
    };
    assert!(matches!(generate(0, &tiny), Err(WorldError::Layout(_))));
    // the class reads from YAML with defaults for missing fields
    let class: WorldClass = serde_yaml_ng::from_str("walls: [1, 1]\nfollower: true\n").unwrap();
    assert_eq!(
        class,
        WorldClass {
            walls: [1, 1],
            follower: true,
            ..WorldClass::default()
        }
    );
    let read = WorldClass::from_yaml_str("walls: [1, 1]\nfollower: true\n", "class.yaml").unwrap();
    assert_eq!(read, class);
    match WorldClass::from_yaml_str("door_widths_m: [1, 2]\n", "class.yaml") {
        Err(WorldError::Parse {
            origin, message, ..
        }) => assert!(
            origin == "class.yaml" && message.contains("door_widths_m"),
            "{message}"
        ),
        other => panic!("expected a parse error, got {other:?}"),
    }
    match WorldClass::from_yaml_str("robots: [4, 3]\n", "class.yaml") {
        Err(WorldError::InvalidClass { field, .. }) => assert_eq!(field, "robots"),
        other => panic!("expected an invalid class, got {other:?}"),
    }
}

#[test]
fn a_certificate_is_fast() {
    let class = WorldClass {
        size_m: [14.0, 14.0],
        obstacles: [10, 10],
        ..WorldClass::default()
    };
    let t = std::time::Instant::now();
    for seed in 0..4 {
        generate(seed, &class).unwrap();
    }
    let per_world = t.elapsed().as_secs_f64() / 4.0;
    assert!(per_world < 0.5, "{per_world} s per 14 m world");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    #[test]
    fn any_seed_gives_a_valid_world(seed in any::<u64>()) {
        check_world(seed, &WorldClass::default());
    }
}
