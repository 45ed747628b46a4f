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
//! The searches run on a fine grid and on one [`ROUTE_COARSE_FACTOR`] times coarser; the
//! facts hold on either with its own `h`.
//!
//! The first is the global planner's *no path certificate*: where even the formation's
//! smallest width does not pass, no formation does. The second is what the corridor
//! regions ([`super::decompose`]) rest on: along a route whose every point keeps clearance
//! `>= R + delta` (`R` the formation's disc radius, `delta` the step to the next route
//! point), any polygon that holds the disc of radius `R + delta` about one route point also
//! holds the disc of radius `R` about the next, so the formation fits in the intersection
//! of the polygons of two consecutive route points.

use crate::geometry::Point2;
use serde::Serialize;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Spacing of the fine clearance grid (m). The corridor's extra clearance beyond the
/// formation's disc is at least `sqrt 2` times this (5.7 cm).
pub const ROUTE_GRID_M: f64 = 0.04;

/// How many times coarser the grid of a route's roomy stretches is (16 cm cells: points
/// 16 to 23 cm apart that keep 22.6 cm beyond the formation's disc). A search's cost
/// follows the cells it visits, and the shortest route across a hall visits most of those
/// it could detour through: sixteen times fewer on this grid. The fine grid resolves the
/// start, the goal and the passages the coarse one cannot.
pub const ROUTE_COARSE_FACTOR: f64 = 4.0;

/// Reads a number that JSON holds as `null` where it is infinite (serde_json writes
/// non-finite numbers as `null`): `null` is `+∞`.
fn infinite_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(<Option<f64> as serde::Deserialize>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// The widest and the formation's routes between the start and the goal object centres.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct DiscRoute {
    /// Spacing `h` of the fine grid (m).
    pub grid_m: f64,
    /// Spacing of the coarse grid (m) where the route's roomy middle lies on it (see
    /// [`disc_route`]); `None` where the whole route is on the fine grid.
    #[serde(default)]
    pub coarse_grid_m: Option<f64>,
    /// Radius of the smallest disc about the object centre that holds every circle of the
    /// formation (object and bases, nominal arms) plus `d_safe` (m).
    pub formation_radius_m: f64,
    /// The least clearance a point of [`Self::points`] keeps: `formation_radius_m + sqrt 2 h`
    /// (m); each keeps `formation_radius_m` plus the step to the next point where that is
    /// more ([`Self::needed_clearance_m`]).
    pub required_clearance_m: f64,
    /// Every continuous route from start to goal comes within this distance of an
    /// obstacle or the bounds (m): the widest route's grid bottleneck plus half the
    /// diagonal of a cell of that grid (the coarse one where the route has a coarse part);
    /// infinite (`null` in JSON) where the widest route is wider than the grid resolves
    /// (see [`disc_route`]).
    #[serde(deserialize_with = "infinite_if_null")]
    pub bottleneck_upper_m: f64,
    /// A route exists that keeps at least this clearance (m): the widest route's grid
    /// bottleneck less half that grid's cell diagonal.
    pub bottleneck_lower_m: f64,
    /// Where the widest route's clearance is smallest (m): the narrowest gap on the way
    /// (on the shortest of the widest routes where that is narrower than the formation's
    /// smallest width).
    pub bottleneck_point: Point2,
    /// The formation's route, start to goal (see [`disc_route`]; empty when there is
    /// none): point `k` keeps [`Self::needed_clearance_m`]`(k)`.
    pub points: Vec<Point2>,
}

impl DiscRoute {
    /// The clearance route point `k` keeps (m): `formation_radius_m` plus the distance to
    /// the next point, at least `required_clearance_m`. A polygon that holds the disc of
    /// this radius about point `k` holds the formation's disc about point `k + 1` too.
    pub fn needed_clearance_m(&self, k: usize) -> f64 {
        let step = match (self.points.get(k), self.points.get(k + 1)) {
            (Some(p), Some(q)) => (q[0] - p[0]).hypot(q[1] - p[1]),
            _ => 0.0,
        };
        (self.formation_radius_m + step).max(self.required_clearance_m)
    }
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

/// Cells per side of a block of the lazily filled grids.
const BLOCK: usize = 32;

/// Values over the cells of an `nx` x `ny` grid, stored in blocks of `BLOCK` x `BLOCK`
/// cells allocated where a value is first set: the searches touch a band around their
/// routes, not a hall's millions of cells.
struct Blocked<T: Copy> {
    nx: usize,
    blocks_x: usize,
    default: T,
    blocks: Vec<Option<Box<[T]>>>,
}

impl<T: Copy> Blocked<T> {
    fn new(nx: usize, ny: usize, default: T) -> Self {
        let blocks_x = nx.div_ceil(BLOCK);
        let blocks_y = ny.div_ceil(BLOCK);
        let mut blocks = Vec::new();
        blocks.resize_with(blocks_x * blocks_y, || None);
        Blocked {
            nx,
            blocks_x,
            default,
            blocks,
        }
    }

    /// The block of cell `k` and the cell's place in it.
    fn locate(&self, k: usize) -> (usize, usize) {
        let (i, j) = (k % self.nx, k / self.nx);
        (
            (j / BLOCK) * self.blocks_x + i / BLOCK,
            (j % BLOCK) * BLOCK + i % BLOCK,
        )
    }

    fn get(&self, k: usize) -> T {
        let (b, o) = self.locate(k);
        self.blocks[b]
            .as_ref()
            .map_or(self.default, |block| block[o])
    }

    fn set(&mut self, k: usize, value: T) {
        let (b, o) = self.locate(k);
        let default = self.default;
        self.blocks[b].get_or_insert_with(|| vec![default; BLOCK * BLOCK].into_boxed_slice())[o] =
            value;
    }
}

/// Clearances at the cell centres of a grid over the bounds, capped at `cap` metres. A
/// block's clearances are computed when a search first asks for one of its cells, from
/// the obstacles whose bounding box lies within `cap` of the block (a spatial index), so
/// the cost follows the cells the searches visit.
struct ClearanceGrid<'a> {
    obstacles: &'a [&'a [Point2]],
    boxes: Vec<Option<crate::spatial::Aabb>>,
    index: crate::spatial::BoxIndex,
    bounds: [f64; 4],
    h: f64,
    cap: f64,
    nx: usize,
    ny: usize,
    clearance: Blocked<f64>,
    filled: Vec<bool>,
}

impl<'a> ClearanceGrid<'a> {
    fn new(obstacles: &'a [&'a [Point2]], bounds: [f64; 4], h: f64, cap: f64) -> Self {
        let nx = (((bounds[2] - bounds[0]) / h).ceil() as usize).max(1);
        let ny = (((bounds[3] - bounds[1]) / h).ceil() as usize).max(1);
        let boxes: Vec<_> = obstacles
            .iter()
            .map(|o| crate::spatial::aabb_of(o))
            .collect();
        let index = crate::spatial::BoxIndex::new(boxes.clone(), 0.0);
        let clearance = Blocked::new(nx, ny, f64::NAN);
        let filled = vec![false; clearance.blocks.len()];
        ClearanceGrid {
            obstacles,
            boxes,
            index,
            bounds,
            h,
            cap,
            nx,
            ny,
            clearance,
            filled,
        }
    }

    /// The clearance of cell `k` (m, capped at `cap`; `-1` inside an obstacle).
    fn at(&mut self, k: usize) -> f64 {
        let (b, _) = self.clearance.locate(k);
        if !self.filled[b] {
            self.fill(b);
        }
        self.clearance.get(k)
    }

    /// Computes every clearance of block `b`: the distance to the bounds and to each
    /// obstacle whose box is nearer than the clearance so far (a box is never further than
    /// its polygon), capped at `cap`.
    fn fill(&mut self, b: usize) {
        self.filled[b] = true;
        let bi = b % self.clearance.blocks_x;
        let bj = b / self.clearance.blocks_x;
        let (i0, j0) = (bi * BLOCK, bj * BLOCK);
        let (i1, j1) = ((i0 + BLOCK).min(self.nx), (j0 + BLOCK).min(self.ny));
        let lo = self.centre(j0 * self.nx + i0);
        let hi = self.centre((j1 - 1) * self.nx + i1 - 1);
        let near = self.index.within(&[lo[0], lo[1], hi[0], hi[1]], self.cap);
        let bounds = self.bounds;
        for j in j0..j1 {
            for i in i0..i1 {
                let k = j * self.nx + i;
                let c = self.centre(k);
                let mut clearance = (c[0] - bounds[0])
                    .min(bounds[2] - c[0])
                    .min(c[1] - bounds[1])
                    .min(bounds[3] - c[1])
                    .min(self.cap);
                for &o in &near {
                    let Some(bb) = self.boxes[o] else { continue };
                    let dx = (bb[0] - c[0]).max(c[0] - bb[2]).max(0.0);
                    let dy = (bb[1] - c[1]).max(c[1] - bb[3]).max(0.0);
                    if dx * dx + dy * dy >= clearance * clearance && clearance >= 0.0 {
                        continue;
                    }
                    clearance = clearance.min(polygon_distance(c, self.obstacles[o]));
                }
                self.clearance.set(k, clearance);
            }
        }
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
    fn neighbours(&self, k: usize) -> impl Iterator<Item = (usize, f64)> + use<> {
        let (i, j) = ((k % self.nx) as isize, (k / self.nx) as isize);
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        let (h, diagonal) = (self.h, self.h * std::f64::consts::SQRT_2);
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
            (a >= 0 && b >= 0 && a < nx && b < ny).then(|| {
                (
                    (b * nx + a) as usize,
                    if di != 0 && dj != 0 { diagonal } else { h },
                )
            })
        })
    }

    /// The length of the shortest 8-connected route between cells `a` and `b` on an empty
    /// grid (the octile distance, m): a consistent A* heuristic for the grid's step lengths.
    fn octile(&self, a: usize, b: usize) -> f64 {
        let dx = (a % self.nx).abs_diff(b % self.nx) as f64;
        let dy = (a / self.nx).abs_diff(b / self.nx) as f64;
        self.h * (dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy))
    }
}

/// A max-heap entry of the widest-route search: the larger bottleneck first, among equal
/// ones the cell nearer the goal (any order among equal bottlenecks gives the same widest
/// bottleneck; this one reaches the goal without flooding the rest of the level).
#[derive(PartialEq)]
struct WidestEntry {
    bottleneck: f64,
    to_goal: f64,
    cell: usize,
}
impl Eq for WidestEntry {}
impl PartialOrd for WidestEntry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for WidestEntry {
    fn cmp(&self, other: &Self) -> Ordering {
        self.bottleneck
            .total_cmp(&other.bottleneck)
            .then(other.to_goal.total_cmp(&self.to_goal))
            .then(self.cell.cmp(&other.cell))
    }
}

/// A max-heap entry of the A* search: the smallest estimate first, among equal ones the
/// cell furthest along (the largest cost so far), which on open ground follows one of the
/// equally short routes instead of expanding them all.
#[derive(PartialEq)]
struct AstarEntry {
    estimate: f64,
    cost: f64,
    cell: usize,
}
impl Eq for AstarEntry {}
impl PartialOrd for AstarEntry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for AstarEntry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .estimate
            .total_cmp(&self.estimate)
            .then(self.cost.total_cmp(&other.cost))
            .then(self.cell.cmp(&other.cell))
    }
}

/// The widest cell route from `from` to `to`: its bottleneck clearance and the cell where
/// it is attained, or `None` when they are not connected through free cells.
fn widest(grid: &mut ClearanceGrid, from: usize, to: usize) -> Option<(f64, usize)> {
    let mut best = Blocked::new(grid.nx, grid.ny, f64::NEG_INFINITY);
    let mut via = Blocked::new(grid.nx, grid.ny, usize::MAX);
    let start = grid.at(from);
    best.set(from, start);
    let mut heap = BinaryHeap::from([WidestEntry {
        bottleneck: start,
        to_goal: grid.octile(from, to),
        cell: from,
    }]);
    while let Some(WidestEntry {
        bottleneck, cell, ..
    }) = heap.pop()
    {
        if bottleneck < best.get(cell) {
            continue;
        }
        if cell == to {
            break;
        }
        for (nb, _) in grid.neighbours(cell) {
            let b = bottleneck.min(grid.at(nb));
            if b > best.get(nb) {
                best.set(nb, b);
                via.set(nb, cell);
                heap.push(WidestEntry {
                    bottleneck: b,
                    to_goal: grid.octile(nb, to),
                    cell: nb,
                });
            }
        }
    }
    if !(best.get(to) > 0.0) {
        return None;
    }
    // the narrowest cell on the route found
    let (mut cell, mut narrowest) = (to, to);
    while cell != from && via.get(cell) != usize::MAX {
        cell = via.get(cell);
        if grid.at(cell) < grid.at(narrowest) {
            narrowest = cell;
        }
    }
    Some((best.get(to), narrowest))
}

/// The shortest 8-connected cell route from `from` to `to` through cells of clearance
/// `>= threshold` (A* with the octile distance), as cell indices.
fn shortest(
    grid: &mut ClearanceGrid,
    from: usize,
    to: usize,
    threshold: f64,
) -> Option<Vec<usize>> {
    if grid.at(to) < threshold {
        return None;
    }
    cheapest_route(
        grid,
        from,
        threshold,
        |g, k| g.octile(k, to),
        |_, k| k == to,
    )
}

/// The fine cells from `from` outward, nearest first (Dijkstra on the 8-connected `fine`
/// grid through cells of clearance `>= threshold`), up to the first whose clearance is at
/// least `exit` and whose cell of `coarse` has a clearance of at least `exit` too: the
/// route to it as fine cell indices, `from` first, or `None` when no such cell is reached.
fn route_to_coarse(
    fine: &mut ClearanceGrid,
    coarse: &mut ClearanceGrid,
    from: usize,
    threshold: f64,
    exit: f64,
) -> Option<Vec<usize>> {
    cheapest_route(
        fine,
        from,
        threshold,
        |_, _| 0.0,
        |fine, k| fine.at(k) >= exit && coarse.at(coarse.cell(fine.centre(k))) >= exit,
    )
}

/// The shortest 8-connected route from `from` through cells of clearance `>= threshold`
/// to the first cell `done` accepts, as cell indices (`from` first): A* with `heuristic`
/// (consistent, so a cell's first pop is at its shortest distance; zero for Dijkstra).
fn cheapest_route(
    grid: &mut ClearanceGrid,
    from: usize,
    threshold: f64,
    heuristic: impl Fn(&ClearanceGrid, usize) -> f64,
    mut done: impl FnMut(&mut ClearanceGrid, usize) -> bool,
) -> Option<Vec<usize>> {
    if grid.at(from) < threshold {
        return None;
    }
    let mut cost = Blocked::new(grid.nx, grid.ny, f64::INFINITY);
    let mut via = Blocked::new(grid.nx, grid.ny, usize::MAX);
    cost.set(from, 0.0);
    let mut heap = BinaryHeap::from([AstarEntry {
        estimate: heuristic(grid, from),
        cost: 0.0,
        cell: from,
    }]);
    while let Some(AstarEntry { cost: g0, cell, .. }) = heap.pop() {
        if g0 > cost.get(cell) {
            continue;
        }
        if done(grid, cell) {
            let mut route = vec![cell];
            let mut c = cell;
            while c != from {
                c = via.get(c);
                route.push(c);
            }
            route.reverse();
            return Some(route);
        }
        for (nb, step) in grid.neighbours(cell) {
            if grid.at(nb) < threshold {
                continue;
            }
            let g = g0 + step;
            if g < cost.get(nb) {
                cost.set(nb, g);
                via.set(nb, cell);
                heap.push(AstarEntry {
                    estimate: g + heuristic(grid, nb),
                    cost: g,
                    cell: nb,
                });
            }
        }
    }
    None
}

/// The widest-route bounds of a grid: `(upper, lower, point)` as in [`DiscRoute`].
fn bottleneck_bounds(
    grid: &mut ClearanceGrid,
    from: usize,
    to: usize,
    half_width_m: f64,
    ends: f64,
    start: Point2,
) -> (f64, f64, Point2) {
    let h = grid.h;
    let slack = h / std::f64::consts::SQRT_2;
    // where the route is narrower than the formation (a no-path certificate will name the
    // place), the narrowest cell of the shortest route among the widest ones: the widest
    // route itself may wander anywhere above its bottleneck
    let widest_route = match widest(grid, from, to) {
        Some((b, cell)) if b + slack < half_width_m => {
            let narrowest = shortest(grid, from, to, b).and_then(|cells| {
                cells
                    .into_iter()
                    .map(|k| (grid.at(k), k))
                    .min_by(|a, c| a.0.total_cmp(&c.0))
                    .map(|(_, k)| k)
            });
            Some((b, narrowest.unwrap_or(cell)))
        }
        other => other,
    };
    match widest_route {
        Some((b, cell)) => (
            if b < grid.cap - h {
                (b + slack).min(ends)
            } else {
                f64::INFINITY
            },
            (b - slack).min(ends),
            grid.centre(cell),
        ),
        None => (0.0, 0.0, start),
    }
}

/// The disc routes between the object centres `start` and `goal` for a formation whose
/// disc (with `d_safe`) has radius `formation_radius_m` (see the module docs), on the grid
/// of spacing `grid_m` and one [`ROUTE_COARSE_FACTOR`] times coarser.
///
/// The route: from the start, the shortest fine-grid route to the nearest cell roomy enough
/// for the coarse grid (clearance `formation_radius_m + sqrt 2 H`, `H` the coarse spacing,
/// its coarse cell too), the shortest coarse-grid route from there to the goal side's such
/// cell, and the goal's fine route to it; every point then keeps `formation_radius_m` plus
/// the step to the next point (at least `sqrt 2 grid_m`), which is what the corridor regions
/// rest on. Where that is not possible (a passage only the fine grid resolves), the
/// shortest fine-grid route. The widest-route bounds come from the grid of the route.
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
    let coarse_h = ROUTE_COARSE_FACTOR * h;
    let required = formation_radius_m + std::f64::consts::SQRT_2 * h;
    let coarse_required = formation_radius_m + std::f64::consts::SQRT_2 * coarse_h;
    let mut fine = ClearanceGrid::new(
        obstacles,
        bounds,
        h,
        coarse_required.max(half_width_m) + 2.0 * h,
    );
    let mut coarse = ClearanceGrid::new(
        obstacles,
        bounds,
        coarse_h,
        coarse_required.max(half_width_m) + 2.0 * coarse_h,
    );
    let ends =
        point_clearance(start, obstacles, bounds).min(point_clearance(goal, obstacles, bounds));
    let (from, to) = (fine.cell(start), fine.cell(goal));
    let route = |cells: &mut dyn Iterator<Item = Point2>| {
        // the exact start and goal, within h / sqrt 2 of their cells' centres
        std::iter::once(start)
            .chain(cells)
            .chain(std::iter::once(goal))
            .collect::<Vec<Point2>>()
    };
    if ends >= required {
        let stitched = route_to_coarse(&mut fine, &mut coarse, from, required, coarse_required)
            .zip(route_to_coarse(
                &mut fine,
                &mut coarse,
                to,
                required,
                coarse_required,
            ))
            .and_then(|(head, tail)| {
                let a = coarse.cell(fine.centre(*head.last()?));
                let b = coarse.cell(fine.centre(*tail.last()?));
                let middle = shortest(&mut coarse, a, b, coarse_required)?;
                Some((head, middle, tail))
            });
        if let Some((head, middle, tail)) = stitched {
            let mut cells = head
                .iter()
                .map(|&k| fine.centre(k))
                .chain(middle.iter().map(|&k| coarse.centre(k)))
                .chain(tail.iter().rev().map(|&k| fine.centre(k)));
            let points = route(&mut cells);
            let (a, b) = (coarse.cell(start), coarse.cell(goal));
            let (bottleneck_upper_m, bottleneck_lower_m, bottleneck_point) =
                bottleneck_bounds(&mut coarse, a, b, half_width_m, ends, start);
            return DiscRoute {
                grid_m: h,
                coarse_grid_m: Some(coarse_h),
                formation_radius_m,
                required_clearance_m: required,
                bottleneck_upper_m,
                bottleneck_lower_m,
                bottleneck_point,
                points,
            };
        }
    }
    let (bottleneck_upper_m, bottleneck_lower_m, bottleneck_point) =
        bottleneck_bounds(&mut fine, from, to, half_width_m, ends, start);
    let points = if ends >= required {
        shortest(&mut fine, from, to, required)
            .map(|cells| route(&mut cells.iter().map(|&k| fine.centre(k))))
            .unwrap_or_default()
    } else {
        Vec::new()
    };
    DiscRoute {
        grid_m: h,
        coarse_grid_m: None,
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
            assert_route_keeps_its_clearances(&r, &refs, [0.0, 0.0, 10.0, 10.0]);
        }
    }

    /// Every route point keeps the formation's disc radius plus the step to the next point
    /// (at least `required_clearance_m`), and no step is longer than a diagonal of the
    /// coarser grid: what the corridor regions rest on.
    fn assert_route_keeps_its_clearances(r: &DiscRoute, obstacles: &[&[Point2]], b: [f64; 4]) {
        let longest = r.coarse_grid_m.unwrap_or(r.grid_m) * std::f64::consts::SQRT_2;
        for (k, p) in r.points.iter().enumerate() {
            let c = point_clearance(*p, obstacles, b);
            assert!(r.needed_clearance_m(k) >= r.required_clearance_m);
            assert!(
                c >= r.needed_clearance_m(k) - 1e-12,
                "point {k} at {p:?}: clearance {c} < {}",
                r.needed_clearance_m(k)
            );
            if let Some(q) = r.points.get(k + 1) {
                let step = (q[0] - p[0]).hypot(q[1] - p[1]);
                assert!(step <= longest + 1e-12, "step {step} after point {k}");
                assert!(c >= r.formation_radius_m + step - 1e-12);
            }
        }
    }

    #[test]
    fn a_roomy_route_runs_on_the_coarse_grid_and_a_door_only_the_fine_grid_resolves_on_the_fine_one(
    ) {
        let b = [0.0, 0.0, 10.0, 10.0];
        let fine_required = 0.4 + std::f64::consts::SQRT_2 * ROUTE_GRID_M;
        let coarse_required = 0.4 + std::f64::consts::SQRT_2 * ROUTE_COARSE_FACTOR * ROUTE_GRID_M;
        for (door, coarse) in [(3.0, true), (fine_required + coarse_required, false)] {
            let obs = walled(door);
            let refs: Vec<&[Point2]> = obs.iter().map(|o| o.as_slice()).collect();
            let r = disc_route(&refs, b, [2.0, 2.0], [8.0, 8.0], 0.4, 1.2, ROUTE_GRID_M);
            assert!(!r.points.is_empty(), "door {door}: no route");
            assert_eq!(r.coarse_grid_m.is_some(), coarse, "door {door}");
            assert_route_keeps_its_clearances(&r, &refs, b);
            // the route's ends are the exact start and goal
            assert_eq!(r.points.first(), Some(&[2.0, 2.0]));
            assert_eq!(r.points.last(), Some(&[8.0, 8.0]));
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
