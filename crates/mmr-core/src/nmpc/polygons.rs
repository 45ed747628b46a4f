//! Which free polygon constrains each step of a horizon (Eqn. lo3).
//!
//! The global plan gives the sequence of regions its path edges run in
//! (`GlobalPlan::path_regions`); consecutive regions overlap and the plan's nodes sit in
//! their intersections. The planner follows that sequence with its loops cut out
//! ([`chain`]): `R_0, R_1, ..., R_{m-1}`, no polygon twice. Rule, applied at the start of
//! every horizon:
//!
//! 1. **Progress** `j_0`: the furthest index `j >= j_0(previous)` such that the measured
//!    formation `X^0` lies wholly in `R_j` (every base circle and the object circle with
//!    `d_safe`). The scan looks at every later polygon, not only the next: a plan that
//!    moved the formation from `R_j` straight into `R_{j+2}` (the two overlap) leaves it
//!    outside `R_{j+1}`, and a progress that waited for `R_{j+1}` would constrain the
//!    next horizon to `R_j`, which the formation has left.
//! 2. **Per step** `k = 1..=Nh`, from the warm-start prediction `X^k` (the previous
//!    solution shifted by `Te`, or `X^0` held on the first horizon): `j_k = j_{k-1} + 1`
//!    if the predicted formation lies wholly in `R_{j_{k-1}+1}`, or if `k >= k_switch`
//!    and the predicted *object circle* lies in `R_{j_{k-1}+1}` with `d_safe`; otherwise
//!    `j_k = j_{k-1}`; and never below the previous usable plan's region for the same
//!    instant (the warm start is that plan's state there, which met that region: a
//!    horizon never takes back a switch its warm start has made). `k_switch` is `Te / Tc`
//!    (the steps executed per horizon) in
//!    `converged` mode and `N_h` (the last step) in `rti` mode
//!    ([`NmpcSettings::switch_step`](super::NmpcSettings::switch_step)).
//! 3. **Hold back**: a horizon solved to convergence (every `converged` horizon; in `rti`
//!    mode the one that first reaches a further region) whose solve fails (neither
//!    converged nor feasible) while it asks for a region the previous plan did not have
//!    at that instant is solved once more with every step's region capped at the previous
//!    plan's (and its warm start without the transition shape); the new regions come back
//!    at the next horizon, from a formation further along
//!    ([`HorizonSolution::switches_held`](super::HorizonSolution::switches_held)). In
//!    `rti` mode the next `Te` of horizons then keep the previous plan's regions, so a
//!    switch that cannot be made yet costs one failing full solve per `Te`, not one per
//!    `Tc` (with rule 4 and without this, scaling/n2 held back 59 horizons in a row).
//! 4. **Lag** (`rti` mode): where the last step `N_h` of a horizon has had the region `R_j`
//!    while the reference object circle at that step lay outside `R_j` ([`behind`]) for
//!    more than `Te` (that many consecutive rti horizons), the last step gets `R_{j+1}`,
//!    at most once per `Te` (a solve that fails there is held back by rule 3).
//!    rti's object-circle test is on the last step only,
//!    and a formation that presses against the side of `R_j` nearest the reference never
//!    has its predicted object circle in `R_{j+1}`: without the rule the team waited in
//!    front of the pillar of `scaling/open_n2.yaml` and `open_n3.yaml` until the time
//!    limit. The condition must last `Te` so that the rule acts on a team that stays
//!    behind, not on one that is just approaching a door: acting at once (measured before
//!    the rti cooldown of rule 3 existed), rti on scaling/n6 and n10 asked for the next
//!    door polygon too early and held back 56 and 54 switches instead of 10 and 17. `converged` mode does not need the rule (its
//!    object-circle test runs from step `Te / Tc` on); acting at once there, case 1 held
//!    back 9 switches instead of 5 and reached the goal 8 s later.
//!
//! The first condition keeps the warm start feasible whenever the formation already fits;
//! the second lets the planner ask for the next region only beyond the part that will be
//! executed, so the solver has at least `Th - Te` seconds to reshape the formation (turn
//! the arms to pass a door) and a failed solve never leaves an unreachable constraint in
//! the executed part. In `rti` mode, where one iteration per `Tc` must keep the first
//! steps feasible, the next region's rows enter only at the last step and come closer
//! only through the first condition; the horizon where they first enter is solved to
//! convergence, with the transition warm start, because single iterations cannot reshape
//! the formation (scaling/n6 waited at door A until the time limit). Indices never
//! decrease along the horizon or between horizons, so a formation that lags the reference
//! keeps its current polygon, and one that leads gets the next polygon as soon as it fits.
//! In `rti` mode `d_safe` here includes the static back-off (`nmpc.rti_backoff_m`).
//!
//! Why cut loops: the global planner detours through a neighbouring polygon where the
//! straight interpolation between two nodes of one polygon would swing a base out of it
//! (case 1: `3 -> 5 -> 3`). Following the detour would make the NMPC fit the whole
//! formation into the detour's polygon for no reason; it shapes the formation itself.
//! With the detours kept, rti on scaling/n2 (with its clearance back-off) never fitted the
//! formation back into the polygon it had left and stopped short of the goal.

use super::problem::Face;
use crate::formation::FormationModel;

/// Tolerance of the containment tests (m).
pub const FIT_TOLERANCE_M: f64 = 1e-6;

/// Whether every base circle and the object circle of `x` lie in the polygon with
/// `d_safe` (`object_only`: the object circle only).
pub fn fits(
    model: &FormationModel,
    x: &[f64],
    faces: &[Face],
    d_safe: f64,
    object_only: bool,
) -> bool {
    x.len() >= model.layout().len()
        && circle_slack(model, x, faces, d_safe, object_only) >= -FIT_TOLERANCE_M
}

/// The smallest clearance beyond `d_safe` of the object circle and (unless `object_only`)
/// every base circle of `x` to the polygon's faces (m; negative where a circle is closer).
fn circle_slack(
    model: &FormationModel,
    x: &[f64],
    faces: &[Face],
    d_safe: f64,
    object_only: bool,
) -> f64 {
    let l = model.layout();
    let of = |c: [f64; 2], r: f64| circle_clearance(c, r, faces, d_safe);
    let object = of([x[l.px()], x[l.py()]], model.r_obj());
    if object_only {
        return object;
    }
    (0..model.n_robots())
        .map(|i| of([x[l.x(i)], x[l.y(i)]], model.r_base()))
        .fold(object, f64::min)
}

/// The polygon chain the planner follows: indices into the path's region sequence
/// (`GlobalPlan::path_regions`) with every loop cut out. A path that leaves a polygon and
/// comes back to it (`[.., P, Q, P, ..]`, the global planner's detour around an edge whose
/// interpolated formation leaves `P`) keeps only the later occurrence of `P`, so the NMPC
/// never has to fit the whole formation into the detour's polygon: it shapes the formation
/// itself. The node between consecutive entries `a < b` is the path node after edge `a`,
/// which lies in both polygons.
pub fn chain(path_regions: &[usize]) -> Vec<usize> {
    let mut chain: Vec<usize> = Vec::with_capacity(path_regions.len());
    for (j, &r) in path_regions.iter().enumerate() {
        if let Some(pos) = chain.iter().position(|&i| path_regions[i] == r) {
            chain.truncate(pos);
        }
        chain.push(j);
    }
    chain
}

/// The smallest slack of the circles of `x` (every base circle and the object circle)
/// in the polygon beyond `d_safe` (m; negative where a circle is closer).
pub fn slack(model: &FormationModel, x: &[f64], faces: &[Face], d_safe: f64) -> f64 {
    circle_slack(model, x, faces, d_safe, false)
}

/// Step 1 of the rule: the new progress index, the furthest chain index at or after
/// `current` whose polygon holds the whole formation `x0` (`current` if none does).
pub fn progress(
    model: &FormationModel,
    x0: &[f64],
    regions: &[Vec<Face>],
    current: usize,
    d_safe: f64,
) -> usize {
    let j = current.min(regions.len().saturating_sub(1));
    (j + 1..regions.len())
        .rev()
        .find(|&k| fits(model, x0, &regions[k], d_safe, false))
        .unwrap_or(j)
}

/// The faces constraining each step `1..=Nh` for the chain indices `assigned` (`start`:
/// the index of `X^0`'s polygon, the progress): a step whose index is one more than the
/// step before it (or than `start`) gets the intersection of both polygons (`joins`),
/// every other step its own polygon.
///
/// **Why.** A step's constraints hold at the step, and the first-order model moves every
/// circle centre on a segment between two steps. Where both ends of a segment are in one
/// convex polygon (with `d_safe`), so is the whole segment: with every switching step in
/// the intersection, each segment has both ends in the polygon of its later step, and the
/// circles keep `d_safe` at every instant, not only at the steps. Without it, the circles
/// of a step in the next polygon and of the step before in the current one could cut the
/// corner between them (2 mm inside `d_safe` on `mmr world 150075`, converged mode).
///
/// The planner gives the joins in `converged` mode only. In `rti` mode a new polygon
/// enters at the last step from the object circle alone, and the full solve there must
/// then bring the whole formation into the intersection 6 s ahead: on `mmr world 160435`
/// (rti) that solve failed at every try, every switch was held back and the team timed
/// out 3.3 m from the goal, where it reaches the goal without the joins. So in `rti` mode
/// the circles keep `d_safe` at the steps only. In `converged` mode a horizon whose
/// joined switching step no plan can meet is solved again without the joins and kept
/// where [`switch_segments_clear`] passes.
pub fn step_faces<'a>(
    regions: &'a [Vec<Face>],
    joins: &'a [Vec<Face>],
    start: usize,
    assigned: &[usize],
) -> Vec<&'a [Face]> {
    let mut before = start;
    assigned
        .iter()
        .map(|&j| {
            let faces = match j.checked_sub(1) {
                Some(m) if m == before && m < joins.len() => &joins[m],
                _ => &regions[j],
            };
            before = j;
            faces.as_slice()
        })
        .collect()
}

/// Whether [`step_faces`] holds any step of `assigned` to a join (a switch to the next
/// polygon with its join given).
pub fn has_join(joins: &[Vec<Face>], start: usize, assigned: &[usize]) -> bool {
    let mut before = start;
    assigned.iter().any(|&j| {
        let switch = j == before + 1 && before < joins.len();
        before = j;
        switch
    })
}

/// The faces of the intersection of two regions that carry one of its edges (the other
/// faces of the two are redundant there); both regions' faces where they do not overlap.
pub fn join_faces(a: &crate::regions::FreeRegion, b: &crate::regions::FreeRegion) -> Vec<Face> {
    let poly = crate::regions::intersection_vertices(a, b);
    let all = a.half_planes().chain(b.half_planes());
    if poly.len() < 3 {
        return all.map(|h| (h.normal, h.offset)).collect();
    }
    all.filter(|h| {
        poly.iter()
            .filter(|&&v| h.violation(v).abs() <= 1e-9)
            .count()
            >= 2
    })
    .map(|h| (h.normal, h.offset))
    .collect()
}

/// Step 2 of the rule: the region index of each step `1..=Nh` from the predictions.
pub fn assign(
    model: &FormationModel,
    predicted: &[Vec<f64>],
    regions: &[Vec<Face>],
    start: usize,
    k_switch: usize,
    d_safe: f64,
) -> Vec<usize> {
    let mut j = start;
    let mut out = Vec::with_capacity(predicted.len());
    for (idx, x) in predicted.iter().enumerate() {
        let k = idx + 1;
        if j + 1 < regions.len() {
            let next = &regions[j + 1];
            if fits(model, x, next, d_safe, false)
                || (k >= k_switch && fits(model, x, next, d_safe, true))
            {
                j += 1;
            }
        }
        out.push(j);
    }
    out
}

/// The condition of step 4: the last step's region `last` has a successor, and the
/// reference object circle at the last step (centre `reference_last`) is not in it.
pub fn behind(
    model: &FormationModel,
    regions: &[Vec<Face>],
    last: usize,
    reference_last: [f64; 2],
    d_safe: f64,
) -> bool {
    last + 1 < regions.len() && !object_circle_fits(model, reference_last, &regions[last], d_safe)
}

/// Whether the object circle centred at `p` lies in the polygon with `d_safe`.
pub fn object_circle_fits(
    model: &FormationModel,
    p: [f64; 2],
    faces: &[Face],
    d_safe: f64,
) -> bool {
    circle_clearance(p, model.r_obj(), faces, d_safe) >= -FIT_TOLERANCE_M
}

/// Clearance beyond `d_safe` of the circle (centre `c`, radius `r`) to the polygon's
/// faces (m; negative where it is closer, or outside).
/// Whether every circle keeps `d_safe` at every instant of the segments the first-order
/// model moves it on across each switch of `assigned` (steps `1..=Nh`, `start` the index
/// of `X^0`'s polygon, `states` the plan's `X^0..X^Nh`), in a plan whose steps were each
/// held to their own polygon only.
///
/// A circle of radius `r` whose centre lies in a free polygon shrunk by `r + d_safe`
/// keeps `d_safe` from every obstacle, and so does every centre of a segment that the
/// two polygons of a switch cover together: the check clips the segment against both
/// shrunk polygons and asks whether the two parameter intervals cover `[0, 1]`. Exact
/// for convex polygons; what [`step_faces`]' joins enforce by construction, checked on a
/// plan solved without them.
pub fn switch_segments_clear(
    model: &FormationModel,
    regions: &[Vec<Face>],
    start: usize,
    assigned: &[usize],
    states: &[Vec<f64>],
    d_safe: f64,
) -> bool {
    let l = model.layout();
    let circles = |x: &[f64]| {
        std::iter::once(([x[l.px()], x[l.py()]], model.r_obj()))
            .chain((0..model.n_robots()).map(move |i| ([x[l.x(i)], x[l.y(i)]], model.r_base())))
            .collect::<Vec<_>>()
    };
    let mut before = start;
    for (k, &j) in assigned.iter().enumerate() {
        let (from, to) = (before, j);
        before = j;
        if from == to {
            continue;
        }
        let (Some(a), Some(b), Some(pa), Some(pb)) = (
            states.get(k),
            states.get(k + 1),
            regions.get(from),
            regions.get(to),
        ) else {
            return false;
        };
        if a.len() < l.len() || b.len() < l.len() {
            return false;
        }
        for ((ca, r), (cb, _)) in circles(a).into_iter().zip(circles(b)) {
            if !segment_covered(ca, cb, pa, pb, r + d_safe - FIT_TOLERANCE_M) {
                return false;
            }
        }
    }
    true
}

/// Whether every point of the segment `a -> b` lies in the polygon `pa` or the polygon
/// `pb`, each shrunk by `clearance` (m).
fn segment_covered(a: [f64; 2], b: [f64; 2], pa: &[Face], pb: &[Face], clearance: f64) -> bool {
    intervals_cover_unit(
        segment_interval(a, b, pa, clearance),
        segment_interval(a, b, pb, clearance),
    )
}

/// The parameters `t` in `[0, 1]` (an interval, or `None`) at which `a + t (b - a)` lies
/// in the polygon `faces` shrunk by `clearance` (m).
fn segment_interval(
    a: [f64; 2],
    b: [f64; 2],
    faces: &[Face],
    clearance: f64,
) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for (n, o) in faces {
        let s0 = n[0] * a[0] + n[1] * a[1] - (o - clearance);
        let ds = n[0] * (b[0] - a[0]) + n[1] * (b[1] - a[1]);
        if ds > 0.0 {
            hi = hi.min(-s0 / ds);
        } else if ds < 0.0 {
            lo = lo.max(-s0 / ds);
        } else if s0 > 0.0 {
            return None;
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Whether two sub-intervals of `[0, 1]` together cover all of it.
fn intervals_cover_unit(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> bool {
    let whole = |i: (f64, f64)| i.0 <= 0.0 && i.1 >= 1.0;
    match (a, b) {
        (Some(a), Some(b)) => {
            whole(a)
                || whole(b)
                || (a.0 <= 0.0 && b.1 >= 1.0 && b.0 <= a.1)
                || (b.0 <= 0.0 && a.1 >= 1.0 && a.0 <= b.1)
        }
        (Some(i), None) | (None, Some(i)) => whole(i),
        (None, None) => false,
    }
}

fn circle_clearance(c: [f64; 2], r: f64, faces: &[Face], d_safe: f64) -> f64 {
    faces
        .iter()
        .map(|(a, b)| b - r - d_safe - a[0] * c[0] - a[1] * c[1])
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::TeamConfig;

    #[test]
    fn chain_cuts_every_loop_and_keeps_the_later_occurrence() {
        // case 1's path: a detour 3 -> 5 -> 3 before door B
        assert_eq!(chain(&[6, 3, 5, 3, 4, 7]), vec![0, 3, 4, 5]);
        // scaling/n2: two detours between the same pair
        assert_eq!(chain(&[6, 3, 4, 3, 4, 7]), vec![0, 3, 4, 5]);
        // a loop through two polygons, and a path without loops
        assert_eq!(chain(&[1, 2, 3, 1, 4]), vec![3, 4]);
        assert_eq!(chain(&[1, 2, 3]), vec![0, 1, 2]);
        assert_eq!(chain(&[]), Vec::<usize>::new());
        // consecutive entries are path edges a < b whose node after a joins both polygons:
        // path_regions[a + 1] is the polygon of b
        let path = [6, 3, 5, 3, 4, 3, 7];
        let c = chain(&path);
        for w in c.windows(2) {
            assert!(w[0] < w[1]);
            assert_eq!(path[w[0] + 1], path[w[1]], "chain {c:?}");
        }
        let polygons: Vec<usize> = c.iter().map(|&j| path[j]).collect();
        let mut unique = polygons.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(
            unique.len(),
            polygons.len(),
            "a polygon repeats in {polygons:?}"
        );
    }

    fn region_of(vertices: Vec<[f64; 2]>) -> crate::regions::FreeRegion {
        let n = vertices.len();
        let (mut normals, mut offsets) = (Vec::new(), Vec::new());
        for i in 0..n {
            let (a, b) = (vertices[i], vertices[(i + 1) % n]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            let nrm = [(b[1] - a[1]) / len, -(b[0] - a[0]) / len];
            normals.push(nrm);
            offsets.push(nrm[0] * a[0] + nrm[1] * a[1]);
        }
        crate::regions::FreeRegion {
            seed: vertices[0],
            kind: crate::regions::SeedKind::Random,
            normals,
            offsets,
            area_m2: crate::geometry::polygon::signed_area(&vertices),
            vertices,
            ellipse: crate::regions::iris::Ellipse::circle([0.0, 0.0], 1.0),
            iterations: 1,
        }
    }

    fn inside(faces: &[Face], p: [f64; 2]) -> bool {
        faces
            .iter()
            .all(|(a, b)| a[0] * p[0] + a[1] * p[1] <= b + 1e-12)
    }

    /// The join's faces admit exactly the points of both polygons (a square and a tilted
    /// triangle, sampled on a grid), and a step that switches gets them: then the step
    /// before it and the step itself are both in the later step's polygon, so the segment
    /// between them is (convexity).
    #[test]
    fn a_switching_step_is_held_to_the_intersection_of_both_polygons() {
        let a = region_of(vec![[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]);
        let b = region_of(vec![[3.0, -1.0], [9.0, 1.0], [2.5, 5.0]]);
        let join = join_faces(&a, &b);
        assert!(
            join.len() < a.normals.len() + b.normals.len(),
            "redundant faces kept"
        );
        let faces = |r: &crate::regions::FreeRegion| -> Vec<Face> {
            r.normals
                .iter()
                .copied()
                .zip(r.offsets.iter().copied())
                .collect()
        };
        let (fa, fb) = (faces(&a), faces(&b));
        for i in 0..=100 {
            for j in 0..=100 {
                let p = [-1.0 + 0.1 * i as f64, -2.0 + 0.08 * j as f64];
                assert_eq!(inside(&join, p), inside(&fa, p) && inside(&fb, p), "{p:?}");
            }
        }
        let regions = vec![fa.clone(), fb.clone()];
        let joins = vec![join.clone()];
        // from X^0's polygon 0: steps 1-2 in 0, step 3 switches, steps 4-5 in 1
        let steps = step_faces(&regions, &joins, 0, &[0, 0, 1, 1, 1]);
        assert_eq!(steps[0], fa.as_slice());
        assert_eq!(steps[1], fa.as_slice());
        assert_eq!(steps[2], join.as_slice());
        assert_eq!(steps[3], fb.as_slice());
        // a switch at the first step: X^0 is in polygon 0, so step 1 joins both
        let steps = step_faces(&regions, &joins, 0, &[1, 1]);
        assert_eq!(steps[0], join.as_slice());
        assert_eq!(steps[1], fb.as_slice());
        // already past the switch at X^0: no join
        let steps = step_faces(&regions, &joins, 1, &[1, 1]);
        assert_eq!(steps[0], fb.as_slice());
    }

    /// The segment test of [`switch_segments_clear`] against dense sampling: random
    /// segments with one end in each arm of an L of two overlapping boxes (shrunk by the
    /// clearance), some straight through the overlap, some cutting the inner corner.
    #[test]
    fn a_segment_is_covered_exactly_when_every_point_of_it_is_in_one_of_the_polygons() {
        let boxed = |x0: f64, x1: f64, y0: f64, y1: f64| -> Vec<Face> {
            vec![
                ([1.0, 0.0], x1),
                ([-1.0, 0.0], -x0),
                ([0.0, 1.0], y1),
                ([0.0, -1.0], -y0),
            ]
        };
        let (pa, pb) = (boxed(0.0, 4.0, 0.0, 1.0), boxed(3.0, 4.0, 0.0, 4.0));
        let c = 0.2;
        let mut seed = 7_u64;
        let mut uniform = |lo: f64, hi: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((seed >> 11) as f64 / (1_u64 << 53) as f64)
        };
        let (mut covered, mut cut) = (0, 0);
        for _ in 0..2000 {
            let a = [uniform(0.2, 3.8), uniform(0.2, 0.8)];
            let b = [uniform(3.2, 3.8), uniform(0.2, 3.8)];
            let sampled = (0..=2000).all(|i| {
                let t = i as f64 / 2000.0;
                let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                circle_clearance(p, 0.0, &pa, c) >= -1e-9
                    || circle_clearance(p, 0.0, &pb, c) >= -1e-9
            });
            let exact = segment_covered(a, b, &pa, &pb, c);
            assert!(
                sampled || !exact,
                "{a:?} -> {b:?} passes but leaves both polygons"
            );
            if exact {
                covered += 1;
            } else {
                // both ends are inside, so the gap lies between the two intervals: its
                // midpoint is outside both polygons (sampling may step over a short gap)
                let (Some((_, ha)), Some((lb, _))) = (
                    segment_interval(a, b, &pa, c),
                    segment_interval(a, b, &pb, c),
                ) else {
                    panic!("{a:?} -> {b:?}: an end outside its polygon");
                };
                let t = 0.5 * (ha + lb);
                let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                assert!(
                    circle_clearance(p, 0.0, &pa, c) < 0.0
                        && circle_clearance(p, 0.0, &pb, c) < 0.0,
                    "{a:?} -> {b:?} fails but {p:?} is inside"
                );
                cut += 1;
            }
        }
        assert!(covered > 200 && cut > 200, "{covered} covered, {cut} cut");
    }

    /// Rule 4's condition: the reference object circle has left the last step's region,
    /// and a region follows it.
    #[test]
    fn behind_when_the_reference_circle_has_left_the_last_region() {
        let model = FormationModel::new(&TeamConfig::hardware()).unwrap();
        let boxed = |x0: f64, x1: f64| -> Vec<Face> {
            vec![
                ([1.0, 0.0], x1),
                ([-1.0, 0.0], -x0),
                ([0.0, 1.0], 4.0),
                ([0.0, -1.0], 0.0),
            ]
        };
        let regions = vec![boxed(0.0, 4.0), boxed(3.0, 8.0)];
        let d_safe = 0.05;
        let edge = 4.0 - model.r_obj() - d_safe;
        assert!(!behind(&model, &regions, 0, [3.0, 2.0], d_safe));
        assert!(!behind(&model, &regions, 0, [edge - 1e-3, 2.0], d_safe));
        assert!(behind(&model, &regions, 0, [edge + 1e-3, 2.0], d_safe));
        assert!(behind(&model, &regions, 0, [6.0, 2.0], d_safe));
        // no region after the last one
        assert!(!behind(&model, &regions, 1, [20.0, 2.0], d_safe));
        assert!(!behind(&model, &regions[..1], 0, [6.0, 2.0], d_safe));
    }

    #[test]
    fn slack_is_the_smallest_circle_clearance_beyond_d_safe() {
        let model = FormationModel::new(&TeamConfig::hardware()).unwrap();
        let arms = vec![[0.0, 0.2, 0.0]; model.n_robots()];
        let x = model
            .formation_from_object_pose([2.0, 2.0, 0.0], &arms)
            .unwrap();
        let l = model.layout();
        // a box [0, 4] x [0, 4]: the slack is the nearest circle's distance to a side
        let faces: Vec<Face> = vec![
            ([1.0, 0.0], 4.0),
            ([-1.0, 0.0], 0.0),
            ([0.0, 1.0], 4.0),
            ([0.0, -1.0], 0.0),
        ];
        let d_safe = 0.05;
        let mut expected = f64::INFINITY;
        let mut circles = vec![([x[l.px()], x[l.py()]], model.r_obj())];
        circles.extend((0..model.n_robots()).map(|i| ([x[l.x(i)], x[l.y(i)]], model.r_base())));
        for (c, r) in circles {
            for v in [c[0], 4.0 - c[0], c[1], 4.0 - c[1]] {
                expected = expected.min(v - r - d_safe);
            }
        }
        let s = slack(&model, &x, &faces, d_safe);
        assert!((s - expected).abs() < 1e-12, "{s} vs {expected}");
        assert!(
            fits(&model, &x, &faces, d_safe + s - 1e-9, false)
                && !fits(&model, &x, &faces, d_safe + s + 1e-5, false)
        );
    }
}
