//! The Zhang et al. 2025 baseline ([`mmr_core::baselines::zhang_path`] offline,
//! [`mmr_core::baselines::zhang`] online): its object path keeps the rigid formation and
//! the object clear of every static obstacle (checked with parry on the real object
//! polygon and the formation's circles, independently of the planner's own distances),
//! differs from seed to seed and is the same for one seed; the closed loop on case 1 (the
//! paper's Table 6 map) reaches the goal without a collision in both NMPC modes.

use mmr_core::baselines::zhang_path::{self, EDGE_CHECK_SPACING_M};
use mmr_core::baselines::ZhangStatus;
use mmr_core::formation::extent::nominal_joints;
use mmr_core::formation::FormationModel;
use mmr_core::nmpc::NmpcMode;
use mmr_core::pipeline;
use mmr_core::scenario::{PlannerAlgorithm, Scenario};
use mmr_core::simulation::Outcome;
use parry2d_f64::math::Isometry;
use parry2d_f64::query;
use parry2d_f64::shape::{Ball, ConvexPolygon};
use std::path::Path;

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let mut s = Scenario::from_file(&path).unwrap();
    s.planner.algorithm = PlannerAlgorithm::Zhang;
    s
}

fn polygon(points: &[[f64; 2]]) -> ConvexPolygon {
    let pts: Vec<_> = points
        .iter()
        .map(|p| parry2d_f64::math::Point::new(p[0], p[1]))
        .collect();
    ConvexPolygon::from_convex_hull(&pts).unwrap()
}

#[test]
fn the_offline_path_keeps_the_object_and_the_formation_clear() {
    let s = scenario("case1.yaml");
    let path = zhang_path::object_path(&s).unwrap();
    let model = FormationModel::new(&s.team).unwrap();
    let arms = nominal_joints(&model);
    assert_eq!(path.arms, arms);
    let first = path.poses.first().unwrap();
    let last = path.poses.last().unwrap();
    assert_eq!(first, &s.task.start);
    assert!((last[0] - s.task.goal[0]).hypot(last[1] - s.task.goal[1]) < 1e-9);
    let obstacles: Vec<ConvexPolygon> = s
        .obstacle_polygons()
        .unwrap()
        .iter()
        .map(|o| polygon(o.vertices()))
        .collect();
    let id = Isometry::identity();
    let d_safe = s.planner.d_safe_m;
    let mut checked = 0;
    for w in path.poses.windows(2) {
        let (a, b) = (w[0], w[1]);
        let steps =
            (((b[0] - a[0]).hypot(b[1] - a[1]) + (b[2] - a[2]).abs()) / 0.01).ceil() as usize;
        for k in 0..=steps.max(1) {
            let f = k as f64 / steps.max(1) as f64;
            let pose = [
                a[0] + f * (b[0] - a[0]),
                a[1] + f * (b[1] - a[1]),
                a[2] + f * (b[2] - a[2]),
            ];
            let x = model.formation_from_object_pose(pose, &arms).unwrap();
            // the object's real polygon: clear of every obstacle by d_safe
            let object = polygon(&model.object_polygon_world(&x).unwrap());
            for o in &obstacles {
                let d = query::distance(&id, &object, &id, o).unwrap();
                assert!(
                    d >= d_safe - 1e-6,
                    "object at {pose:?}: {d} m from an obstacle"
                );
            }
            // the formation's circles: clear by d_safe less half the check spacing (the
            // planner checks samples that far apart)
            let mut circles = vec![model.object_circle(&x).unwrap()];
            for i in 0..model.n_robots() {
                circles.push(model.base_circle(&x, i).unwrap());
                circles.push(model.arm_circle(&x, i).unwrap());
            }
            for c in circles {
                let ball = Ball::new(c.radius);
                let at = Isometry::translation(c.centre[0], c.centre[1]);
                for o in &obstacles {
                    let d = query::distance(&at, &ball, &id, o).unwrap();
                    assert!(
                        d >= d_safe - 0.5 * EDGE_CHECK_SPACING_M - 1e-6,
                        "formation at {pose:?}: a circle {d} m from an obstacle"
                    );
                }
            }
            checked += 1;
        }
    }
    assert!(checked > 500, "{checked} samples");
}

#[test]
fn the_path_is_stochastic_by_seed_and_reproducible() {
    let mut s = scenario("case1.yaml");
    let mut lengths = Vec::new();
    for seed in 0..10 {
        s.random_seed = seed;
        let p = zhang_path::object_path(&s).unwrap();
        lengths.push(p.length_m);
        if seed == 0 {
            assert_eq!(zhang_path::object_path(&s).unwrap(), p);
        }
    }
    let mut sorted = lengths.clone();
    sorted.sort_by(f64::total_cmp);
    sorted.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    assert_eq!(sorted.len(), 10, "{lengths:?}");
    // no shorter than the straight line, and the doors cost a detour
    let g = s.task.goal;
    let straight = (g[0] - s.task.start[0]).hypot(g[1] - s.task.start[1]);
    assert!(lengths.iter().all(|&l| l > straight), "{lengths:?}");
}

#[test]
fn the_baseline_reaches_the_goal_on_case1_without_collision() {
    for mode in [NmpcMode::Converged, NmpcMode::Rti] {
        let mut s = scenario("case1.yaml");
        s.nmpc.mode = mode;
        let (offline, run) = pipeline::run(&s).unwrap();
        assert_eq!(run.outcome, Outcome::ReachedGoal, "{mode:?}");
        assert!(run.summary.min_static_margin_m > 0.0, "{mode:?}");
        assert!(run.summary.min_dynamic_margin_m > 0.0, "{mode:?}");
        // its plan is the centralized layer's path, its horizons the decentralized layer's
        let own = zhang_path::object_path(&s).unwrap();
        assert!((offline.plan.path_length_m - own.length_m).abs() < 1e-12);
        assert!(run
            .horizons
            .iter()
            .all(|h| h.method == "zhang" && h.zhang.is_some() && h.alonso_mora.is_none()));
        assert!(run
            .horizons
            .iter()
            .any(|h| h.zhang == Some(ZhangStatus::Tracking)));
        assert!(run.replans.is_empty(), "{:?}", run.replans);
        // every executed step holds the grasp
        assert!(run.steps.iter().all(|st| st.grasp_residual < 1e-6));
    }
}
