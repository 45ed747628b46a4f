//! Convex-cone self-collision limits ("Self Collision Avoidance", Eqns. convexcone and
//! SCAextremum) and the object-overlap lower bound on q2.
//!
//! # Cones
//! The plane around the object is divided into `n` convex cones `K(E_i, p)` with apex at
//! the object CoM `p`. Cone `i` is bounded by the unit vectors `a_i` (clockwise side) and
//! `a_{i+1}` (counter-clockwise side); we take `a_i` as the bisector of the directions of
//! grasps `i-1` and `i` (for equispaced grasps exactly the paper's split into equal cones).
//! `E_i = [a_{i+1}^perp; -a_i^perp]` (`perp` = rotation by +90 deg) and
//! `K(E_i, p) = {x : E_i (x - p) <= 0}`. For `n = 2` with opposite grasps each cone is a
//! half-plane. Grasps must be CCW ordered with angular gaps `<= pi` so every cone is convex.
//!
//! # q3 limits (Eqn. SCAextremum, generalised)
//! Because `q_i1` is free the base may have any heading about its mount, so its footprint
//! is bounded by the disk of radius `r_v` (furthest footprint vertex from the mount,
//! plus the team's `self_collision_margin_m`) centred at `p_i`. In the object frame the
//! base centre is `c = r_i + q2 d(q3)` with `d(q3) = [cos(gamma_i - q3), sin(gamma_i - q3)]`.
//! For a bounding line with inward unit normal `n_j` the disk stays inside iff
//! `n_j . r_i + q2 cos(gamma_i - q3 - nu_j) >= r_v`, i.e.
//! `|gamma_i - q3 - nu_j| <= acos(k_j)` with `k_j = (r_v - n_j . r_i) / q2`.
//! For a radial `gamma_i`, `n_j . r_i = |r_i| sin(beta)` and the upper end of the
//! clockwise line's interval is exactly the paper's
//! `alpha_bar = pi/2 + beta_i1 - acos((|r_i| sin beta_i1 - r_v) / q2)`, likewise
//! `alpha_under` from `beta_i2`.
//!
//! **Soundness over the q2 range.** The paper evaluates the formula at `q2max`. That is
//! the binding value only if `|r_i| sin(beta) >= r_v` (the grasp point is further than
//! `r_v` from the cone side). Otherwise (`k_j > 0`, e.g. the default pentagon:
//! `0.30 sin 36 deg = 0.176 < r_v = 0.192`) the bound *tightens* as `q2` decreases, so
//! the paper's limits are unsafe for short reaches. We take the conservative bound over
//! the whole admissible range `[q2_lo, q2max]`: `k_j* = max(k_j(q2_lo), k_j(q2max))`.
//!
//! # q2 lower bound (object overlap)
//! The cone keeps bases apart but not off the object. For each admissible `q3` the
//! distance from `c(q2, q3)` to the (convex) object polygon is non-decreasing in `q2`
//! (convex in `q2` and zero at the grasp point, which lies on the object), so there is a
//! smallest `t*(q3)` with `dist >= r_v`. The bound is `q2_lo = max_{q3 in I} t*(q3)`,
//! evaluated on a grid of `q3` with the radius inflated by `q2max * (grid step) / 2`,
//! which makes the sampled bound rigorous between grid points.
//!
//! # Choice of the admissible box
//! The cone interval `I_cone(s)` for `q2 in [s, q2max]` widens with `s` when a side
//! has `|r_i| sin(beta) < r_v`, and the object bound couples `s` and the q3 range. For a
//! candidate `s` the q3 range is `I(s) = I_cone(s)` intersected with the connected set of
//! `q3` (around the radial direction) whose `t*(q3) <= s`. We scan `s` over
//! `[q2min, q2max]` (plus a bisection of the smallest feasible `s`) and keep the `s`
//! maximising the box area `(q2max - s) * |I(s)|`. Every `(q2, q3)` in
//! `[s, q2max] x I(s)` (and any `q1`) keeps the base disk inside its cone and off the
//! object, hence no base/base and no base/object overlap.
//!
//! # When the limits are empty
//! If `k_j* > 1` the base disk cannot be inside the cone at any `q3` (the cone is too
//! narrow for `r_v` at that reach); if no `s` works, the team is infeasible. Both give
//! [`FormationError::SelfCollisionInfeasible`] naming the robot, robot count and sizes.
//! With the default robot (`r_v = 0.192` m, `q2 <= 0.220` m) and regular polygons of
//! circumradius 0.30 m the box is empty for `n >= 9` and nearly degenerate for `n = 8`
//! (q3 within +-0.018 rad): a cone of half-angle `pi/n` must hold a 0.192 m disk at most
//! 0.52 m from the apex. See `tests/formation_cone.rs` for the table of limits.

use std::f64::consts::{PI, TAU};

use super::config::{Limits, TeamConfig};
use super::error::FormationError;
use super::geometry::{self, rot};

/// `v` rotated by +90 degrees.
pub fn perp(v: [f64; 2]) -> [f64; 2] {
    [-v[1], v[0]]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// A convex cone `K(E_i, p)` with apex at the object CoM, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    /// Unit vector `a_i` of the clockwise boundary ray.
    pub a_cw: [f64; 2],
    /// Unit vector `a_{i+1}` of the counter-clockwise boundary ray.
    pub a_ccw: [f64; 2],
}

impl Cone {
    /// The affine matrix `E_i = [a_{i+1}^perp; -a_i^perp]` (rows) of Eqn. convexcone.
    pub fn e_matrix(&self) -> [[f64; 2]; 2] {
        let p1 = perp(self.a_ccw);
        let p0 = perp(self.a_cw);
        [p1, [-p0[0], -p0[1]]]
    }

    /// The cone rotated into the world frame for object yaw `psi` (rad).
    pub fn rotated(&self, psi: f64) -> Cone {
        Cone {
            a_cw: rot(psi, self.a_cw),
            a_ccw: rot(psi, self.a_ccw),
        }
    }

    /// `E_i (x - apex)` (m); `x` is inside the cone iff both entries are `<= 0`.
    pub fn eval(&self, apex: [f64; 2], x: [f64; 2]) -> [f64; 2] {
        let e = self.e_matrix();
        let d = [x[0] - apex[0], x[1] - apex[1]];
        [dot(e[0], d), dot(e[1], d)]
    }
}

/// Per-robot result of the self-collision analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct SelfCollisionLimits {
    /// The robot's cone in the object frame (`None` for a single robot).
    pub cone: Option<Cone>,
    /// `beta_i1`: angle between `^o r_i` and `a_i` (rad).
    pub beta1: f64,
    /// `beta_i2`: angle between `^o r_i` and `a_{i+1}` (rad).
    pub beta2: f64,
    /// The paper's `alpha_bar_i` evaluated literally at `q2max` (rad), `None` when the
    /// `acos` argument is outside `[-1, 1]` or for a single robot.
    pub paper_alpha_bar: Option<f64>,
    /// The paper's `alpha_under_i` evaluated literally at `q2max` (rad).
    pub paper_alpha_under: Option<f64>,
    /// Cone-only q3 interval `[alpha_under_i, alpha_bar_i]` (rad), conservative over the
    /// admissible q2 range (infinite ends where a side never binds).
    pub cone_q3: Limits,
    /// Smallest q2 (m) keeping the base off the object over the final q3 range.
    pub q2_object_min: f64,
    /// Final admissible q2 `[max(q2min, q2_lo), q2max]` (m).
    pub q2: Limits,
    /// Final admissible q3 `[max(q3min, alpha_under), min(q3max, alpha_bar)]` (rad).
    pub q3: Limits,
}

/// Number of q3 grid points for the object-overlap bound.
const GRID: usize = 4096;

struct Line {
    n: [f64; 2],
    nu: f64,
}

/// Computes the cones (object frame) of a validated team. `None` entries for `n = 1`.
pub fn cones(team: &TeamConfig) -> Result<Vec<Option<Cone>>, FormationError> {
    let (dirs, gaps) = geometry::grasp_gaps(&team.object.grasps)?;
    let n = dirs.len();
    if n < 2 {
        return Ok(vec![None; n]);
    }
    Ok((0..n)
        .map(|i| {
            let gprev = gaps[(i + n - 1) % n];
            let a = dirs[i] - 0.5 * gprev;
            let b = dirs[i] + 0.5 * gaps[i];
            Some(Cone {
                a_cw: [a.cos(), a.sin()],
                a_ccw: [b.cos(), b.sin()],
            })
        })
        .collect())
}

/// Intersects a list of disjoint intervals with the periodic arc `[m - w, m + w] + 2 pi k`.
fn intersect_arc(pieces: &[(f64, f64)], m: f64, w: f64) -> Vec<(f64, f64)> {
    if w >= PI {
        return pieces.to_vec();
    }
    let mut out = Vec::new();
    for &(a, b) in pieces {
        let k0 = ((a - (m + w)) / TAU).floor() as i64;
        let k1 = ((b - (m - w)) / TAU).ceil() as i64;
        for k in k0..=k1 {
            let lo = (m - w + TAU * k as f64).max(a);
            let hi = (m + w + TAU * k as f64).min(b);
            if lo <= hi {
                out.push((lo, hi));
            }
        }
    }
    out
}

/// Picks the piece containing `pref` (or nearest to it, preferring wider pieces).
fn pick(pieces: &[(f64, f64)], pref: f64) -> Option<(f64, f64)> {
    pieces.iter().copied().min_by(|x, y| {
        let dx = if pref < x.0 {
            x.0 - pref
        } else if pref > x.1 {
            pref - x.1
        } else {
            0.0
        };
        let dy = if pref < y.0 {
            y.0 - pref
        } else if pref > y.1 {
            pref - y.1
        } else {
            0.0
        };
        dx.total_cmp(&dy).then((y.1 - y.0).total_cmp(&(x.1 - x.0)))
    })
}

/// Self-collision limits of every robot of a validated team (see module docs).
pub fn self_collision_limits(
    team: &TeamConfig,
) -> Result<Vec<SelfCollisionLimits>, FormationError> {
    team.validate()?;
    let robot = &team.robot;
    let n = team.n_robots();
    let obj = geometry::ccw(&team.object.vertices);
    let r_v_raw = geometry::max_norm(&robot.footprint);
    let r_v = r_v_raw + team.self_collision_margin_m;
    let (q2min, q2max) = (robot.q2.lower, robot.q2.upper);
    let (dirs, gaps) = geometry::grasp_gaps(&team.object.grasps)?;
    let cones = cones(team)?;
    let err = |i: usize, reason: String| FormationError::SelfCollisionInfeasible {
        robot: i,
        n_robots: n,
        object_radius: geometry::max_norm(&team.object.vertices),
        r_v: r_v_raw,
        q2_min: q2min,
        q2_max: q2max,
        reason,
    };
    let (plo, phi) = (robot.q3.lower, robot.q3.upper);
    let step = (phi - plo) / (GRID as f64 - 1.0);
    let infl = 0.5 * q2max * step;

    let mut out: Vec<SelfCollisionLimits> = Vec::with_capacity(n);
    // The limits depend only on the robot's situation seen from its grasp direction: robots
    // whose situation is a rotation of an earlier one's (every robot of a regular polygon)
    // reuse its result instead of recomputing the grid.
    let mut memo: Vec<(Vec<i64>, usize)> = Vec::new();
    for (i, g) in team.object.grasps.iter().enumerate() {
        let r = g.point;
        let gamma = g.angle;
        let rn = r[0].hypot(r[1]);
        let key = situation_key(&obj, r, gamma, dirs[i], cones[i].as_ref(), rn);
        if let Some(&(_, j)) = memo.iter().find(|(k, _)| *k == key) {
            let mut copy = out[j].clone();
            copy.cone = cones[i];
            out.push(copy);
            continue;
        }
        memo.push((key, i));
        // Preferred q3: base radially outward of its grasp.
        let q3_radial = geometry_wrap_near(gamma - dirs[i], 0.5 * (plo + phi));
        let (beta1, beta2) = if n >= 2 {
            (0.5 * gaps[(i + n - 1) % n], 0.5 * gaps[i])
        } else {
            (PI, PI)
        };
        let lines: Vec<Line> = match cones[i] {
            Some(c) => {
                let n1 = perp(c.a_cw);
                let p2 = perp(c.a_ccw);
                let n2 = [-p2[0], -p2[1]];
                vec![
                    Line {
                        n: n1,
                        nu: n1[1].atan2(n1[0]),
                    },
                    Line {
                        n: n2,
                        nu: n2[1].atan2(n2[0]),
                    },
                ]
            }
            None => Vec::new(),
        };
        let paper = |beta: f64| {
            let arg = (rn * beta.sin() - r_v) / q2max;
            (n >= 2 && (-1.0..=1.0).contains(&arg)).then(|| 0.5 * PI + beta - arg.acos())
        };
        let paper_alpha_bar = paper(beta1);
        let paper_alpha_under = paper(beta2).map(|a| -a);

        // Cone-only interval for q2 in [s, q2max]; None if some line is infeasible.
        let cone_interval = |s: f64, window: (f64, f64), pref: f64| -> Option<(f64, f64)> {
            let mut pieces = vec![window];
            for l in &lines {
                let h = dot(l.n, r);
                let k = ((r_v - h) / s).max((r_v - h) / q2max);
                if k > 1.0 {
                    return None;
                }
                if k <= -1.0 {
                    continue;
                }
                pieces = intersect_arc(&pieces, gamma - l.nu, k.acos());
            }
            pick(&pieces, pref)
        };

        // t*(q3) on the grid over the physical window (inflated radius).
        let tstar: Vec<f64> = (0..GRID)
            .map(|k| {
                let q3 = plo + step * k as f64;
                min_clear_reach(r, gamma - q3, &obj, r_v + infl, q2max).unwrap_or(f64::INFINITY)
            })
            .collect();
        let q2_lo_over = |lo: f64, hi: f64| -> f64 {
            let k0 = (((lo - plo) / step) - 0.5).floor().max(0.0) as usize;
            let k1 = ((((hi - plo) / step) + 0.5).ceil().max(0.0) as usize).min(GRID - 1);
            tstar[k0.min(GRID - 1)..=k1]
                .iter()
                .fold(0.0, |m, &t| m.max(t))
        };
        // Admissible q3 interval for q2 in [s, q2max]: the cone interval intersected with
        // the connected run of grid points (around the cone interval's preferred point)
        // whose object-clearing reach t* is <= s. Each grid point certifies +-step/2.
        let final_q3 = |s: f64| -> Option<(f64, f64)> {
            let (clo, chi) = if lines.is_empty() {
                (plo, phi)
            } else {
                cone_interval(s, (plo, phi), q3_radial)?
            };
            let pref = q3_radial.clamp(clo, chi);
            let kr = (((pref - plo) / step).round().max(0.0) as usize).min(GRID - 1);
            if tstar[kr] > s {
                return None;
            }
            let (mut ka, mut kb) = (kr, kr);
            while ka > 0 && tstar[ka - 1] <= s {
                ka -= 1;
            }
            while kb + 1 < GRID && tstar[kb + 1] <= s {
                kb += 1;
            }
            let olo = if ka == 0 {
                plo
            } else {
                plo + (ka as f64 - 0.5) * step
            };
            let ohi = if kb + 1 == GRID {
                phi
            } else {
                plo + (kb as f64 + 0.5) * step
            };
            let (lo, hi) = (clo.max(olo), chi.min(ohi));
            (lo <= hi).then_some((lo, hi))
        };
        // Choose s maximising the area (q2max - s) * width(q3) of the admissible box;
        // ties (e.g. zero area) go to the smallest s.
        let area = |s: f64| final_q3(s).map(|(lo, hi)| ((q2max - s) * (hi - lo), lo, hi));
        const SCAN: usize = 256;
        let mut best: Option<(f64, f64)> = None; // (area, s)
        let mut first_ok: Option<usize> = None;
        for k in 0..=SCAN {
            let s = q2min + (q2max - q2min) * k as f64 / SCAN as f64;
            if let Some((ar, _, _)) = area(s) {
                first_ok.get_or_insert(k);
                if best.is_none_or(|(b, _)| ar > b) {
                    best = Some((ar, s));
                }
            }
        }
        // Refine the smallest feasible s by bisection (feasibility is monotone in s when
        // the cone binds through q2min; we keep the better of both candidates).
        if let Some(k) = first_ok.filter(|&k| k > 0) {
            let mut a = q2min + (q2max - q2min) * (k - 1) as f64 / SCAN as f64;
            let mut b = q2min + (q2max - q2min) * k as f64 / SCAN as f64;
            for _ in 0..40 {
                let mid = 0.5 * (a + b);
                if area(mid).is_some() {
                    b = mid;
                } else {
                    a = mid;
                }
            }
            if let Some((ar, _, _)) = area(b) {
                if best.is_none_or(|(bb, _)| ar > bb) {
                    best = Some((ar, b));
                }
            }
        }
        let Some((_, s)) = best else {
            let reason =
                if !lines.is_empty() && cone_interval(q2max, (plo, phi), q3_radial).is_none() {
                    "the base disk of radius r_v does not fit inside the cone at any q3 \
                 (cone too narrow for this robot count / object size)"
                        .to_string()
                } else {
                    "no reach q2 <= q2max keeps the base disk of radius r_v off the object \
                 inside the cone"
                        .to_string()
                };
            return Err(err(i, reason));
        };
        let Some((lo, hi)) = final_q3(s) else {
            return Err(err(i, "empty q3 interval".into()));
        };
        // Cone-only interval (reported as alpha_under / alpha_bar) at the chosen s.
        let cone_q3 = if lines.is_empty() {
            Limits::new(f64::NEG_INFINITY, f64::INFINITY)
        } else {
            let c = cone_interval(s, (q3_radial - PI, q3_radial + PI), q3_radial);
            let (a, b) = c.unwrap_or((lo, hi));
            Limits::new(
                if a <= q3_radial - PI + 1e-12 {
                    f64::NEG_INFINITY
                } else {
                    a
                },
                if b >= q3_radial + PI - 1e-12 {
                    f64::INFINITY
                } else {
                    b
                },
            )
        };
        out.push(SelfCollisionLimits {
            cone: cones[i],
            beta1,
            beta2,
            paper_alpha_bar,
            paper_alpha_under,
            cone_q3,
            q2_object_min: q2_lo_over(lo, hi),
            q2: Limits::new(s, q2max),
            q3: Limits::new(lo, hi),
        });
    }
    Ok(out)
}

/// A rotation-invariant fingerprint (rounded to 1e-9) of everything the limits of one
/// robot depend on: the object polygon, the grasp and the cone, all seen in the frame of
/// the grasp direction `dir`.
fn situation_key(
    obj: &[[f64; 2]],
    r: [f64; 2],
    gamma: f64,
    dir: f64,
    cone: Option<&Cone>,
    rn: f64,
) -> Vec<i64> {
    let (sn, cs) = (-dir).sin_cos();
    let rot = |v: [f64; 2]| [cs * v[0] - sn * v[1], sn * v[0] + cs * v[1]];
    let q = |x: f64| (x * 1e9).round() as i64;
    let mut verts: Vec<(i64, i64)> = obj
        .iter()
        .map(|&v| {
            let w = rot(v);
            (q(w[0]), q(w[1]))
        })
        .collect();
    verts.sort_unstable();
    let rr = rot(r);
    let mut key = vec![
        q(rn),
        q(rr[0]),
        q(rr[1]),
        q(geometry_wrap_near(gamma - dir, 0.0)),
    ];
    match cone {
        Some(c) => {
            for a in [c.a_cw, c.a_ccw] {
                let w = rot(a);
                key.extend([q(w[0]), q(w[1])]);
            }
        }
        None => key.push(i64::MIN),
    }
    key.extend(verts.into_iter().flat_map(|(x, y)| [x, y]));
    key
}

/// `a` shifted by a multiple of `2 pi` to lie within `pi` of `centre`.
fn geometry_wrap_near(a: f64, centre: f64) -> f64 {
    centre + super::arm::wrap_pi(a - centre)
}

/// Smallest `t in [0, tmax]` with `dist(r + t [cos b, sin b], P) >= rho` (distance is
/// non-decreasing in `t` because `r` lies on the convex polygon `P`); `None` if even
/// `tmax` does not clear. Exact: the points closer than `rho` to `P` are the union of
/// the capsules of its edges (each a rectangle and two discs) and `P` itself, so along
/// the ray they end at the largest end of the ray's intervals in those convex pieces
/// (the capsules cover the boundary of that union). The returned value errs on the safe
/// (larger) side by a rounding margin.
fn min_clear_reach(r: [f64; 2], b: f64, poly: &[[f64; 2]], rho: f64, tmax: f64) -> Option<f64> {
    let d = [b.cos(), b.sin()];
    let n = poly.len();
    let mut end: f64 = 0.0;
    // the ray's interval in the disc of radius rho about c: its end, where it meets it
    let disc_end = |c: [f64; 2]| -> Option<f64> {
        let w = [r[0] - c[0], r[1] - c[1]];
        let half_b = d[0] * w[0] + d[1] * w[1];
        let disc = half_b * half_b - (w[0] * w[0] + w[1] * w[1] - rho * rho);
        (disc > 0.0).then(|| -half_b + disc.sqrt())
    };
    for i in 0..n {
        let (a0, a1) = (poly[i], poly[(i + 1) % n]);
        for c in [a0, a1] {
            if let Some(t) = disc_end(c) {
                end = end.max(t);
            }
        }
        // the rectangle {0 <= (x - a0).u <= len, |(x - a0).v| <= rho}: a slab intersection
        let e = [a1[0] - a0[0], a1[1] - a0[1]];
        let len = e[0].hypot(e[1]);
        if len <= 0.0 {
            continue;
        }
        let u = [e[0] / len, e[1] / len];
        let v = [-u[1], u[0]];
        let w = [r[0] - a0[0], r[1] - a0[1]];
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut inside = true;
        for (axis, low, high) in [(u, 0.0, len), (v, -rho, rho)] {
            let p0 = w[0] * axis[0] + w[1] * axis[1];
            let rate = d[0] * axis[0] + d[1] * axis[1];
            if rate.abs() < 1e-15 {
                inside &= p0 > low && p0 < high;
            } else {
                let (t0, t1) = ((low - p0) / rate, (high - p0) / rate);
                lo = lo.max(t0.min(t1));
                hi = hi.min(t0.max(t1));
            }
        }
        if inside && hi > lo {
            end = end.max(hi);
        }
    }
    let t = end + 1e-12 * (1.0 + end);
    (t <= tmax).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact reach against a bisection on the distance itself, from points on the
    /// boundary of a pentagon and a rectangle in every direction: equal to the bisection's
    /// precision, never below it, `None` exactly where `tmax` does not clear.
    #[test]
    fn min_clear_reach_matches_a_bisection_on_the_distance() {
        let pentagon: Vec<[f64; 2]> = (0..5)
            .map(|k| std::f64::consts::TAU * k as f64 / 5.0)
            .map(|a| [0.35 * a.cos(), 0.35 * a.sin()])
            .collect();
        let plate = vec![[-0.25, -0.15], [0.25, -0.15], [0.25, 0.15], [-0.25, 0.15]];
        let mut compared = 0;
        for poly in [pentagon, plate] {
            let n = poly.len();
            for i in 0..n {
                for f in [0.0, 0.3, 0.5, 0.9] {
                    let (a, b) = (poly[i], poly[(i + 1) % n]);
                    let r = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                    for k in 0..72 {
                        let dir = std::f64::consts::TAU * k as f64 / 72.0;
                        let d = [dir.cos(), dir.sin()];
                        let dist = |t: f64| {
                            geometry::point_polygon_distance(
                                [r[0] + t * d[0], r[1] + t * d[1]],
                                &poly,
                            )
                        };
                        let (rho, tmax) = (0.19, 0.6);
                        let exact = min_clear_reach(r, dir, &poly, rho, tmax);
                        if dist(tmax) < rho {
                            assert!(
                                exact.is_none(),
                                "edge {i} f {f} dir {k}: {exact:?} although tmax does not clear"
                            );
                            continue;
                        }
                        let (mut lo, mut hi) = (0.0, tmax);
                        for _ in 0..50 {
                            let mid = 0.5 * (lo + hi);
                            if dist(mid) >= rho {
                                hi = mid;
                            } else {
                                lo = mid;
                            }
                        }
                        let t = exact.unwrap_or_else(|| {
                            panic!("edge {i} f {f} dir {k}: None although tmax clears")
                        });
                        assert!(
                            (t - hi).abs() < 1e-9 && dist(t) >= rho - 1e-12,
                            "edge {i} f {f} dir {k}: exact {t}, bisection {hi}"
                        );
                        compared += 1;
                    }
                }
            }
        }
        assert!(compared > 500, "{compared}");
    }
}
