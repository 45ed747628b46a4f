//! The formation's disc route from the start to the goal: the free space on a clearance
//! grid, the widest route between the two object centres, and the shortest route along
//! which a disc holding the whole formation (plus `d_safe`) passes.
//!
//! Two facts follow from the grid, with `h` its spacing and `c` the exact distance of a
//! cell centre to the nearest obstacle or side of the bounds (clearance is 1-Lipschitz):
//!
//! * **Upper bound.** A continuous route whose every point has clearance `>= r` visits an
//!   8-connected chain of cells whose centres lie within `h / sqrt 2` of it, so their
//!   clearance is `>= r - h / sqrt 2`. The widest 8-connected cell route's bottleneck `b`
//!   therefore bounds every route: no disc wider than `2 (b + h / sqrt 2)` passes.
//! * **Lower bound.** Consecutive centres of a cell route are at most `h sqrt 2` apart, so
//!   the straight segments between them keep clearance `>= b - h / sqrt 2`.
//!
//! The first is the global planner's *no path certificate*: where even the formation's
//! smallest width does not pass, no formation does. The second is what the corridor
//! regions ([`super::decompose`]) rest on: along a route whose points keep clearance
//! `>= R + delta` (`R` the formation's disc radius, `delta >= h sqrt 2` the largest step
//! between route points), any polygon that holds the disc of radius `R + delta` about one
//! route point also holds the disc of radius `R` about the next, so the formation fits in
//! the intersection of the polygons of two consecutive route points.

use crate::geometry::Point2;
use serde::Serialize;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Spacing of the clearance grid (m). The corridor's extra clearance beyond the
/// formation's disc is `sqrt 2` times this (5.7 cm).
pub const ROUTE_GRID_M: f64 = 0.04;

/// Extra clearance the formation's route keeps where it can (m): see [`disc_route`].
pub const ROUTE_SPARE_M: f64 = 0.2;

/// Reads a number that JSON holds as `null` where it is infinite (serde_json writes
/// non-finite numbers as `null`): `null` is `+∞`.
fn infinite_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(<Option<f64> as serde::Deserialize>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// The widest and the formation's routes between the start and the goal object centres.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct DiscRoute {
    /// Grid spacing `h` (m).
    pub grid_m: f64,
    /// Radius of the smallest disc about the object centre that holds every circle of the
    /// formation (object and bases, nominal arms) plus `d_safe` (m).
    pub formation_radius_m: f64,
    /// The clearance every point of [`Self::points`] keeps: `formation_radius_m + sqrt 2 h`
    /// (m).
    pub required_clearance_m: f64,
    /// Every continuous route from start to goal comes within this distance of an
    /// obstacle or the bounds (m): the widest route's grid bottleneck plus `h / sqrt 2`;
    /// infinite (`null` in JSON) where the widest route is wider than the grid resolves
    /// (see [`disc_route`]).
    #[serde(deserialize_with = "infinite_if_null")]
    pub bottleneck_upper_m: f64,
    /// A route exists that keeps at least this clearance (m): the widest route's grid
    /// bottleneck less `h / sqrt 2`.
    pub bottleneck_lower_m: f64,
    /// Where the widest route's clearance is smallest (m): the narrowest gap on the way
    /// (on the shortest of the widest routes where that is narrower than the formation's
    /// smallest width).
    pub bottleneck_point: Point2,
    /// The shortest route whose points keep `required_clearance_m` plus
    /// [`ROUTE_SPARE_M`] where one exists, else the shortest that keeps
    /// `required_clearance_m`, start to goal, points at most `sqrt 2 h` apart (empty when
    /// there is none).
    pub points: Vec<Point2>,
}

/// Exact clearance of `p`: distance to the nearest obstacle (negative inside one: `-1`) or
/// side of the bounds (negative outside them), m.
pub fn point_clearance(p: Point2, obstacles: &[&[Point2]], bounds: [f64; 4]) -> f64 {
    let mut c = (p[0] - bounds[0])
        .min(bounds[2] - p[0])
        .min(p[1] - bounds[1])
        .min(bounds[3] - p[1]);
    for o in obstacles {
        c = c.min(polygon_distance(p, o));
    }
    c
}

/// [`point_clearance`] of every point of `points`, the same values: the obstacles come
/// from a spatial index of their bounding boxes, nearest box first, and the search stops at
/// the first box no nearer than the clearance found so far (a box is never further than its
/// polygon).
pub fn point_clearances(points: &[Point2], obstacles: &[&[Point2]], bounds: [f64; 4]) -> Vec<f64> {
    let index = crate::spatial::BoxIndex::new(
        obstacles
            .iter()
            .map(|o| crate::spatial::aabb_of(o))
            .collect(),
        0.0,
    );
    points
        .iter()
        .map(|&p| {
            let mut c = (p[0] - bounds[0])
                .min(bounds[2] - p[0])
                .min(p[1] - bounds[1])
                .min(bounds[3] - p[1]);
            let here = [p[0], p[1], p[0], p[1]];
            for (box_distance, k) in index.nearest_first(&here, c.max(0.0)) {
                if box_distance >= c && c >= 0.0 {
                    break;
                }
                c = c.min(polygon_distance(p, obstacles[k]));
            }
            c
        })
        .collect()
}

/// Distance from `p` to a counter-clockwise convex polygon, `-1` inside it (m).
fn polygon_distance(p: Point2, poly: &[Point2]) -> f64 {
    let n = poly.len();
    let mut inside = true;
    let mut best = f64::INFINITY;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let e = [b[0] - a[0], b[1] - a[1]];
        let w = [p[0] - a[0], p[1] - a[1]];
        if e[0] * w[1] - e[1] * w[0] < 0.0 {
            inside = false;
        }
        let l2 = e[0] * e[0] + e[1] * e[1];
        let t = if l2 > 0.0 {
            ((w[0] * e[0] + w[1] * e[1]) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d2 = (w[0] - t * e[0]).powi(2) + (w[1] - t * e[1]).powi(2);
        best = best.min(d2);
    }
    if inside {
        -1.0
    } else {
        best.sqrt()
    }
}

/// Clearances at the cell centres of a grid over the bounds, capped at `cap` metres.
struct ClearanceGrid {
    bounds: [f64; 4],
    h: f64,
    nx: usize,
    ny: usize,
    clearance: Vec<f64>,
}

impl ClearanceGrid {
    fn new(obstacles: &[&[Point2]], bounds: [f64; 4], h: f64, cap: f64) -> Self {
        let nx = (((bounds[2] - bounds[0]) / h).ceil() as usize).max(1);
        let ny = (((bounds[3] - bounds[1]) / h).ceil() as usize).max(1);
        let mut clearance = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                let p = [
                    bounds[0] + (i as f64 + 0.5) * h,
                    bounds[1] + (j as f64 + 0.5) * h,
                ];
                clearance.push(
                    (p[0] - bounds[0])
                        .min(bounds[2] - p[0])
                        .min(p[1] - bounds[1])
                        .min(bounds[3] - p[1])
                        .min(cap),
                );
            }
        }
        let mut grid = ClearanceGrid {
            bounds,
            h,
            nx,
            ny,
            clearance,
        };
        // only cells within `cap` of an obstacle's bounding box can be nearer than `cap`
        for o in obstacles {
            let bb = o.iter().fold(
                [
                    f64::INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                ],
                |b, v| {
                    [
                        b[0].min(v[0]),
                        b[1].min(v[1]),
                        b[2].max(v[0]),
                        b[3].max(v[1]),
                    ]
                },
            );
            let (i0, j0) = grid.cell_floor([bb[0] - cap, bb[1] - cap]);
            let (i1, j1) = grid.cell_floor([bb[2] + cap, bb[3] + cap]);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let k = j * nx + i;
                    let c = grid.centre(k);
                    // the box's distance bounds the polygon's from below: where it is no
                    // nearer than the clearance so far, the polygon is not either
                    let dx = (bb[0] - c[0]).max(c[0] - bb[2]).max(0.0);
                    let dy = (bb[1] - c[1]).max(c[1] - bb[3]).max(0.0);
                    if dx * dx + dy * dy >= grid.clearance[k] * grid.clearance[k]
                        && grid.clearance[k] >= 0.0
                    {
                        continue;
                    }
                    let d = polygon_distance(c, o);
                    if d < grid.clearance[k] {
                        grid.clearance[k] = d;
                    }
                }
            }
        }
        grid
    }

    fn centre(&self, k: usize) -> Point2 {
        let (i, j) = (k % self.nx, k / self.nx);
        [
            self.bounds[0] + (i as f64 + 0.5) * self.h,
            self.bounds[1] + (j as f64 + 0.5) * self.h,
        ]
    }

    /// The cell indices `(i, j)` holding `p`, clamped to the grid.
    fn cell_floor(&self, p: Point2) -> (usize, usize) {
        let f =
            |v: f64, lo: f64, n: usize| (((v - lo) / self.h).floor().max(0.0) as usize).min(n - 1);
        (
            f(p[0], self.bounds[0], self.nx),
            f(p[1], self.bounds[1], self.ny),
        )
    }

    fn cell(&self, p: Point2) -> usize {
        let (i, j) = self.cell_floor(p);
        j * self.nx + i
    }

    /// The 8 neighbours of cell `k` with the distance to each (m).
    fn neighbours(&self, k: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (i, j) = ((k % self.nx) as isize, (k / self.nx) as isize);
        let diagonal = self.h * std::f64::consts::SQRT_2;
        [
            (-1, 0),
            (1, 0),
            (0, -1),
            (0, 1),
            (-1, -1),
            (1, -1),
            (-1, 1),
            (1, 1),
        ]
        .into_iter()
        .filter_map(move |(di, dj): (isize, isize)| {
            let (a, b) = (i + di, j + dj);
            (a >= 0 && b >= 0 && (a as usize) < self.nx && (b as usize) < self.ny).then(|| {
                (
                    (b as usize) * self.nx + a as usize,
                    if di != 0 && dj != 0 { diagonal } else { self.h },
                )
            })
        })
    }
}

/// A max-heap entry ordered by `key` (total order).
#[derive(PartialEq)]
struct Entry {
    key: f64,
    cell: usize,
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        self.key
            .total_cmp(&other.key)
            .then(self.cell.cmp(&other.cell))
    }
}

/// The widest cell route from `from` to `to`: its bottleneck clearance and the cell where
/// it is attained, or `None` when they are not connected through free cells.
fn widest(grid: &ClearanceGrid, from: usize, to: usize) -> Option<(f64, usize)> {
    let mut best = vec![f64::NEG_INFINITY; grid.clearance.len()];
    let mut via: Vec<usize> = vec![usize::MAX; grid.clearance.len()];
    best[from] = grid.clearance[from];
    let mut heap = BinaryHeap::from([Entry {
        key: best[from],
        cell: from,
    }]);
    while let Some(Entry { key, cell }) = heap.pop() {
        if key < best[cell] {
            continue;
        }
        if cell == to {
            break;
        }
        for (nb, _) in grid.neighbours(cell) {
            let b = key.min(grid.clearance[nb]);
            if b > best[nb] {
                best[nb] = b;
                via[nb] = cell;
                heap.push(Entry { key: b, cell: nb });
            }
        }
    }
    if !(best[to] > 0.0) {
        return None;
    }
    // the narrowest cell on the route found
    let (mut cell, mut narrowest) = (to, to);
    while cell != from && via[cell] != usize::MAX {
        cell = via[cell];
        if grid.clearance[cell] < grid.clearance[narrowest] {
            narrowest = cell;
        }
    }
    Some((best[to], narrowest))
}

/// The shortest 8-connected cell route from `from` to `to` through cells of clearance
/// `>= threshold` (A* with the straight-line distance), as cell indices.
fn shortest(grid: &ClearanceGrid, from: usize, to: usize, threshold: f64) -> Option<Vec<usize>> {
    if grid.clearance[from] < threshold || grid.clearance[to] < threshold {
        return None;
    }
    let goal = grid.centre(to);
    let heuristic = |k: usize| {
        let c = grid.centre(k);
        (c[0] - goal[0]).hypot(c[1] - goal[1])
    };
    let mut cost = vec![f64::INFINITY; grid.clearance.len()];
    let mut via = vec![usize::MAX; grid.clearance.len()];
    cost[from] = 0.0;
    // max-heap on the negated estimate
    let mut heap = BinaryHeap::from([Entry {
        key: -heuristic(from),
        cell: from,
    }]);
    while let Some(Entry { key, cell }) = heap.pop() {
        if -key > cost[cell] + heuristic(cell) + 1e-12 {
            continue;
        }
        if cell == to {
            let mut route = vec![to];
            let mut c = to;
            while c != from {
                c = via[c];
                route.push(c);
            }
            route.reverse();
            return Some(route);
        }
        for (nb, step) in grid.neighbours(cell) {
            if grid.clearance[nb] < threshold {
                continue;
            }
            let g = cost[cell] + step;
            if g < cost[nb] {
                cost[nb] = g;
                via[nb] = cell;
                heap.push(Entry {
                    key: -(g + heuristic(nb)),
                    cell: nb,
                });
            }
        }
    }
    None
}

/// The disc routes between the object centres `start` and `goal` for a formation whose
/// disc (with `d_safe`) has radius `formation_radius_m` (see the module docs).
///
/// `half_width_m` is the largest clearance the widest route's bounds must resolve (the
/// formation's smallest half width, for the no-path certificate): clearances beyond it
/// and beyond the corridor's need not be exact, and a widest route at least that wide has
/// an infinite [`DiscRoute::bottleneck_upper_m`].
pub fn disc_route(
    obstacles: &[&[Point2]],
    bounds: [f64; 4],
    start: Point2,
    goal: Point2,
    formation_radius_m: f64,
    half_width_m: f64,
    grid_m: f64,
) -> DiscRoute {
    let h = grid_m;
    let required = formation_radius_m + std::f64::consts::SQRT_2 * h;
    let cap = required.max(half_width_m) + 2.0 * h;
    let grid = ClearanceGrid::new(obstacles, bounds, h, cap);
    let (from, to) = (grid.cell(start), grid.cell(goal));
    let slack = h / std::f64::consts::SQRT_2;
    let ends =
        point_clearance(start, obstacles, bounds).min(point_clearance(goal, obstacles, bounds));
    // where the route is narrower than the formation (a no-path certificate will name the
    // place), the narrowest cell of the shortest route among the widest ones: the widest
    // route itself may wander anywhere above its bottleneck
    let widest_route = widest(&grid, from, to).map(|(b, cell)| {
        if b + slack >= half_width_m {
            return (b, cell);
        }
        let narrowest = shortest(&grid, from, to, b).and_then(|cells| {
            cells
                .into_iter()
                .min_by(|&a, &c| grid.clearance[a].total_cmp(&grid.clearance[c]))
        });
        (b, narrowest.unwrap_or(cell))
    });
    let (bottleneck_upper_m, bottleneck_lower_m, bottleneck_point) = match widest_route {
        Some((b, cell)) => (
            if b < cap - h {
                (b + slack).min(ends)
            } else {
                f64::INFINITY
            },
            (b - slack).min(ends),
            grid.centre(cell),
        ),
        None => (0.0, 0.0, start),
    };
    let mut points = Vec::new();
    if ends >= required {
        // a route with room to spare where there is one: its corridor polygons then hold
        // the disc over longer stretches (fewer of them)
        let roomy = required + ROUTE_SPARE_M;
        let found = if ends >= roomy {
            shortest(&grid, from, to, roomy)
        } else {
            None
        };
        if let Some(cells) = found.or_else(|| shortest(&grid, from, to, required)) {
            // the exact start and goal, within h / sqrt 2 of their cells' centres
            points.push(start);
            points.extend(cells.iter().map(|&k| grid.centre(k)));
            points.push(goal);
        }
    }
    DiscRoute {
        grid_m: h,
        formation_radius_m,
        required_clearance_m: required,
        bottleneck_upper_m,
        bottleneck_lower_m,
        bottleneck_point,
        points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point2> {
        vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    }

    /// A wall across a 10 m world with a door of width `door` between y = 4 and 4 + door.
    fn walled(door: f64) -> Vec<Vec<Point2>> {
        vec![rect(4.9, 0.0, 5.1, 4.0), rect(4.9, 4.0 + door, 5.1, 10.0)]
    }

    #[test]
    fn the_widest_route_is_bounded_by_the_door() {
        for door in [0.6, 1.3, 1.9] {
            let obs = walled(door);
            let refs: Vec<&[Point2]> = obs.iter().map(|o| o.as_slice()).collect();
            let r = disc_route(
                &refs,
                [0.0, 0.0, 10.0, 10.0],
                [2.0, 2.0],
                [8.0, 8.0],
                0.4,
                1.2,
                ROUTE_GRID_M,
            );
            let half = door / 2.0;
            assert!(
                r.bottleneck_lower_m <= half + 1e-9 && half <= r.bottleneck_upper_m + 1e-9,
                "door {door}: {} .. {}",
                r.bottleneck_lower_m,
                r.bottleneck_upper_m
            );
            assert!(
                (r.bottleneck_point[0] - 5.0).abs() < 0.2,
                "door {door}: bottleneck at {:?}",
                r.bottleneck_point
            );
            // a route exists exactly when the door holds the disc with the margin
            assert_eq!(
                r.points.is_empty(),
                half < r.required_clearance_m,
                "door {door}"
            );
            for w in r.points.windows(2) {
                let step = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
                assert!(
                    step <= ROUTE_GRID_M * std::f64::consts::SQRT_2 + 1e-12,
                    "step {step}"
                );
            }
            for p in &r.points {
                assert!(
                    point_clearance(*p, &refs, [0.0, 0.0, 10.0, 10.0])
                        >= r.required_clearance_m - 1e-12
                );
            }
        }
    }

    #[test]
    fn no_route_through_a_closed_wall() {
        let obs = [rect(4.9, 0.0, 5.1, 10.0)];
        let refs: Vec<&[Point2]> = obs.iter().map(|o| o.as_slice()).collect();
        let r = disc_route(
            &refs,
            [0.0, 0.0, 10.0, 10.0],
            [2.0, 2.0],
            [8.0, 8.0],
            0.4,
            1.2,
            ROUTE_GRID_M,
        );
        assert!(r.points.is_empty());
        assert_eq!(r.bottleneck_upper_m, 0.0);
    }

    #[test]
    fn point_clearance_is_the_distance_to_the_nearest_obstacle_or_side() {
        let obs = [rect(4.0, 4.0, 6.0, 6.0)];
        let refs: Vec<&[Point2]> = obs.iter().map(|o| o.as_slice()).collect();
        let b = [0.0, 0.0, 10.0, 10.0];
        assert!((point_clearance([3.0, 5.0], &refs, b) - 1.0).abs() < 1e-12);
        assert!((point_clearance([3.0, 3.0], &refs, b) - 2f64.sqrt()).abs() < 1e-12);
        assert!((point_clearance([0.5, 9.0], &refs, b) - 0.5).abs() < 1e-12);
        assert!(point_clearance([5.0, 5.0], &refs, b) < 0.0);
    }
}
