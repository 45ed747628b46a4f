//! The offline global planner: node formations are exactly feasible (grasp, joint limits,
//! real footprints inside their intersection, checked with parry), case 1 goes through both
//! doorways, a too-narrow doorway gives the no-path error naming it, and every reference
//! sample keeps the object circle inside a free polygon.

use mmr_core::formation::FormationModel;
use mmr_core::global_plan::{intersection_vertices, plan, GlobalPlan, PlanError};
use mmr_core::reference;
use mmr_core::regions::{decompose, FreeRegions};
use mmr_core::scenario::Scenario;
use parry2d_f64::math::{Isometry, Point};
use parry2d_f64::query::PointQuery;
use parry2d_f64::shape::ConvexPolygon as ParryPolygon;

fn case1() -> Scenario {
    Scenario::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/case1.yaml"
    ))
    .unwrap()
}

fn planned(s: &Scenario) -> (FreeRegions, GlobalPlan) {
    let free = decompose(s).unwrap();
    let p = plan(s, &free).unwrap_or_else(|e| panic!("{e}"));
    (free, p)
}

#[test]
fn node_formations_are_feasible_with_real_footprints_inside() {
    let s = case1();
    let (free, p) = planned(&s);
    let model = FormationModel::new(&s.team).unwrap();
    assert!(p.nodes.len() > 2);
    for (k, node) in p.nodes.iter().enumerate() {
        let x = node.configuration();
        assert!(
            model.grasp_residual(&x).unwrap() < 1e-6,
            "node {k}: grasp residual {}",
            model.grasp_residual(&x).unwrap()
        );
        model
            .check_joint_limits(&x, 1e-9)
            .unwrap_or_else(|e| panic!("node {k}: {e}"));
        // The polygon the node was optimised in: one region or the intersection of two.
        let poly = match node.regions.as_slice() {
            [a] => free.regions[*a].vertices.clone(),
            [a, b] => intersection_vertices(&free.regions[*a], &free.regions[*b]),
            other => panic!("node {k} has regions {other:?}"),
        };
        let pts: Vec<Point<f64>> = poly.iter().map(|v| Point::new(v[0], v[1])).collect();
        let container = ParryPolygon::from_convex_polyline(pts).unwrap();
        let id = Isometry::identity();
        let mut bodies = vec![model.object_polygon_world(&x).unwrap()];
        for i in 0..model.n_robots() {
            bodies.push(model.base_footprint_world(&x, i).unwrap());
        }
        for (b, body) in bodies.iter().enumerate() {
            for v in body {
                let q = Point::new(v[0], v[1]);
                let inside = container.contains_point(&id, &q)
                    || container.distance_to_point(&id, &q, true) < 1e-7;
                assert!(
                    inside,
                    "node {k}: vertex {v:?} of body {b} is outside its polygon"
                );
            }
        }
    }
}

#[test]
fn case1_goes_through_both_doorways() {
    let s = case1();
    let (_, p) = planned(&s);
    let xs: Vec<[f64; 2]> = p
        .path
        .iter()
        .map(|&k| [p.nodes[k].object[0], p.nodes[k].object[1]])
        .collect();
    // Door 1 spans x in [2.25, 3.75] at y = 3: the path crosses y = 3 inside it.
    let crosses = |a: [f64; 2], b: [f64; 2]| -> Option<[f64; 2]> {
        // Crossing of the line y = 3 (door 1) or x = 5 (door 2).
        if (a[1] - 3.0) * (b[1] - 3.0) < 0.0 {
            let t = (3.0 - a[1]) / (b[1] - a[1]);
            return Some([a[0] + t * (b[0] - a[0]), 3.0]);
        }
        if (a[0] - 5.0) * (b[0] - 5.0) < 0.0 {
            let t = (5.0 - a[0]) / (b[0] - a[0]);
            return Some([5.0, a[1] + t * (b[1] - a[1])]);
        }
        None
    };
    let crossings: Vec<[f64; 2]> = xs.windows(2).filter_map(|w| crosses(w[0], w[1])).collect();
    assert!(
        crossings
            .iter()
            .any(|c| c[1] == 3.0 && c[0] > 2.25 && c[0] < 3.75),
        "path {xs:?} misses door 1"
    );
    assert!(
        crossings
            .iter()
            .any(|c| c[0] == 5.0 && c[1] > 5.0 && c[1] < 6.85),
        "path {xs:?} misses door 2"
    );
    let straight = ((s.task.goal[0] - s.task.start[0]).powi(2)
        + (s.task.goal[1] - s.task.start[1]).powi(2))
    .sqrt();
    assert!(
        p.path_length_m >= straight && p.path_length_m < 1.5 * straight,
        "path length {}",
        p.path_length_m
    );
    assert_eq!(p.path_regions.len(), p.path.len() - 1);
}

#[test]
fn a_door_too_narrow_for_straight_arms_is_passed_with_turned_arms() {
    // Door 1 narrowed to 1.46 m (x in [2.27, 3.73]): with the arms straight (q3 = 0) the
    // default team is at least 1.809 (0.35 + 0.192) + 2 (0.192 + 0.05) = 1.464 m wide
    // across the door at every heading (a regular pentagon is narrowest between a vertex
    // and the opposite edge), so the formation passes only with turned arms. Case 1's own
    // 1.5 m door admits straight arms at the headings that put a vertex across it (1.490 m
    // at mid reach), which the planner's rigid-formation shortcut then takes.
    let mut s = case1();
    s.world.obstacles[0] = vec![[0.0, 2.9], [2.27, 2.9], [2.27, 3.1], [0.0, 3.1]];
    s.world.obstacles[1] = vec![[3.73, 2.9], [8.0, 2.9], [8.0, 3.1], [3.73, 3.1]];
    s.validate().unwrap();
    let (free, p) = planned(&s);
    let door = free
        .targeted_seeds
        .iter()
        .find(|t| (t.edge.length_m - 1.46).abs() < 1e-9)
        .and_then(|t| t.region)
        .unwrap();
    // the path crosses y = 3 inside the door region: the node before the crossing and the
    // one after are both in it, and at least one of them has turned arms (a translation of
    // a straight-armed formation inside the convex door region would fit the door)
    let crossing = p
        .path
        .windows(2)
        .position(|w| (p.nodes[w[0]].object[1] - 3.0) * (p.nodes[w[1]].object[1] - 3.0) <= 0.0)
        .expect("the path crosses wall A");
    assert_eq!(
        p.path_regions[crossing], door,
        "crossing outside the door region"
    );
    let turned = [p.path[crossing], p.path[crossing + 1]].iter().any(|&k| {
        p.nodes[k]
            .robots
            .iter()
            .map(|r| r[5].abs())
            .fold(0.0, f64::max)
            > 0.1
    });
    assert!(turned, "the 1.46 m door passed with straight arms");
}

#[test]
fn a_doorway_narrower_than_the_folded_formation_has_no_path() {
    let mut s = case1();
    // Door 1 narrowed to 1.2 m: x in [2.4, 3.6].
    s.world.obstacles[0] = vec![[0.0, 2.9], [2.4, 2.9], [2.4, 3.1], [0.0, 3.1]];
    s.world.obstacles[1] = vec![[3.6, 2.9], [8.0, 2.9], [8.0, 3.1], [3.6, 3.1]];
    s.validate().unwrap();
    let free = decompose(&s).unwrap();
    match plan(&s, &free) {
        Err(PlanError::NoPath {
            reason,
            dropped,
            certificate,
        }) => {
            assert!(
                reason.contains("between obstacles 0 and 1") && reason.contains("1.20 m wide"),
                "{reason}"
            );
            assert!(!dropped.is_empty());
            // the door is narrower than the five-robot formation folds: a proof, with the
            // door's half width inside its bounds
            let c = certificate.expect(
                "a 1.2 m door against the formation's smallest width carries a certificate",
            );
            assert!(
                c.gap_half_width_upper_m >= 0.6 - 1e-9
                    && 2.0 * c.gap_half_width_upper_m < c.formation_width_m,
                "{c:?}"
            );
            assert!(
                (c.at[1] - 3.0).abs() < 0.2 && (2.4..=3.6).contains(&c.at[0]),
                "narrowest at {:?}",
                c.at
            );
        }
        Ok(p) => panic!("found a path through a 1.2 m door: {:?}", p.path),
        Err(e) => panic!("unexpected error {e}"),
    }
}

#[test]
fn every_reference_sample_keeps_the_object_circle_in_a_free_polygon() {
    let s = case1();
    let (free, p) = planned(&s);
    let model = FormationModel::new(&s.team).unwrap();
    let waypoints: Vec<[f64; 2]> = p
        .path
        .iter()
        .map(|&k| [p.nodes[k].object[0], p.nodes[k].object[1]])
        .collect();
    let headings: Vec<f64> = p.path.iter().map(|&k| p.nodes[k].object[2]).collect();
    let clearance = model.r_obj() + s.planner.d_safe_m;
    let r = reference::build(
        &waypoints,
        &headings,
        &free.regions,
        clearance,
        s.planner.operating_speed_mps,
        s.planner.step_s,
    );
    assert!(r.samples.len() > 10);
    for smp in &r.samples {
        let best = free
            .regions
            .iter()
            .map(|g| g.clearance(smp.position))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            best >= clearance - 1e-6,
            "sample at t = {} ({:?}) has clearance {best} < {clearance}",
            smp.t,
            smp.position
        );
    }
    // Timed at v_op: consecutive samples are v_op * Tc apart along the path (at most).
    for w in r.samples.windows(2) {
        let d = (w[1].position[0] - w[0].position[0]).hypot(w[1].position[1] - w[0].position[1]);
        assert!(d <= s.planner.operating_speed_mps * s.planner.step_s + 1e-9);
    }
    let last = r.samples.last().unwrap();
    assert!(
        (last.position[0] - s.task.goal[0]).abs() < 1e-9
            && (last.position[1] - s.task.goal[1]).abs() < 1e-9
    );
    assert!((last.c - 1.0).abs() < 1e-12 && r.samples[0].c == 0.0);
    assert!((r.duration_s - r.length_m / s.planner.operating_speed_mps).abs() < 1e-9);
}

/// On generated worlds (`mmr_core::worlds`): wherever a disc holding the whole formation
/// passes from the start to the goal (`PathCertificate::Exists`) the planner finds a path,
/// and its every edge keeps the formation in the edge's polygon; wherever even the
/// formation's smallest width cannot pass (`Blocked`) the planner says so with a
/// certificate.
#[test]
fn generated_worlds_get_a_path_wherever_the_formation_disc_passes() {
    use mmr_core::worlds::{generate, PathCertificate, WorldClass};
    let class = WorldClass::default();
    let mut exists = 0;
    for seed in 5000..5024 {
        let world = generate(seed, &class).unwrap();
        let s = &world.scenario;
        let free = decompose(s).unwrap();
        let result = plan(s, &free);
        match (&world.certificate, result) {
            (PathCertificate::Exists { .. }, Ok(p)) => {
                exists += 1;
                let model = FormationModel::new(&s.team).unwrap();
                for (e, &k) in p.path_regions.iter().enumerate() {
                    for node in [&p.nodes[p.path[e]], &p.nodes[p.path[e + 1]]] {
                        assert!(
                            node.member_of.contains(&k),
                            "seed {seed}: path node {:?} is not in its edge's region {k}",
                            node.object
                        );
                    }
                }
                // every path node, route nodes included, is a formation that holds the grasp
                for &k in &p.path {
                    let r = model.grasp_residual(&p.nodes[k].configuration()).unwrap();
                    assert!(
                        r < 1e-9,
                        "seed {seed}: path node {k} has grasp residual {r}"
                    );
                }
            }
            (PathCertificate::Exists { .. }, Err(e)) => {
                panic!("seed {seed}: a disc route exists, but: {e}")
            }
            (PathCertificate::Blocked { .. }, Ok(p)) => {
                panic!("seed {seed}: blocked world planned: {:?}", p.path)
            }
            (PathCertificate::Blocked { .. }, Err(PlanError::NoPath { certificate, .. })) => {
                assert!(
                    certificate.is_some(),
                    "seed {seed}: blocked world without a no-path certificate"
                )
            }
            (PathCertificate::Blocked { .. }, Err(e)) => {
                panic!("seed {seed}: blocked world, unexpected error {e}")
            }
            (PathCertificate::Unknown { .. }, _) => {}
        }
    }
    assert!(
        exists >= 8,
        "only {exists} of 24 generated worlds have a disc route"
    );
}

#[test]
fn straight_armed_intersection_nodes_are_the_best_rigid_placements() {
    // An intersection node with the arms at their nominal joints and no SQP iterations is
    // the rigid formation's placement nearest the start-goal midpoint (the formation pose
    // optimization's optimum with the arms held): no rigid placement at the same heading
    // that fits the same intersection lies nearer, on a grid around it.
    let mut s = case1();
    s.world.obstacles.truncate(4);
    let worlds = [
        case1(),
        s,
        mmr_core::worlds::warehouse(20.0, Some(2)).unwrap(),
    ];
    let mut checked = 0;
    for s in &worlds {
        let (free, p) = planned(s);
        let model = FormationModel::new(&s.team).unwrap();
        let l = model.layout();
        let arms = mmr_core::global_plan::formation_pose::nominal_joints(&model);
        let d = s.planner.d_safe_m;
        let m = [
            0.5 * (s.task.start[0] + s.task.goal[0]),
            0.5 * (s.task.start[1] + s.task.goal[1]),
        ];
        let fits = |x: &[f64], regions: &[usize]| {
            regions.iter().all(|&k| {
                let r = &free.regions[k];
                r.clearance([x[l.px()], x[l.py()]]) >= model.r_obj() + d - 1e-7
                    && (0..model.n_robots())
                        .all(|i| r.clearance([x[l.x(i)], x[l.y(i)]]) >= model.r_base() + d - 1e-7)
            })
        };
        for node in p.nodes.iter().skip(2) {
            let x = node.configuration();
            let nominal = node.robots.iter().zip(&arms).all(|(r, q)| {
                (r[3] - q[0]).abs() < 1e-12
                    && (r[4] - q[1]).abs() < 1e-12
                    && (r[5] - q[2]).abs() < 1e-12
            });
            if node.sqp_iterations != 0 || !nominal || node.regions.len() != 2 {
                continue;
            }
            assert!(
                fits(&x, &node.regions),
                "node {:?} does not fit",
                node.object
            );
            let own = (node.object[0] - m[0]).hypot(node.object[1] - m[1]);
            for i in -20..=20 {
                for j in -20..=20 {
                    let q = [
                        node.object[0] + 0.02 * i as f64,
                        node.object[1] + 0.02 * j as f64,
                    ];
                    if (q[0] - m[0]).hypot(q[1] - m[1]) >= own - 1e-9 {
                        continue;
                    }
                    let y = model
                        .formation_from_object_pose([q[0], q[1], node.object[2]], &arms)
                        .unwrap();
                    assert!(
                        !fits(&y, &node.regions),
                        "node {:?}: the rigid placement at {q:?} fits and is nearer the midpoint",
                        node.object
                    );
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 10, "only {checked} rigid nodes checked");
}
