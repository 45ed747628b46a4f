//! Targeted seeds in narrow gaps: the paper's Algorithm 1 (seed point generation) and
//! Algorithm 2 (ConnectStaticObstacles), exactly as stated there.

use crate::geometry::{ConvexPolygon, Point2};
use crate::spatial::{Aabb, BoxIndex};
use parry2d_f64::math::Isometry;
use parry2d_f64::query::{self, ClosestPoints};
use rand::Rng;
use serde::Serialize;
use std::collections::HashMap;

/// A shortest segment between two obstacles (an element of `L_edge`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct ObstacleEdge {
    /// Indices `i < j` of the two obstacles.
    pub obstacles: [usize; 2],
    /// The closest points `p_i` on obstacle i and `p_j` on obstacle j (metres).
    pub points: [Point2; 2],
    /// `dist(p_i, p_j)` in metres (zero when the obstacles touch or overlap).
    pub length_m: f64,
}

impl ObstacleEdge {
    /// Midpoint of the segment: the targeted seed.
    pub fn midpoint(&self) -> Point2 {
        [
            (self.points[0][0] + self.points[1][0]) / 2.0,
            (self.points[0][1] + self.points[1][1]) / 2.0,
        ]
    }

    fn other(&self, obstacle: usize) -> usize {
        if self.obstacles[0] == obstacle {
            self.obstacles[1]
        } else {
            self.obstacles[0]
        }
    }
}

/// Algorithm 1, lines 3–7: the closest point pair of every two obstacles, computed with
/// parry. The paper loops over ordered pairs `i != j`; the pair `(j, i)` gives the same
/// segment, so each unordered pair is listed once, in order `(0,1), (0,2), ..., (1,2), ...`.
pub fn closest_pairs(obstacles: &[ConvexPolygon]) -> Vec<ObstacleEdge> {
    let groups: Vec<usize> = (0..obstacles.len()).collect();
    closest_group_pairs(obstacles, &groups, obstacles.len())
}

/// [`closest_pairs`] over obstacles made of several convex pieces: `groups[k]` is the
/// obstacle (below `group_count`) that piece `k` belongs to. Two obstacles' edge is the
/// shortest of their pieces' closest pairs; pieces of one obstacle are never paired, so no
/// seed falls in the seam between two pieces of one obstacle. With one piece per obstacle
/// (`groups[k] = k`) this is [`closest_pairs`].
pub fn closest_group_pairs(
    pieces: &[ConvexPolygon],
    groups: &[usize],
    group_count: usize,
) -> Vec<ObstacleEdge> {
    let geometry = PairGeometry::new(pieces);
    let g = group_count;
    let mut best: Vec<Option<ObstacleEdge>> = vec![None; g * g];
    for i in 0..pieces.len() {
        for j in (i + 1)..pieces.len() {
            let (gi, gj) = (groups[i], groups[j]);
            if gi == gj || gi >= g || gj >= g {
                continue;
            }
            geometry.offer(&mut best[gi.min(gj) * g + gi.max(gj)], i, j, gi, gj);
        }
    }
    best.into_iter().flatten().collect()
}

/// The closest points of pieces, computed with parry (the exact vertex-edge routine where
/// parry refuses a pair), and the pieces' bounding boxes.
struct PairGeometry<'a> {
    pieces: &'a [ConvexPolygon],
    shapes: Vec<Option<parry2d_f64::shape::ConvexPolygon>>,
    boxes: Vec<[f64; 4]>,
}

impl<'a> PairGeometry<'a> {
    fn new(pieces: &'a [ConvexPolygon]) -> Self {
        Self {
            pieces,
            shapes: pieces.iter().map(|o| o.to_parry()).collect(),
            boxes: pieces.iter().map(|p| p.bounding_box()).collect(),
        }
    }

    /// The (centred) closest points of pieces `i` and `j`.
    fn pair_of(&self, i: usize, j: usize) -> (Point2, Point2) {
        let id = Isometry::identity();
        let pieces = self.pieces;
        let pair = match (&self.shapes[i], &self.shapes[j]) {
            (Some(a), Some(b)) => match query::closest_points(&id, a, &id, b, f64::INFINITY) {
                Ok(ClosestPoints::WithinMargin(p, q)) => Some(([p.x, p.y], [q.x, q.y])),
                Ok(ClosestPoints::Intersecting) => {
                    let c = pieces[i].closest_boundary_point(pieces[j].centroid_of_vertices());
                    Some((c, c))
                }
                _ => None,
            },
            _ => None,
        };
        // parry refuses nothing for convex polygons; the exact vertex–edge routine is the
        // fallback should it ever do so.
        let (p, q) = pair.unwrap_or_else(|| {
            let (p, q, _) =
                crate::geometry::closest_points(pieces[i].vertices(), pieces[j].vertices());
            (p, q)
        });
        centred_pair(pieces[i].vertices(), pieces[j].vertices(), p, q)
    }

    /// Offers the pair of pieces `i < j` (of groups `gi != gj`) to the edge `slot` of their
    /// two groups: it replaces the edge there when strictly shorter. Pieces whose boxes lie
    /// further apart than the edge already there are skipped (they cannot be shorter).
    fn offer(&self, slot: &mut Option<ObstacleEdge>, i: usize, j: usize, gi: usize, gj: usize) {
        let (lo, hi, a, b) = if gi < gj {
            (gi, gj, i, j)
        } else {
            (gj, gi, j, i)
        };
        if let Some(e) = slot {
            let (ba, bb) = (self.boxes[a], self.boxes[b]);
            let dx = (ba[0] - bb[2]).max(bb[0] - ba[2]).max(0.0);
            let dy = (ba[1] - bb[3]).max(bb[1] - ba[3]).max(0.0);
            if dx.hypot(dy) >= e.length_m {
                return;
            }
        }
        let (p, q) = self.pair_of(a, b);
        let length_m = (p[0] - q[0]).hypot(p[1] - q[1]);
        if slot.is_none_or(|e| length_m < e.length_m) {
            *slot = Some(ObstacleEdge {
                obstacles: [lo, hi],
                points: [p, q],
                length_m,
            });
        }
    }
}

/// The edges of [`closest_group_pairs`] on demand, for Algorithm 2, which takes from each
/// obstacle only its shortest edges not yet taken: per obstacle, its edges sorted by
/// (length, listing order), known out to a radius that doubles when the sorted prefix runs
/// out. An obstacle whose bounding box lies further than `r` from another's has no edge
/// with it shorter than `r`, so the prefix of edges up to `r` (found through a spatial
/// index of the obstacles' boxes) is exactly the prefix of the full sorted list, and every
/// edge is the one `closest_group_pairs` computes (the same pieces offered in the same
/// order). Cost: the edges near each obstacle, not all `n^2 / 2` pairs.
struct LazyEdges<'a> {
    geometry: PairGeometry<'a>,
    /// Per group, its pieces in increasing order.
    members: Vec<Vec<usize>>,
    group_boxes: Vec<Option<Aabb>>,
    index: BoxIndex,
    /// A radius beyond which every group box lies within reach of every other.
    span_m: f64,
    edges: HashMap<(usize, usize), Option<ObstacleEdge>>,
    /// Per group: its edges sorted by (length, lo, hi), complete up to `reach[o]` metres
    /// (all of them once `reach[o] >= span_m`).
    sorted: Vec<Vec<ObstacleEdge>>,
    reach: Vec<f64>,
    start_m: f64,
}

/// Edges shorter than the reach by this much (m) are certain to be in the prefix: the
/// computed closest-point distance may fall below the box distance by rounding.
const REACH_TOLERANCE_M: f64 = 1e-9;

impl<'a> LazyEdges<'a> {
    fn new(pieces: &'a [ConvexPolygon], groups: &[usize], group_count: usize) -> Self {
        let geometry = PairGeometry::new(pieces);
        let mut members = vec![Vec::new(); group_count];
        for (k, &g) in groups.iter().enumerate().take(pieces.len()) {
            if g < group_count {
                members[g].push(k);
            }
        }
        let group_boxes: Vec<Option<Aabb>> = members
            .iter()
            .map(|m| {
                m.iter()
                    .map(|&k| geometry.boxes[k])
                    .fold(None, |acc: Option<Aabb>, b| {
                        Some(acc.map_or(b, |a| {
                            [
                                a[0].min(b[0]),
                                a[1].min(b[1]),
                                a[2].max(b[2]),
                                a[3].max(b[3]),
                            ]
                        }))
                    })
            })
            .collect();
        let all = group_boxes
            .iter()
            .flatten()
            .fold(None, |acc: Option<Aabb>, b| {
                Some(acc.map_or(*b, |a| {
                    [
                        a[0].min(b[0]),
                        a[1].min(b[1]),
                        a[2].max(b[2]),
                        a[3].max(b[3]),
                    ]
                }))
            });
        let span_m = all.map_or(0.0, |a| (a[2] - a[0]).hypot(a[3] - a[1])) + 1.0;
        let extents: Vec<f64> = group_boxes
            .iter()
            .flatten()
            .map(|b| (b[2] - b[0]).max(b[3] - b[1]))
            .collect();
        let start_m = if extents.is_empty() {
            1.0
        } else {
            (extents.iter().sum::<f64>() / extents.len() as f64).max(1e-3)
        };
        let index = BoxIndex::new(group_boxes.clone(), 1e-3);
        Self {
            geometry,
            members,
            group_boxes,
            index,
            span_m,
            edges: HashMap::new(),
            sorted: vec![Vec::new(); group_count],
            reach: vec![0.0; group_count],
            start_m,
        }
    }

    /// The edge of groups `a != b`, as [`closest_group_pairs`] lists it.
    fn edge(&mut self, a: usize, b: usize) -> Option<ObstacleEdge> {
        let key = (a.min(b), a.max(b));
        if let Some(e) = self.edges.get(&key) {
            return *e;
        }
        // the pieces of both groups, offered pair by pair in the all-pairs loop's order
        let mut pieces: Vec<(usize, usize)> = self.members[key.0]
            .iter()
            .map(|&k| (k, key.0))
            .chain(self.members[key.1].iter().map(|&k| (k, key.1)))
            .collect();
        pieces.sort_unstable();
        let mut slot = None;
        for (x, &(i, gi)) in pieces.iter().enumerate() {
            for &(j, gj) in &pieces[x + 1..] {
                if gi != gj {
                    self.geometry.offer(&mut slot, i, j, gi, gj);
                }
            }
        }
        self.edges.insert(key, slot);
        slot
    }

    /// Entry `k` of group `o`'s sorted edges, extending the prefix as needed; `None` past
    /// the last.
    fn sorted_edge(&mut self, o: usize, k: usize) -> Option<ObstacleEdge> {
        loop {
            if let Some(e) = self.sorted.get(o).and_then(|l| l.get(k)) {
                return Some(*e);
            }
            if o >= self.sorted.len() || self.reach[o] >= self.span_m {
                return None;
            }
            self.extend(o);
        }
    }

    /// Doubles the radius out to which group `o`'s sorted edges are known.
    fn extend(&mut self, o: usize) {
        let reach = if self.reach[o] > 0.0 {
            2.0 * self.reach[o]
        } else {
            self.start_m
        };
        let complete = reach >= self.span_m;
        self.reach[o] = if complete { self.span_m } else { reach };
        let Some(b) = self.group_boxes[o] else {
            self.reach[o] = self.span_m;
            return;
        };
        let near = self.index.within(&b, reach);
        let mut list: Vec<ObstacleEdge> = Vec::with_capacity(near.len());
        for c in near {
            if c == o {
                continue;
            }
            if let Some(e) = self.edge(o, c) {
                if complete || e.length_m <= reach - REACH_TOLERANCE_M {
                    list.push(e);
                }
            }
        }
        list.sort_by(|x, y| {
            x.length_m
                .total_cmp(&y.length_m)
                .then(x.obstacles.cmp(&y.obstacles))
        });
        self.sorted[o] = list;
    }
}

/// When the closest points are not unique (two parallel faces, as at a doorway between two
/// wall ends), moves the pair to the middle of the set of closest pairs, so the seed lies on
/// the centre line of the gap rather than at a corner. The distance is unchanged.
fn centred_pair(a: &[Point2], b: &[Point2], p: Point2, q: Point2) -> (Point2, Point2) {
    let d = (q[0] - p[0]).hypot(q[1] - p[1]);
    if d <= 1e-12 {
        return (p, q);
    }
    let n = [(q[0] - p[0]) / d, (q[1] - p[1]) / d];
    let t = [-n[1], n[0]];
    let dot = |u: Point2, v: Point2| u[0] * v[0] + u[1] * v[1];
    let tol = 1e-9 * (1.0 + d);
    // Supporting face of `a` in direction n and of `b` in direction -n, as tangent intervals.
    let face = |poly: &[Point2], dir: Point2| {
        let top = poly
            .iter()
            .map(|&v| dot(v, dir))
            .fold(f64::NEG_INFINITY, f64::max);
        poly.iter()
            .filter(|&&v| dot(v, dir) >= top - tol)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(dot(v, t)), hi.max(dot(v, t)))
            })
    };
    let (alo, ahi) = face(a, n);
    let (blo, bhi) = face(b, [-n[0], -n[1]]);
    let (lo, hi) = (alo.max(blo), ahi.min(bhi));
    if hi <= lo + tol {
        return (p, q);
    }
    let shift = 0.5 * (lo + hi) - dot(p, t);
    (
        [p[0] + shift * t[0], p[1] + shift * t[1]],
        [q[0] + shift * t[0], q[1] + shift * t[1]],
    )
}

/// Index (into `edges`) of the shortest edge among those for which `keep` holds; ties go
/// to the earliest.
fn shortest_edge(edges: &[ObstacleEdge], keep: impl Fn(&ObstacleEdge) -> bool) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (k, e) in edges.iter().enumerate() {
        if keep(e) && best.is_none_or(|b| e.length_m < edges[b].length_m) {
            best = Some(k);
        }
    }
    best
}

/// Algorithm 2 (ConnectStaticObstacles): grows the set of connecting edges `E_c` from the
/// shortest edge; each round takes, for every newly added obstacle, its shortest remaining
/// edge; when a round adds no unconnected obstacle but some remain, one is drawn at random
/// from `O \ O_con` (with `rng`, so runs are reproducible).
pub fn connect_static_obstacles(
    obstacle_count: usize,
    edges: &[ObstacleEdge],
    rng: &mut impl Rng,
) -> Vec<ObstacleEdge> {
    // "the shortest remaining edge of an obstacle, ties to the earliest listed": each
    // obstacle's edges sorted by (length, listing order) once
    let mut by_obstacle: Vec<Vec<usize>> = vec![Vec::new(); obstacle_count];
    for (k, e) in edges.iter().enumerate() {
        for o in e.obstacles {
            if let Some(list) = by_obstacle.get_mut(o) {
                list.push(k);
            }
        }
    }
    for list in &mut by_obstacle {
        list.sort_by(|&a, &b| {
            edges[a]
                .length_m
                .total_cmp(&edges[b].length_m)
                .then(a.cmp(&b))
        });
        list.dedup();
    }
    let first = shortest_edge(edges, |_| true).map(|k| (k, edges[k]));
    connect_rounds(
        obstacle_count,
        first,
        |o, j| by_obstacle.get(o)?.get(j).map(|&k| (k, edges[k])),
        rng,
    )
}

/// The rounds of Algorithm 2 from the shortest edge `first`, with `sorted(o, j)` the
/// `j`-th shortest edge of obstacle `o` (and a key naming the edge, for the taken set).
fn connect_rounds<K: std::hash::Hash + Eq>(
    obstacle_count: usize,
    first: Option<(K, ObstacleEdge)>,
    mut sorted: impl FnMut(usize, usize) -> Option<(K, ObstacleEdge)>,
    rng: &mut impl Rng,
) -> Vec<ObstacleEdge> {
    let mut taken: std::collections::HashSet<K> = Default::default();
    let mut cursor = vec![0usize; obstacle_count];
    let mut connected_edges = Vec::new();
    let Some((key, edge)) = first else {
        return connected_edges;
    };
    taken.insert(key);
    let mut added: Vec<usize> = vec![edge.obstacles[0], edge.obstacles[1]];
    let mut connected: Vec<bool> = vec![false; obstacle_count];
    for o in edge.obstacles {
        if let Some(c) = connected.get_mut(o) {
            *c = true;
        }
    }
    connected_edges.push(edge);
    while !added.is_empty() {
        let mut new: Vec<usize> = Vec::new();
        for &oi in &added {
            if oi >= obstacle_count {
                continue;
            }
            // the shortest edge of `oi` not yet taken, past the cursor
            let next = loop {
                match sorted(oi, cursor[oi]) {
                    Some((key, _)) if taken.contains(&key) => cursor[oi] += 1,
                    other => break other,
                }
            };
            let Some((key, edge)) = next else {
                continue;
            };
            taken.insert(key);
            new.push(edge.other(oi));
            connected_edges.push(edge);
        }
        added.clear();
        for o in new {
            if !connected.get(o).copied().unwrap_or(true) && !added.contains(&o) {
                added.push(o);
            }
        }
        if !added.is_empty() {
            for &o in &added {
                connected[o] = true;
            }
        } else {
            let unconnected: Vec<usize> = (0..obstacle_count).filter(|&o| !connected[o]).collect();
            if !unconnected.is_empty() {
                let o = unconnected[rng.random_range(0..unconnected.len())];
                connected[o] = true;
                added.push(o);
            }
        }
    }
    connected_edges
}

/// Algorithm 1: closest pairs, the connecting edges of Algorithm 2, and their midpoints
/// sorted from the shortest edge to the longest (`MidPointSorted`).
pub fn targeted_seeds(
    obstacles: &[ConvexPolygon],
    rng: &mut impl Rng,
) -> Vec<(Point2, ObstacleEdge)> {
    let groups: Vec<usize> = (0..obstacles.len()).collect();
    targeted_group_seeds(obstacles, &groups, obstacles.len(), rng)
}

/// [`targeted_seeds`] over obstacles made of convex pieces ([`closest_group_pairs`]): the
/// edges' obstacle indices are group indices. The result is that of
/// [`connect_static_obstacles`] over [`closest_group_pairs`], sorted, but each obstacle's
/// edges are computed only as far as Algorithm 2 reaches into its sorted list (a spatial
/// index, see `LazyEdges`): on maps of bounded density the cost grows with the number of
/// obstacles, not with its square.
pub fn targeted_group_seeds(
    pieces: &[ConvexPolygon],
    groups: &[usize],
    group_count: usize,
    rng: &mut impl Rng,
) -> Vec<(Point2, ObstacleEdge)> {
    let mut edges = LazyEdges::new(pieces, groups, group_count);
    let mut connected = connect_lazily(group_count, &mut edges, rng);
    connected.sort_by(|a, b| a.length_m.total_cmp(&b.length_m));
    connected.into_iter().map(|e| (e.midpoint(), e)).collect()
}

/// [`connect_static_obstacles`] over the edges of [`LazyEdges`]: the same rounds, the
/// same edges taken in the same order, each obstacle's sorted edges computed only as far
/// as the rounds reach into them.
fn connect_lazily(
    obstacle_count: usize,
    edges: &mut LazyEdges<'_>,
    rng: &mut impl Rng,
) -> Vec<ObstacleEdge> {
    // the shortest edge of all, ties to the earliest listed: the least of every
    // obstacle's shortest edge by (length, listing order)
    let mut first: Option<ObstacleEdge> = None;
    for o in 0..obstacle_count {
        if let Some(e) = edges.sorted_edge(o, 0) {
            let better = first.is_none_or(|f| {
                e.length_m
                    .total_cmp(&f.length_m)
                    .then(e.obstacles.cmp(&f.obstacles))
                    .is_lt()
            });
            if better {
                first = Some(e);
            }
        }
    }
    connect_rounds(
        obstacle_count,
        first.map(|e| (e.obstacles, e)),
        |o, j| edges.sorted_edge(o, j).map(|e| (e.obstacles, e)),
        rng,
    )
}
