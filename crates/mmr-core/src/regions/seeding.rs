//! Targeted seeds in narrow gaps: the paper's Algorithm 1 (seed point generation) and
//! Algorithm 2 (ConnectStaticObstacles), exactly as stated there.

use crate::geometry::{ConvexPolygon, Point2};
use parry2d_f64::math::Isometry;
use parry2d_f64::query::{self, ClosestPoints};
use rand::Rng;
use serde::Serialize;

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
    let shapes: Vec<Option<parry2d_f64::shape::ConvexPolygon>> =
        pieces.iter().map(|o| o.to_parry()).collect();
    let boxes: Vec<[f64; 4]> = pieces.iter().map(|p| p.bounding_box()).collect();
    let id = Isometry::identity();
    let pair_of = |i: usize, j: usize| -> (Point2, Point2) {
        let pair = match (&shapes[i], &shapes[j]) {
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
    };
    let g = group_count;
    let mut best: Vec<Option<ObstacleEdge>> = vec![None; g * g];
    for i in 0..pieces.len() {
        for j in (i + 1)..pieces.len() {
            let (gi, gj) = (groups[i], groups[j]);
            if gi == gj || gi >= g || gj >= g {
                continue;
            }
            let (lo, hi, a, b) = if gi < gj {
                (gi, gj, i, j)
            } else {
                (gj, gi, j, i)
            };
            let slot = &mut best[lo * g + hi];
            if let Some(e) = slot {
                // boxes further apart than the best pair so far cannot do better
                let (ba, bb) = (boxes[a], boxes[b]);
                let dx = (ba[0] - bb[2]).max(bb[0] - ba[2]).max(0.0);
                let dy = (ba[1] - bb[3]).max(bb[1] - ba[3]).max(0.0);
                if dx.hypot(dy) >= e.length_m {
                    continue;
                }
            }
            let (p, q) = pair_of(a, b);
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
    best.into_iter().flatten().collect()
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
    // obstacle's edges sorted by (length, listing order) once, a cursor past the taken ones
    let mut taken = vec![false; edges.len()];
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
    let mut cursor = vec![0usize; obstacle_count];
    let mut connected_edges = Vec::new();
    let Some(first) = shortest_edge(edges, |_| true) else {
        return connected_edges;
    };
    taken[first] = true;
    let edge = edges[first];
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
            let Some(list) = by_obstacle.get(oi) else {
                continue;
            };
            while cursor[oi] < list.len() && taken[list[cursor[oi]]] {
                cursor[oi] += 1;
            }
            let Some(&k) = list.get(cursor[oi]) else {
                continue;
            };
            taken[k] = true;
            let edge = edges[k];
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
/// edges' obstacle indices are group indices.
pub fn targeted_group_seeds(
    pieces: &[ConvexPolygon],
    groups: &[usize],
    group_count: usize,
    rng: &mut impl Rng,
) -> Vec<(Point2, ObstacleEdge)> {
    let edges = closest_group_pairs(pieces, groups, group_count);
    let mut connected = connect_static_obstacles(group_count, &edges, rng);
    connected.sort_by(|a, b| a.length_m.total_cmp(&b.length_m));
    connected.into_iter().map(|e| (e.midpoint(), e)).collect()
}
