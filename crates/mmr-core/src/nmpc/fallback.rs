//! What to execute when a horizon has no usable solution: the still-valid tail of the
//! last accepted plan, or the stop that still avoids ([`evade`]): the formation holds
//! still where nothing approaches it, and otherwise translates away from the moving
//! obstacles within the base velocity limits and the static free space.
//!
//! The tail is valid when the last accepted plan started at `t0`, the current time is on
//! its grid (`i0 = (t - t0) / Tc`), it still covers the next `steps` steps
//! (`i0 + steps <= Nh`), the measured state equals its state `i0` (the plant followed it),
//! and none of its circles (bases, object, arms) comes closer than `d_safe,dyn` to a
//! dynamic obstacle predicted at constant velocity from the current estimates. Otherwise
//! the formation stops or evades ([`evade`]): with the first-order model `q_dot = u`,
//! `u = 0` stops it at once, so a stop holds `X^0`.

use super::obstacles::ObstacleEstimate;
use super::problem::Face;
use super::HorizonSolution;
use crate::formation::{Circle, FormationModel};
use crate::geometry::{closest_points, convex_polygons_intersect, Point2};
use crate::regions::route::point_clearance;

/// Returns the next `steps + 1` states (`X^0` first) of the previous plan's tail, if valid:
/// among the conditions of the module docs, every circle keeps `d_safe_dyn` (m) from
/// every predicted obstacle circle at the tail's steps (the clearance the plan itself
/// kept to the obstacles as they were predicted then).
pub fn tail(
    model: &FormationModel,
    previous: &HorizonSolution,
    t: f64,
    x0: &[f64],
    steps: usize,
    tc: f64,
    obstacles: &[ObstacleEstimate],
    d_safe_dyn: f64,
) -> Option<Vec<Vec<f64>>> {
    let r = (t - previous.t) / tc;
    if r < -1e-6 || (r - r.round()).abs() > 1e-6 {
        return None;
    }
    let i0 = r.round() as usize;
    if i0 + steps >= previous.states.len() {
        return None;
    }
    let start = &previous.states[i0];
    if start.len() != x0.len() || start.iter().zip(x0).any(|(a, b)| (a - b).abs() > 1e-9) {
        return None;
    }
    let seq: Vec<Vec<f64>> = previous.states[i0..=i0 + steps].to_vec();
    for (k, x) in seq.iter().enumerate() {
        let dt = k as f64 * tc;
        for o in obstacles {
            if circles_overlap(model, x, o.after(dt).position, o.radius + d_safe_dyn) {
                return None;
            }
        }
    }
    Some(seq)
}

/// The controlled stop: `X^0` held for `steps` steps.
pub fn stop(x0: &[f64], steps: usize) -> Vec<Vec<f64>> {
    vec![x0.to_vec(); steps + 1]
}

fn circles_overlap(model: &FormationModel, x: &[f64], p: [f64; 2], r: f64) -> bool {
    formation_circles(model, x)
        .iter()
        .any(|c| (c.centre[0] - p[0]).hypot(c.centre[1] - p[1]) < c.radius + r)
}

/// The static world the evasive stop keeps clear of: the obstacle polygons
/// (counter-clockwise), the bounds `[xmin, ymin, xmax, ymax]` and `d_safe` (m), and the
/// free regions it prefers to stay in (where the planners can go on from).
#[derive(Debug, Clone, PartialEq)]
pub struct StaticWorld {
    /// Convex obstacle polygons, counter-clockwise (m).
    pub obstacles: Vec<Vec<Point2>>,
    /// World bounds (m).
    pub bounds: [f64; 4],
    /// Static safety distance `d_safe` (m).
    pub d_safe_m: f64,
    /// The free regions' faces.
    pub regions: Vec<Vec<Face>>,
}

impl StaticWorld {
    /// The static world of a (validated) scenario and its free regions.
    pub fn of(scenario: &crate::scenario::Scenario, free: &crate::regions::FreeRegions) -> Self {
        let obstacles = scenario
            .obstacle_polygons()
            .map(|o| o.iter().map(|p| p.vertices().to_vec()).collect())
            .unwrap_or_default();
        let regions = free
            .regions
            .iter()
            .map(|r| {
                r.normals
                    .iter()
                    .copied()
                    .zip(r.offsets.iter().copied())
                    .collect()
            })
            .collect();
        StaticWorld {
            obstacles,
            bounds: scenario.world.bounds,
            d_safe_m: scenario.planner.d_safe_m,
            regions,
        }
    }
}

/// An escape under way: the rigid translation at `velocity` (m/s, world frame) that moves
/// on for `move_s` more seconds and then holds. [`evade`] scores the escape executed last
/// with exactly this continuation, so that a way out it kept is still one after part of
/// it has been executed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Escape {
    /// The common base velocity (m/s).
    pub velocity: Point2,
    /// How long the escape still moves before it holds (s).
    pub move_s: f64,
}

/// The stop that still avoids, as chosen by [`evade`].
#[derive(Debug, Clone, PartialEq)]
pub struct Evasion {
    /// `X^0 .. X^steps`.
    pub states: Vec<Vec<f64>>,
    /// The common base velocity of the translation (m/s, world frame); zero: hold still.
    pub velocity: Point2,
    /// Smallest clearance beyond `d_safe,dyn` of any formation circle to any obstacle
    /// circle over the look-ahead, obstacles at constant velocity and the formation
    /// keeping its velocity (m; negative: the prediction comes closer than
    /// `d_safe,dyn`).
    pub dynamic_slack_m: f64,
    /// The same for holding still: negative where something approaches within the
    /// look-ahead (then an evasion is preferable to executing an old plan's tail).
    pub hold_slack_m: f64,
    /// Smallest clearance beyond `d_safe,dyn` of the chosen motion until one step after
    /// the next replanning, capped at zero (m; zero: it stays clear until then).
    pub next_replanning_slack_m: f64,
    /// The largest slack for ever of any candidate, holding still included (m;
    /// non-negative: a way out exists from `X^0`, some translation within the limits and
    /// the static clearances keeps `d_safe,dyn` from
    /// every predicted obstacle for ever: moving on for up to three execution periods
    /// or until the static world stops it, then holding).
    pub way_out_slack_m: f64,
    /// The same for the chosen motion (m; non-negative: it is a way out).
    pub ever_slack_m: f64,
    /// How long the chosen motion moves before it holds in the continuation that gives
    /// `ever_slack_m` (s; 0 for holding still); its first `steps` steps are `states`.
    pub move_s: f64,
}

impl Evasion {
    /// The escape still under way once `executed_s` (s) of it has been executed: its
    /// velocity and the rest of its motion (`None` once it holds), the `previous` of
    /// the next [`evade`].
    pub fn continuation(&self, executed_s: f64) -> Option<Escape> {
        let move_s = self.move_s - executed_s;
        (self.velocity != [0.0, 0.0] && move_s > 1e-9).then_some(Escape {
            velocity: self.velocity,
            move_s,
        })
    }
}

/// Speeds tried, as fractions of the largest the base velocity box allows per direction.
const EVASION_SPEEDS: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

/// Directions tried (evenly spread).
const EVASION_DIRECTIONS: usize = 24;

/// How far below its threshold the static clearance of an evasion may end (m): rounding
/// only.
const EVASION_STATIC_TOLERANCE_M: f64 = 1e-9;

/// The stop that still avoids: the formation translates rigidly (every base and the
/// object at one velocity `v`, arms and headings held, so the grasp holds exactly and the
/// rate limits are met whenever `v` is in every base's velocity box) for `steps` steps of
/// `tc` (the next replanning follows; the holding still then is what a stop does), `v`
/// judged as held for `hold_s` (`Te`, at least the executed steps). `v = 0`
/// (hold still) where that keeps every circle of the formation `d_safe,dyn` clear of
/// every obstacle predicted at constant velocity over `lookahead_s`; otherwise the
/// candidate (24 directions, 4 speeds up to the velocity box) that keeps every circle's
/// static clearance at least `d_safe` (or not below what it is now, where it is less)
/// over its steps and is best by, first, the smallest predicted clearance beyond
/// `d_safe,dyn` up to one step after its steps (capped at zero: every candidate that
/// stays clear until the next replanning is as good), then whether it is a way out (it
/// keeps `d_safe,dyn` from the obstacles at constant velocity for all time, moving on for
/// one, two or three times `hold_s` or until the static world stops it, then holding:
/// [`Evasion::way_out_slack_m`]), then whether it keeps the base and
/// object circles in the online planner's current `polygon` (not less inside than now:
/// the planner goes on from there), then whether it ends with the whole formation in some
/// free region of `world` (a new global plan can start there), then the smallest
/// clearance over the look-ahead with the velocity held (the escape it starts) for as
/// long as the static clearances let it, the formation then holding. Where
/// nothing approaches but the formation is in no free region (an earlier evasion took it
/// out), the candidates are tried too: the first that brings it back into one within the
/// static clearances wins; so are they where holding still is no way out. A candidate
/// replaces holding still, or an earlier one, only where it gains more than a
/// millimetre. Where no candidate stays clear until the next replanning (a squeeze), a
/// way out, then the one with the largest clearance over the look-ahead, wins instead.
/// The `previous` escape (the one executed last, if
/// any, with the rest of its motion: [`Evasion::continuation`]) is scored with that
/// continuation too, and kept where it is better or scores within a centimetre of the
/// best, so that decisions taken every step do not switch between escapes of nearly
/// equal worth, and a way out under way stays one: the continuations tried are closed
/// under execution, whatever part of a period a decision executes.
/// The distances to the moving obstacles
/// are exact minima over time (both move linearly on each piece), and so are the static
/// ones (segment to polygon distances).
#[allow(clippy::too_many_arguments)]
pub fn evade(
    model: &FormationModel,
    x0: &[f64],
    steps: usize,
    tc: f64,
    obstacles: &[ObstacleEstimate],
    world: &StaticWorld,
    polygon: &[Face],
    d_safe_dyn: f64,
    hold_s: f64,
    lookahead_s: f64,
    previous: Option<Escape>,
) -> Evasion {
    let circles = formation_circles(model, x0);
    // the escape is judged as held for `hold_s` (at least the executed steps): in `rti`
    // mode one step is executed per decision, but a decision good for one step only
    // dithers
    let move_s = (steps as f64 * tc).max(hold_s);
    let horizon = lookahead_s.max(move_s);
    // whether the translated formation still lies in the planner's polygon (convex: the
    // end of a translation decides), so that the online planner can go on from there
    let slack_now = polygon_slack(model, x0, polygon, world.d_safe_m);
    let in_polygon = |v: Point2, move_s: f64| -> bool {
        let end = translated(model, x0, v, move_s);
        polygon_slack(model, &end, polygon, world.d_safe_m) >= slack_now.min(0.0) - 1e-9
    };
    let in_region = |v: Point2, move_s: f64| -> bool {
        let end = translated(model, x0, v, move_s);
        world
            .regions
            .iter()
            .any(|faces| super::polygons::fits(model, &end, faces, world.d_safe_m, false))
    };
    let refs: Vec<&[Point2]> = world.obstacles.iter().map(|o| o.as_slice()).collect();
    let now: Vec<f64> = circles
        .iter()
        .map(|c| point_clearance(c.centre, &refs, world.bounds) - c.radius)
        .collect();
    // how long the escape at `v` may go on before the static world stops it (bisection to
    // a hundredth of the look-ahead; the world's bounds stop every escape): an escape
    // into a corner is worth only its way there
    let diagonal = (world.bounds[2] - world.bounds[0]).hypot(world.bounds[3] - world.bounds[1]);
    let blocked_s = |v: Point2| -> f64 {
        let speed = v[0].hypot(v[1]);
        if speed <= 0.0 {
            return 0.0;
        }
        let cap = diagonal / speed;
        if statically_clear(&circles, &now, v, cap, &refs, world) {
            return cap;
        }
        let (mut lo, mut hi) = (0.0, cap);
        while hi - lo > 0.01 * horizon {
            let mid = 0.5 * (lo + hi);
            if statically_clear(&circles, &now, v, mid, &refs, world) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    // (the slack until the next replanning, capped at zero: any safe one will do; then a
    // way out for ever; then staying in the polygon; then ending in some free region;
    // then the slack over the look-ahead, the escape held at its velocity as far as the
    // static world lets it)
    // `extra`: a further continuation to try, moving on for that long (the rest of an
    // escape under way); `standard`: whether the usual ones are tried (the velocity is
    // statically clear over `move_s`)
    let score_with = |v: Point2, standard: bool, extra: Option<f64>| {
        let blocked = blocked_s(v);
        let far = dynamic_slack(
            &circles,
            v,
            blocked.min(horizon),
            horizon,
            obstacles,
            d_safe_dyn,
        );
        // for ever, the obstacles at constant velocity: the escape moving on for one, two
        // or three periods or until the static world stops it, then holding (each
        // continuation of one of these, a period later, is one of them again)
        let (ever, duration) = if v == [0.0, 0.0] {
            let hold = dynamic_slack(&circles, v, 0.0, f64::INFINITY, obstacles, d_safe_dyn);
            (hold, 0.0)
        } else {
            let usual = [move_s, 2.0 * move_s, 3.0 * move_s]
                .into_iter()
                .filter(|d| *d <= blocked)
                .chain(std::iter::once(blocked.max(move_s)))
                .filter(|_| standard);
            usual
                .chain(extra)
                .map(|d| {
                    let slack = dynamic_slack(&circles, v, d, f64::INFINITY, obstacles, d_safe_dyn);
                    (slack, d)
                })
                .fold(
                    (f64::NEG_INFINITY, move_s),
                    |a, b| if b.0 > a.0 { b } else { a },
                )
        };
        // the motion executed before the next replanning: the continuation's, up to
        // `move_s`
        let moved = duration.min(move_s);
        // a way out keeps clear along its continuation, the next replanning included
        let soon = if ever >= 0.0 {
            0.0
        } else {
            dynamic_slack(&circles, v, moved, move_s + tc, obstacles, d_safe_dyn).min(0.0)
        };
        Score {
            soon,
            in_polygon: in_polygon(v, moved),
            in_region: in_region(v, moved),
            far,
            ever,
            duration,
        }
    };
    let score = |v: Point2| score_with(v, true, None);
    let hold = score([0.0, 0.0]);
    let better = |a: &Score, b: &Score| {
        if a.soon > b.soon + 1e-3 {
            return true;
        }
        a.soon >= b.soon - 1e-12
            && a.rank() >= b.rank()
            && (a.rank() != b.rank() || a.far > b.far + 1e-3)
    };
    let mut best = ([0.0, 0.0], hold);
    // every candidate scored, for the ranking where none stays clear until the next
    // replanning
    let mut scored: Vec<(Point2, Score)> = vec![best];
    if hold.far < 0.0 || hold.ever < 0.0 || !hold.in_region {
        let (lo, hi) = model.config().robot.input_bounds();
        for k in 0..EVASION_DIRECTIONS {
            let a = std::f64::consts::TAU * k as f64 / EVASION_DIRECTIONS as f64;
            let d = [a.cos(), a.sin()];
            // the largest speed along d inside the box [lo, hi] of (vx, vy)
            let reach = |c: usize| {
                if d[c] > 1e-12 {
                    hi[c] / d[c]
                } else if d[c] < -1e-12 {
                    lo[c] / d[c]
                } else {
                    f64::INFINITY
                }
            };
            let top = reach(0).min(reach(1)).max(0.0);
            for f in EVASION_SPEEDS {
                let v = [f * top * d[0], f * top * d[1]];
                if !statically_clear(&circles, &now, v, move_s, &refs, world) {
                    continue;
                }
                let candidate = score(v);
                scored.push((v, candidate));
                if !better(&candidate, &best.1) {
                    continue;
                }
                best = (v, candidate);
            }
        }
    }
    // where nothing stays clear until the next replanning (a squeeze: obstacles close in
    // from several sides), the clearance until then no longer tells the candidates apart
    // (the first approach comes within it for all); the escape then is a way out for ever
    // if there is one, and the one that stays furthest from the obstacles over the whole
    // look-ahead, the velocity held as the static world lets it (the most time and room
    // for the next plans), the polygon and the free regions next
    let squeeze = best.1.soon < 0.0;
    if squeeze {
        let far_better = |a: &Score, b: &Score| {
            let (sa, sb) = (a.ever >= 0.0, b.ever >= 0.0);
            (sa && !sb)
                || (sa == sb
                    && (a.far > b.far + 1e-3
                        || (a.far >= b.far - 1e-3
                            && (a.in_polygon, a.in_region) > (b.in_polygon, b.in_region))))
        };
        let mut escape = scored[0];
        for c in &scored[1..] {
            if far_better(&c.1, &escape.1) {
                escape = *c;
            }
        }
        best = escape;
    }
    // an escape under way is kept while it stays about as good as the best (within a
    // centimetre of clearance): decisions taken every step that switch between escapes
    // of nearly equal worth (two obstacles closing in) go nowhere
    // (its continuation, the rest of its motion, is scored with it: where that is a way
    // out, a way out is kept)
    let mut kept_ever = f64::NEG_INFINITY;
    if let Some(p) = previous.filter(|p| {
        p.velocity != [0.0, 0.0]
            && p.velocity.iter().chain([&p.move_s]).all(|c| c.is_finite())
            && p.move_s > 0.0
    }) {
        let vp = p.velocity;
        let standard = statically_clear(&circles, &now, vp, move_s, &refs, world);
        let rest = statically_clear(&circles, &now, vp, p.move_s.min(move_s), &refs, world)
            .then_some(p.move_s);
        if standard || rest.is_some() {
            let kept = score_with(vp, standard, rest);
            kept_ever = kept.ever;
            let close = |a: f64, b: f64| a >= b - 1e-2;
            let safe = (kept.ever >= 0.0) >= (best.1.ever >= 0.0);
            let as_good = if squeeze {
                (kept.ever >= 0.0 && best.1.ever < 0.0) || (safe && close(kept.far, best.1.far))
            } else {
                better(&kept, &best.1)
                    || (close(kept.soon, best.1.soon)
                        && kept.rank() >= best.1.rank()
                        && close(kept.far, best.1.far))
            };
            if as_good {
                best = (vp, kept);
            }
        }
    }
    let way_out_slack_m = scored.iter().map(|c| c.1.ever).fold(kept_ever, f64::max);
    let (v, chosen) = best;
    let states = (0..=steps)
        .map(|k| translated(model, x0, v, (k as f64 * tc).min(chosen.duration.max(0.0))))
        .collect();
    Evasion {
        states,
        velocity: v,
        dynamic_slack_m: chosen.far,
        hold_slack_m: hold.far,
        next_replanning_slack_m: chosen.soon,
        way_out_slack_m,
        ever_slack_m: chosen.ever,
        move_s: chosen.duration,
    }
}

/// How [`evade`] judges one candidate velocity (m).
#[derive(Debug, Clone, Copy)]
struct Score {
    /// Slack beyond `d_safe,dyn` until one step after the next replanning, capped at 0
    /// (0 for a way out: its continuation keeps clear through then).
    soon: f64,
    /// Whether the base and object circles stay in the planner's polygon.
    in_polygon: bool,
    /// Whether the formation ends in some free region.
    in_region: bool,
    /// Slack over the look-ahead, the escape held as far as the static world lets it.
    far: f64,
    /// Slack for ever of the best continuation (moving on, then holding).
    ever: f64,
    /// How long that continuation moves before it holds (s).
    duration: f64,
}

impl Score {
    /// The order after `soon`: a way out for ever, the polygon, the free regions.
    fn rank(&self) -> (bool, bool, bool) {
        (self.ever >= 0.0, self.in_polygon, self.in_region)
    }
}

/// `x` with the object and every base moved by `v t` (m).
fn translated(model: &FormationModel, x: &[f64], v: Point2, t: f64) -> Vec<f64> {
    let l = model.layout();
    let mut y = x.to_vec();
    for (cx, cy) in
        std::iter::once((l.px(), l.py())).chain((0..model.n_robots()).map(|i| (l.x(i), l.y(i))))
    {
        y[cx] += v[0] * t;
        y[cy] += v[1] * t;
    }
    y
}

/// The smallest slack beyond `d_safe` of the base and object circles of `x` in `polygon`
/// (infinite for an empty polygon).
fn polygon_slack(model: &FormationModel, x: &[f64], polygon: &[Face], d_safe: f64) -> f64 {
    if polygon.is_empty() {
        return f64::INFINITY;
    }
    super::polygons::slack(model, x, polygon, d_safe)
}

/// The base, arm and object circles of `x`.
fn formation_circles(model: &FormationModel, x: &[f64]) -> Vec<Circle> {
    let n = model.n_robots();
    let mut circles = Vec::with_capacity(2 * n + 1);
    for i in 0..n {
        circles.extend(model.base_circle(x, i).ok());
        circles.extend(model.arm_circle(x, i).ok());
    }
    circles.extend(model.object_circle(x).ok());
    circles
}

/// Smallest distance over `t` in `[0, T]` between points moving as `p + v t`: the relative
/// position `r + w t` (m).
fn closest_over(r: Point2, w: Point2, duration: f64) -> f64 {
    let ww = w[0] * w[0] + w[1] * w[1];
    let t = if ww > 0.0 {
        (-(r[0] * w[0] + r[1] * w[1]) / ww).clamp(0.0, duration)
    } else {
        0.0
    };
    (r[0] + w[0] * t).hypot(r[1] + w[1] * t)
}

/// Smallest clearance beyond `d_safe_dyn` of the circles translating at `v` for `move_s`
/// and then holding, to the obstacles at constant velocity, over `[0, horizon]` (m;
/// `horizon >= move_s`).
fn dynamic_slack(
    circles: &[Circle],
    v: Point2,
    move_s: f64,
    horizon: f64,
    obstacles: &[ObstacleEstimate],
    d_safe_dyn: f64,
) -> f64 {
    let mut slack = f64::INFINITY;
    for o in obstacles {
        for c in circles {
            let r0 = [c.centre[0] - o.position[0], c.centre[1] - o.position[1]];
            let moving = closest_over(r0, [v[0] - o.velocity[0], v[1] - o.velocity[1]], move_s);
            let r1 = [
                r0[0] + (v[0] - o.velocity[0]) * move_s,
                r0[1] + (v[1] - o.velocity[1]) * move_s,
            ];
            let holding = closest_over(
                r1,
                [-o.velocity[0], -o.velocity[1]],
                (horizon - move_s).max(0.0),
            );
            slack = slack.min(moving.min(holding) - c.radius - o.radius - d_safe_dyn);
        }
    }
    slack
}

/// Whether every circle translating at `v` for `move_s` keeps its static clearance at
/// least `d_safe`, or at least what it is now (`now`, clearance less radius) where that is
/// less, exactly: a translating centre sweeps a segment, whose distance to a convex
/// obstacle is the smallest over the motion, and its distance to a side of the bounds is
/// smallest at an end.
fn statically_clear(
    circles: &[Circle],
    now: &[f64],
    v: Point2,
    move_s: f64,
    obstacles: &[&[Point2]],
    world: &StaticWorld,
) -> bool {
    let b = world.bounds;
    circles.iter().zip(now).all(|(c, &c0)| {
        let need = world.d_safe_m.min(c0) - EVASION_STATIC_TOLERANCE_M;
        let end = [c.centre[0] + v[0] * move_s, c.centre[1] + v[1] * move_s];
        let walls = |p: Point2| {
            (p[0] - b[0])
                .min(b[2] - p[0])
                .min(p[1] - b[1])
                .min(b[3] - p[1])
        };
        let segment = [c.centre, end];
        walls(c.centre).min(walls(end)) - c.radius >= need
            && obstacles.iter().all(|o| {
                !convex_polygons_intersect(o, &segment)
                    && closest_points(&segment, o).2 - c.radius >= need
            })
    })
}
