//! The Alonso-Mora et al. 2017 baseline ([`mmr_core::baselines::alonso_mora`]): where it
//! reports success its position-time region holds every circle of the formation at every
//! step of the plan and no obstacle, both checked by sampling points here; in the paper's
//! Fig. 10 situation (`scenarios/comparison_fig10.yaml`) it fails near the paper's time
//! while mmr reaches the goal.

use mmr_core::baselines::{AlonsoMoraPlanner, AlonsoMoraStatus};
use mmr_core::formation::FormationModel;
use mmr_core::nmpc::ObstacleEstimate;
use mmr_core::pipeline;
use mmr_core::scenario::{PlannerAlgorithm, Scenario};
use mmr_core::simulation::Outcome;
use std::path::Path;

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::from_file(&path).unwrap()
}

fn estimates(s: &Scenario, t: f64) -> Vec<ObstacleEstimate> {
    s.dynamic_obstacles
        .iter()
        .map(|o| ObstacleEstimate {
            position: o.position_at(t),
            velocity: o.velocity_at(t),
            radius: o.radius,
        })
        .collect()
}

/// Points on the boundary of the disc of `r` about `c` (and its centre).
fn disc_points(c: [f64; 2], r: f64, k: usize) -> Vec<[f64; 2]> {
    let mut v: Vec<[f64; 2]> = (0..k)
        .map(|j| {
            let a = std::f64::consts::TAU * j as f64 / k as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin()]
        })
        .collect();
    v.push(c);
    v
}

/// Drives the baseline alone along its own plans (`Te` of each executed) and checks
/// every successful horizon by sampling; returns the statuses.
fn check_regions(name: &str) -> Vec<(f64, AlonsoMoraStatus)> {
    let s = scenario(name);
    let offline = pipeline::offline(&s).unwrap();
    let model = FormationModel::new(&s.team).unwrap();
    let mut planner = AlonsoMoraPlanner::new(&s, &offline.plan).unwrap();
    let tc = s.planner.step_s;
    let ne = s.nmpc.lookahead_steps(tc);
    let v = s.planner.operating_speed_mps;
    let th = planner.horizon_s();
    let inflate = (s.planner.d_safe_dyn_m - s.planner.d_safe_m).max(0.0);
    let mut x = offline.plan.nodes[0].configuration();
    let mut out = Vec::new();
    let mut t = 0.0;
    while t < 40.0 {
        let h = planner.plan(t, &x, &estimates(&s, t)).unwrap();
        out.push((t, h.status));
        let inside = |p: [f64; 2], tau: f64| {
            h.region.halfspaces.iter().all(|f| {
                f.offset - (f.normal[0] * p[0] + f.normal[1] * p[1] + f.normal[2] * tau) >= -1e-4
            })
        };
        let strictly_inside = |p: [f64; 2], tau: f64| {
            h.region.halfspaces.iter().all(|f| {
                f.offset - (f.normal[0] * p[0] + f.normal[1] * p[1] + f.normal[2] * tau) > 1e-6
            })
        };
        if h.status == AlonsoMoraStatus::Solved {
            // every circle of every step, with d_safe, in the region at its time
            for (k, xk) in h.solution.states.iter().enumerate() {
                let tau = v * k as f64 * tc;
                let mut circles = vec![model.object_circle(xk).unwrap()];
                for i in 0..model.n_robots() {
                    circles.push(model.base_circle(xk, i).unwrap());
                    circles.push(model.arm_circle(xk, i).unwrap());
                }
                for c in circles {
                    for p in disc_points(c.centre, c.radius + s.planner.d_safe_m, 24) {
                        assert!(
                            inside(p, tau),
                            "{name} t = {t}: step {k} point {p:?} outside"
                        );
                    }
                }
            }
            // no obstacle inside the region over the horizon
            for j in 0..=12 {
                let dt = th * j as f64 / 12.0;
                let tau = v * dt;
                for o in estimates(&s, t) {
                    let p = o.after(dt).position;
                    for q in disc_points(p, o.radius + inflate, 24) {
                        assert!(
                            !strictly_inside(q, tau),
                            "{name} t = {t}: obstacle at {q:?}"
                        );
                    }
                }
                for poly in s.obstacle_polygons().unwrap() {
                    let vs = poly.vertices();
                    for (a, b) in vs.iter().zip(vs.iter().cycle().skip(1)) {
                        for f in 0..8 {
                            let f = f as f64 / 8.0;
                            let q = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                            assert!(!strictly_inside(q, tau), "{name} t = {t}: static {q:?}");
                        }
                    }
                }
            }
            x = h.solution.states[ne].clone();
        }
        t += ne as f64 * tc;
    }
    out
}

#[test]
fn a_successful_horizon_holds_the_formation_and_no_obstacle() {
    for name in ["comparison.yaml", "comparison_fig10.yaml"] {
        let statuses = check_regions(name);
        let solved = statuses
            .iter()
            .filter(|(_, s)| *s == AlonsoMoraStatus::Solved)
            .count();
        assert!(solved >= 10, "{name}: {statuses:?}");
    }
}

#[test]
fn in_the_fig10_situation_the_baseline_fails_and_mmr_passes() {
    let mut s = scenario("comparison_fig10.yaml");
    s.planner.algorithm = PlannerAlgorithm::AlonsoMora;
    let (_, baseline) = pipeline::run(&s).unwrap();
    let failure = baseline
        .horizons
        .iter()
        .find(|h| h.alonso_mora == Some(AlonsoMoraStatus::NoRegion))
        .expect("the baseline finds a region at every horizon");
    // near the paper's 14-14.25 s
    assert!(
        (12.0..=16.0).contains(&failure.t),
        "first failure at {} s",
        failure.t
    );
    // the moving obstacle is the cause: without it no horizon fails
    let mut still = s.clone();
    still.dynamic_obstacles.clear();
    let (_, alone) = pipeline::run(&still).unwrap();
    assert_eq!(alone.outcome, Outcome::ReachedGoal);
    assert!(alone
        .horizons
        .iter()
        .all(|h| h.alonso_mora == Some(AlonsoMoraStatus::Solved)));
    // every failed horizon says so in its record
    assert!(baseline
        .horizons
        .iter()
        .all(|h| h.alonso_mora.is_some() && h.method == "alonso_mora"));
    // the region section recorded with each successful horizon (what the Fig. 9 snapshots
    // draw) holds the object centre and every base of the formation it was solved from
    let inside = |poly: &[[f64; 2]], p: [f64; 2]| {
        let n = poly.len();
        n >= 3
            && (0..n).all(|k| {
                let (a, b) = (poly[k], poly[(k + 1) % n]);
                (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= -1e-9
            })
    };
    let mut checked = 0;
    for h in baseline
        .horizons
        .iter()
        .filter(|h| h.alonso_mora == Some(AlonsoMoraStatus::Solved))
    {
        let section = h
            .alonso_mora_region
            .as_ref()
            .expect("a baseline horizon records its region");
        let step = baseline
            .steps
            .iter()
            .find(|st| (st.t - h.t).abs() < 1e-9)
            .expect("a step at every solve");
        assert!(
            inside(section, [step.object[0], step.object[1]]),
            "object outside the region at {} s",
            h.t
        );
        for r in &step.robots {
            assert!(
                inside(section, [r[0], r[1]]),
                "a base outside the region at {} s",
                h.t
            );
        }
        checked += 1;
    }
    assert!(checked > 10, "{checked} solved horizons");

    s.planner.algorithm = PlannerAlgorithm::Mmr;
    let (_, mmr) = pipeline::run(&s).unwrap();
    assert_eq!(mmr.outcome, Outcome::ReachedGoal);
    assert!(mmr.summary.min_dynamic_margin_m > 0.0);
    assert!(mmr
        .horizons
        .iter()
        .all(|h| h.alonso_mora.is_none() && h.alonso_mora_region.is_none()));
}
