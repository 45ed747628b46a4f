//! The online planner's mechanisms for worlds it was not tuned on: the stop that still
//! avoids (`nmpc::fallback::evade`), the clearance between steps, and closed-loop runs on
//! generated worlds (`mmr_core::worlds`) that must reach the goal wherever a disc holding
//! the formation passes, without a collision.

use mmr_core::formation::{FormationModel, TeamConfig};
use mmr_core::global_plan;
use mmr_core::nmpc::fallback::{evade, StaticWorld};
use mmr_core::nmpc::{Face, ObstacleEstimate};
use mmr_core::reference;
use mmr_core::regions::decompose;
use mmr_core::scenario::Scenario;
use mmr_core::simulation::{simulate, Outcome, SimulationResult};
use mmr_core::worlds::{generate, PathCertificate, WorldClass};

fn open_world() -> StaticWorld {
    StaticWorld {
        obstacles: Vec::new(),
        bounds: [0.0, 0.0, 10.0, 10.0],
        d_safe_m: 0.05,
        regions: vec![box_faces(0.0, 0.0, 10.0, 10.0)],
    }
}

fn box_faces(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Face> {
    vec![
        ([1.0, 0.0], x1),
        ([-1.0, 0.0], -x0),
        ([0.0, 1.0], y1),
        ([0.0, -1.0], -y0),
    ]
}

fn formation(model: &FormationModel, pose: [f64; 3]) -> Vec<f64> {
    let arms = global_plan::formation_pose::nominal_joints(model);
    model.formation_from_object_pose(pose, &arms).unwrap()
}

/// Every circle pair's smallest distance over the executed steps and a holding still after
/// them, obstacles at constant velocity, sampled finely (an independent check of the
/// evasion's own closed-form figure).
fn sampled_clearance(
    model: &FormationModel,
    states: &[Vec<f64>],
    tc: f64,
    o: &ObstacleEstimate,
    horizon: f64,
) -> f64 {
    let n = model.n_robots();
    let last = states.len() - 1;
    let mut best = f64::INFINITY;
    let samples = (horizon / 0.01) as usize;
    for s in 0..=samples {
        let t = s as f64 * 0.01;
        let k = ((t / tc).floor() as usize).min(last);
        let w = if k < last {
            (t - k as f64 * tc) / tc
        } else {
            0.0
        };
        let x: Vec<f64> = if k < last {
            states[k]
                .iter()
                .zip(&states[k + 1])
                .map(|(a, b)| a + w * (b - a))
                .collect()
        } else {
            states[last].clone()
        };
        let p = [
            o.position[0] + o.velocity[0] * t,
            o.position[1] + o.velocity[1] * t,
        ];
        let mut circles = vec![model.object_circle(&x).unwrap()];
        for i in 0..n {
            circles.push(model.base_circle(&x, i).unwrap());
            circles.push(model.arm_circle(&x, i).unwrap());
        }
        for c in circles {
            best = best.min((c.centre[0] - p[0]).hypot(c.centre[1] - p[1]) - c.radius - o.radius);
        }
    }
    best
}

#[test]
fn the_stop_holds_still_where_nothing_approaches() {
    let model = FormationModel::new(&TeamConfig::default()).unwrap();
    let x0 = formation(&model, [5.0, 5.0, 0.3]);
    // no obstacle, and one far away moving away
    for obstacles in [
        vec![],
        vec![ObstacleEstimate {
            position: [9.5, 9.5],
            velocity: [0.05, 0.05],
            radius: 0.2,
        }],
    ] {
        let e = evade(
            &model,
            &x0,
            8,
            0.25,
            &obstacles,
            &open_world(),
            &box_faces(0.0, 0.0, 10.0, 10.0),
            0.1,
            2.0,
            6.0,
            None,
        );
        assert_eq!(e.velocity, [0.0, 0.0]);
        assert!(e.states.iter().all(|x| x == &x0));
        assert!(e.hold_slack_m >= 0.0);
    }
}

#[test]
fn the_stop_translates_away_from_an_obstacle_heading_at_the_formation() {
    let model = FormationModel::new(&TeamConfig::default()).unwrap();
    let x0 = formation(&model, [5.0, 5.0, 0.3]);
    let (steps, tc, d_dyn, look) = (8, 0.25, 0.1, 6.0);
    let window = steps as f64 * tc + tc;
    // the obstacle comes straight up at the formation, placed (by bisection) so that
    // holding still loses 5 cm of d_safe,dyn before the next replanning
    let at = |y: f64| ObstacleEstimate {
        position: [5.0, y],
        velocity: [0.0, 0.12],
        radius: 0.3,
    };
    let hold = vec![x0.clone(); steps + 1];
    let (mut lo, mut hi) = (0.0, 5.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if sampled_clearance(&model, &hold, tc, &at(mid), window) > d_dyn - 0.05 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let o = at(lo);
    let e = evade(
        &model,
        &x0,
        steps,
        tc,
        &[o],
        &open_world(),
        &box_faces(0.0, 0.0, 10.0, 10.0),
        d_dyn,
        2.0,
        look,
        None,
    );
    assert!(
        e.hold_slack_m < 0.0,
        "holding still should be predicted to come too close"
    );
    assert_ne!(e.velocity, [0.0, 0.0]);
    // inside every base's velocity box
    let (lo, hi) = model.config().robot.input_bounds();
    for c in 0..2 {
        assert!(
            e.velocity[c] >= lo[c] - 1e-12 && e.velocity[c] <= hi[c] + 1e-12,
            "{:?}",
            e.velocity
        );
    }
    // a rigid translation: every base keeps its offset from the object centre, the
    // headings and arm joints are held, the grasp holds exactly
    let l = model.layout();
    for x in &e.states {
        assert!(model.grasp_residual(x).unwrap() < 1e-12);
        for i in 0..model.n_robots() {
            for (a, b) in [(l.x(i), l.px()), (l.y(i), l.py())] {
                assert!(((x[a] - x[b]) - (x0[a] - x0[b])).abs() < 1e-12);
            }
            for c in [l.phi(i), l.q1(i), l.q2(i), l.q3(i)] {
                assert_eq!(x[c], x0[c]);
            }
        }
        assert_eq!(x[l.psi()], x0[l.psi()]);
    }
    // the executed escape keeps d_safe,dyn until the next replanning, which holding still
    // does not, checked by sampling
    let moved = sampled_clearance(&model, &e.states, tc, &o, window);
    let held = sampled_clearance(&model, &hold, tc, &o, window);
    assert!(
        moved >= d_dyn - 1e-9 && held < d_dyn,
        "clearance escaping {moved}, holding {held}"
    );
}

#[test]
fn the_stop_does_not_escape_through_a_static_obstacle() {
    let model = FormationModel::new(&TeamConfig::default()).unwrap();
    let x0 = formation(&model, [5.0, 5.0, 0.0]);
    // a wall just left of the formation, the obstacle coming from the right
    let mut world = open_world();
    let arms_reach = global_plan::formation_pose::disc_radius(&model, &x0, 0.0).unwrap();
    let wall_x = 5.0 - arms_reach - 0.08;
    world.obstacles.push(vec![
        [wall_x - 0.2, 0.5],
        [wall_x, 0.5],
        [wall_x, 9.5],
        [wall_x - 0.2, 9.5],
    ]);
    let o = ObstacleEstimate {
        position: [7.6, 5.0],
        velocity: [-0.12, 0.0],
        radius: 0.3,
    };
    let e = evade(&model, &x0, 8, 0.25, &[o], &world, &[], 0.1, 2.0, 6.0, None);
    let refs: Vec<&[[f64; 2]]> = world.obstacles.iter().map(|w| w.as_slice()).collect();
    for x in &e.states {
        let n = model.n_robots();
        let mut circles = vec![model.object_circle(x).unwrap()];
        for i in 0..n {
            circles.push(model.base_circle(x, i).unwrap());
            circles.push(model.arm_circle(x, i).unwrap());
        }
        for c in circles {
            let clear =
                mmr_core::regions::route::point_clearance(c.centre, &refs, world.bounds) - c.radius;
            assert!(
                clear >= world.d_safe_m - 1e-9,
                "a circle comes {clear} m from the wall"
            );
        }
    }
    assert!(
        e.velocity[0] <= 1e-12,
        "escaped towards the wall: {:?}",
        e.velocity
    );
}

/// `x` with the object and every base moved by `v t` (m).
fn translate(model: &FormationModel, x: &[f64], v: [f64; 2], t: f64) -> Vec<f64> {
    let l = model.layout();
    let mut y = x.to_vec();
    y[l.px()] += v[0] * t;
    y[l.py()] += v[1] * t;
    for i in 0..model.n_robots() {
        y[l.x(i)] += v[0] * t;
        y[l.y(i)] += v[1] * t;
    }
    y
}

#[test]
fn the_stop_keeps_a_way_out_where_the_look_ahead_alone_would_hold_still() {
    let model = FormationModel::new(&TeamConfig::default()).unwrap();
    let (steps, tc, d_dyn, look) = (8, 0.25, 0.1, 6.0);
    // the formation stands by the world's south side; an obstacle comes down at it
    // slowly, so that holding still stays clear over the 6 s look-ahead but not after,
    // and no escape southwards exists
    let reach =
        global_plan::formation_pose::disc_radius(&model, &formation(&model, [5.0, 5.0, 0.0]), 0.0)
            .unwrap();
    let x0 = formation(&model, [5.0, reach + 0.15, 0.0]);
    let o = ObstacleEstimate {
        position: [5.0, reach + 0.15 + reach + 0.3 + d_dyn + 1.0],
        velocity: [0.0, -0.1],
        radius: 0.3,
    };
    let hold = vec![x0.clone(); steps + 1];
    assert!(sampled_clearance(&model, &hold, tc, &o, look) >= d_dyn);
    assert!(sampled_clearance(&model, &hold, tc, &o, 100.0) < 0.0);
    let e = evade(
        &model,
        &x0,
        steps,
        tc,
        &[o],
        &open_world(),
        &box_faces(0.0, 0.0, 10.0, 10.0),
        d_dyn,
        2.0,
        look,
        None,
    );
    assert!(e.hold_slack_m >= 0.0, "the look-ahead alone holds still");
    assert_ne!(e.velocity, [0.0, 0.0], "holding still is no way out");
    assert!(e.way_out_slack_m >= 0.0 && e.ever_slack_m >= 0.0);
    // checked by sampling for 100 s: the escape moving on for one, two or three periods
    // (2 s each) and then holding keeps d_safe,dyn from the obstacle for one of them
    let kept = [2.0, 4.0, 6.0]
        .into_iter()
        .map(|d: f64| {
            let n = (d / tc).round() as usize;
            let states: Vec<Vec<f64>> = (0..=n)
                .map(|k| translate(&model, &x0, e.velocity, k as f64 * tc))
                .collect();
            sampled_clearance(&model, &states, tc, &o, 100.0)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(kept >= d_dyn - 1e-6, "the way out comes within {kept} m");
}

/// Closed-loop runs on generated worlds: wherever a disc holding the formation passes
/// from the start to the goal, the run reaches the goal; no run collides (the obstacles
/// of the class are slower than the team); mmr's own margins are the real-shape ones.
#[test]
fn generated_worlds_with_a_disc_route_reach_the_goal_without_collision() {
    let class = WorldClass::default();
    let mut reached = 0;
    for seed in 7000..7024 {
        let world = generate(seed, &class).unwrap();
        let s = &world.scenario;
        let Ok(free) = decompose(s) else { continue };
        let plan = match global_plan::plan(s, &free) {
            Ok(p) => p,
            Err(e) => {
                assert!(
                    !matches!(world.certificate, PathCertificate::Exists { .. }),
                    "seed {seed}: {e}"
                );
                continue;
            }
        };
        let r = reference::for_plan(s, &free, &plan);
        let result = simulate(s, &free, &plan, &r).unwrap();
        assert_ne!(
            result.outcome,
            Outcome::Collision,
            "seed {seed}: collision at {} s",
            result.summary.final_time_s
        );
        if matches!(world.certificate, PathCertificate::Exists { .. }) {
            assert_eq!(
                result.outcome,
                Outcome::ReachedGoal,
                "seed {seed}: {:?}, replans {:?}",
                result.outcome,
                result.replans
            );
            // d_safe and d_safe,dyn hold at every sub-step within a millimetre
            assert!(
                result.summary.min_static_margin_m >= s.planner.d_safe_m - 1e-3,
                "seed {seed}: static {}",
                result.summary.min_static_margin_m
            );
            assert!(
                result.summary.min_dynamic_margin_m >= s.planner.d_safe_dyn_m - 1e-3,
                "seed {seed}: dynamic {}",
                result.summary.min_dynamic_margin_m
            );
            reached += 1;
        }
    }
    assert!(reached >= 6, "only {reached} of 24 worlds had a disc route");
}

/// The circles keep `d_safe` between the steps, where the horizon switches polygons too:
/// on this generated world the team once cut the corner between two polygons (a base
/// 2 mm inside `d_safe` between two steps, each step in its own polygon), before a
/// switching step was held to the intersection of both (`nmpc::polygons::step_faces`).
#[test]
fn the_team_keeps_d_safe_between_steps_where_the_horizon_switches_polygons() {
    let (s, result) = run_generated_world(150075);
    assert_eq!(result.outcome, Outcome::ReachedGoal);
    assert_keeps_d_safe(&s, &result);
}

/// The closed loop on the generated world of `seed` (default class), with its scenario.
fn run_generated_world(seed: u64) -> (Scenario, SimulationResult) {
    let world = generate(seed, &WorldClass::default()).unwrap();
    let s = world.scenario;
    let free = decompose(&s).unwrap();
    let plan = global_plan::plan(&s, &free).unwrap();
    let r = reference::for_plan(&s, &free, &plan);
    let result = simulate(&s, &free, &plan, &r).unwrap();
    (s, result)
}

/// The run's smallest static margin (real shapes, between the steps too) is `d_safe`.
fn assert_keeps_d_safe(s: &Scenario, result: &SimulationResult) {
    assert!(
        result.summary.min_static_margin_m >= s.planner.d_safe_m - 1e-6,
        "static margin {} m, d_safe {} m",
        result.summary.min_static_margin_m,
        s.planner.d_safe_m
    );
}

/// A switch the formation can only make straddling both polygons is still made, and the
/// circles keep `d_safe` across it: on this generated world no plan of the horizons at
/// one door holds the whole formation in the intersection at the switching step, and
/// with switches held back there until the time limit the team stopped 7.4 m short of
/// the goal. Every straddled switch must have been checked clear
/// (`nmpc::polygons::switch_segments_clear`), which the margin measured between the
/// steps confirms.
#[test]
fn a_switch_made_straddling_both_polygons_keeps_d_safe_and_reaches_the_goal() {
    let (s, result) = run_generated_world(180029);
    assert!(
        result.summary.switches_straddled > 0,
        "no switch was straddled: the test no longer exercises the retry"
    );
    assert_eq!(result.outcome, Outcome::ReachedGoal);
    assert_keeps_d_safe(&s, &result);
}

/// A deterministic stream of uniform numbers in [0, 1) (splitmix64).
struct Uniform(u64);

impl Uniform {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// A way out stays one while it is executed, one step of `Tc` at a time as in `rti` mode
/// (a decision every step, the escape judged as held for `Te`): from the state one step
/// later, with the obstacles one step on, the escape under way with the rest of its
/// motion (`Evasion::continuation`) is still a way out. Random teams and obstacles in an
/// open world; the cases where only the continuation is a way out (no fresh escape from
/// the later state is one) must occur, or the test proves nothing.
#[test]
fn a_way_out_stays_one_while_it_is_executed_a_step_at_a_time() {
    use mmr_core::nmpc::fallback::Evasion;
    let model = FormationModel::new(&TeamConfig::default()).unwrap();
    let world = open_world();
    let polygon = box_faces(0.0, 0.0, 10.0, 10.0);
    let (steps, tc, d_dyn, hold_s, look) = (1, 0.25, 0.1, 2.0, 6.0);
    let mut rng = Uniform(27);
    let reach =
        global_plan::formation_pose::disc_radius(&model, &formation(&model, [5.0, 5.0, 0.0]), 0.0)
            .unwrap();
    let (mut followed, mut only_continuation) = (0, 0);
    for case in 0..2000 {
        // the team in one of the world's corners, 0.1 to 0.8 m of room beyond d_safe to
        // either side (the escapes end where the sides stop them), two to four obstacles
        // heading at it from the open quadrant, 2 to 4 m off
        let corner = (rng.next() * 4.0) as usize;
        let room = |rng: &mut Uniform| reach + world.d_safe_m + rng.between(0.1, 0.8);
        let (dx, dy) = (room(&mut rng), room(&mut rng));
        let (sx, sy) = (corner % 2 == 0, corner < 2);
        let centre = [
            if sx { dx } else { 10.0 - dx },
            if sy { dy } else { 10.0 - dy },
        ];
        let inward = f64::atan2(if sy { 1.0 } else { -1.0 }, if sx { 1.0 } else { -1.0 });
        let pose = [centre[0], centre[1], rng.between(-3.1, 3.1)];
        let x0 = formation(&model, pose);
        let obstacles: Vec<ObstacleEstimate> = (0..2 + (rng.next() * 3.0) as usize)
            .map(|_| {
                let a = inward + rng.between(-0.8, 0.8);
                let d = rng.between(2.0, 4.0);
                let p = [pose[0] + d * a.cos(), pose[1] + d * a.sin()];
                let speed = rng.between(0.05, 0.25);
                let aim = a + std::f64::consts::PI + rng.between(-0.3, 0.3);
                ObstacleEstimate {
                    position: p,
                    velocity: [speed * aim.cos(), speed * aim.sin()],
                    radius: rng.between(0.2, 0.4),
                }
            })
            .collect();
        let decide = |x: &[f64], obs: &[ObstacleEstimate], previous| -> Evasion {
            evade(
                &model, x, steps, tc, obs, &world, &polygon, d_dyn, hold_s, look, previous,
            )
        };
        let mut e = decide(&x0, &obstacles, None);
        // (tight ways out only: the others stay ways out whichever continuation is tried)
        if !(0.0..0.03).contains(&e.ever_slack_m) || e.velocity == [0.0, 0.0] {
            continue;
        }
        followed += 1;
        let mut obs = obstacles.clone();
        // the whole escape, a step at a time, until it holds
        for k in 1..=40 {
            let x = e.states[1].clone();
            obs = obs.iter().map(|o| o.after(tc)).collect();
            let Some(rest) = e.continuation(tc) else {
                break;
            };
            let fresh = decide(&x, &obs, None);
            e = decide(&x, &obs, Some(rest));
            assert!(
                e.ever_slack_m >= -1e-9 && e.way_out_slack_m >= -1e-9,
                "case {case}, step {k}: the way out under way is lost (ever {}, way out {})",
                e.ever_slack_m,
                e.way_out_slack_m
            );
            if fresh.way_out_slack_m < 0.0 {
                only_continuation += 1;
            }
            if e.velocity == [0.0, 0.0] {
                break;
            }
        }
    }
    assert!(
        followed >= 20 && only_continuation >= 3,
        "the cases do not exercise the continuation: {followed} escapes followed, {only_continuation} steps where only the continuation is a way out"
    );
}
