//! Non-convex obstacles: simple polygons (possibly with holes) checked for
//! self-intersections, split into convex pieces whose union is exactly the polygon, or
//! replaced by their convex hull (the two treatments of the paper's conclusion).
//!
//! The split is a constrained Delaunay triangulation (spade, with exact predicates) of the
//! outer ring and its holes, followed by parry's Hertel-Mehlhorn merging, which removes
//! every diagonal whose removal keeps both neighbours convex: at most four times the fewest
//! convex pieces, usually the fewest. The triangles that are kept are those inside the
//! polygon (even-odd over the rings), so the union of the pieces is the polygon itself: no
//! area is added or lost and no piece crosses a hole.

use super::polygon::{bounding_scale, check_vertices, signed_area};
use super::{cross, ConvexPolygon, Point2, PolygonError, GEOMETRY_EPS};
use parry2d_f64::math::Point;
use spade::{ConstrainedDelaunayTriangulation, Triangulation};

/// The edge `k` of a ring runs from vertex `k` to vertex `k + 1` (mod the vertex count).
fn edge(ring: &[Point2], k: usize) -> [Point2; 2] {
    [ring[k], ring[(k + 1) % ring.len()]]
}

fn orient(a: Point2, b: Point2, c: Point2) -> f64 {
    cross([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]])
}

/// `true` when the closed segments `p` and `q` share a point (within `tol` metres of
/// orientation, scaled by the segment lengths).
fn segments_touch(p: [Point2; 2], q: [Point2; 2], tol: f64) -> bool {
    let d1 = orient(q[0], q[1], p[0]);
    let d2 = orient(q[0], q[1], p[1]);
    let d3 = orient(p[0], p[1], q[0]);
    let d4 = orient(p[0], p[1], q[1]);
    let lp = (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1]);
    let lq = (q[1][0] - q[0][0]).hypot(q[1][1] - q[0][1]);
    let (tp, tq) = (tol * lq.max(1e-300), tol * lp.max(1e-300));
    let sign = |d: f64, t: f64| {
        if d > t {
            1
        } else if d < -t {
            -1
        } else {
            0
        }
    };
    let (s1, s2, s3, s4) = (sign(d1, tp), sign(d2, tp), sign(d3, tq), sign(d4, tq));
    if s1 * s2 < 0 && s3 * s4 < 0 {
        return true;
    }
    let on = |a: Point2, b: Point2, c: Point2| {
        c[0] >= a[0].min(b[0]) - tol
            && c[0] <= a[0].max(b[0]) + tol
            && c[1] >= a[1].min(b[1]) - tol
            && c[1] <= a[1].max(b[1]) + tol
    };
    (s1 == 0 && on(q[0], q[1], p[0]))
        || (s2 == 0 && on(q[0], q[1], p[1]))
        || (s3 == 0 && on(p[0], p[1], q[0]))
        || (s4 == 0 && on(p[0], p[1], q[1]))
}

/// A pair of crossing (or touching) edges among `rings`: `(ring, edge)` twice, edge `k`
/// of a ring running from its vertex `k` to vertex `k + 1`. Neighbouring edges of one ring
/// count only when they fold back onto each other. A sweep over the edges' x extents, so
/// rings of thousands of edges are checked in about `n log n`.
pub fn first_crossing(rings: &[&[Point2]]) -> Option<[(usize, usize); 2]> {
    let scale = rings
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0_f64, |s, v| s.max(v[0].abs()).max(v[1].abs()))
        .max(1.0);
    let tol = 1e-12 * scale;
    let mut edges: Vec<(f64, f64, usize, usize)> = Vec::new();
    for (r, ring) in rings.iter().enumerate() {
        for k in 0..ring.len() {
            let [a, b] = edge(ring, k);
            edges.push((a[0].min(b[0]), a[0].max(b[0]), r, k));
        }
    }
    edges.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut active: Vec<usize> = Vec::new();
    for (i, &(xmin, _, r, k)) in edges.iter().enumerate() {
        active.retain(|&j| edges[j].1 >= xmin - tol);
        let e = edge(rings[r], k);
        for &j in &active {
            let (_, _, r2, k2) = edges[j];
            let f = edge(rings[r2], k2);
            let n = rings[r].len();
            let adjacent = r == r2 && ((k + 1) % n == k2 || (k2 + 1) % n == k);
            let hit = if adjacent {
                // neighbours share a vertex: they fail only by folding back (collinear,
                // opposite directions)
                let (shared, a, b) = if (k + 1) % n == k2 {
                    (e[1], e[0], f[1])
                } else {
                    (e[0], e[1], f[0])
                };
                let u = [a[0] - shared[0], a[1] - shared[1]];
                let v = [b[0] - shared[0], b[1] - shared[1]];
                let (lu, lv) = (u[0].hypot(u[1]), v[0].hypot(v[1]));
                n > 3 && cross(u, v).abs() <= 1e-12 * lu * lv && u[0] * v[0] + u[1] * v[1] > 0.0
            } else {
                segments_touch(e, f, tol)
            };
            if hit {
                let (a, b) = ((r2, k2), (r, k));
                return Some(if a <= b { [a, b] } else { [b, a] });
            }
        }
        active.push(i);
    }
    None
}

/// Checks that `ring` is a usable simple polygon: at least three finite vertices, no
/// repeated consecutive vertex, positive area, no two edges crossing or touching
/// ([`PolygonError::SelfIntersecting`] names the two edges).
pub fn check_simple(ring: &[Point2]) -> Result<(), PolygonError> {
    check_vertices(ring)?;
    let area = signed_area(ring);
    let scale = bounding_scale(ring);
    for k in 0..ring.len() {
        let [a, b] = edge(ring, k);
        if (b[0] - a[0]).hypot(b[1] - a[1]) <= GEOMETRY_EPS * scale {
            return Err(PolygonError::Degenerate {
                area_m2: area.abs(),
                index: k,
            });
        }
    }
    if let Some([(_, a), (_, b)]) = first_crossing(&[ring]) {
        return Err(PolygonError::SelfIntersecting { edges: [a, b] });
    }
    if area.abs() <= GEOMETRY_EPS * scale * scale {
        return Err(PolygonError::Degenerate {
            area_m2: area,
            index: 0,
        });
    }
    Ok(())
}

/// The ring without vertices that lie on the line through their neighbours (relative
/// tolerance `1e-12`): the polygon is the same.
pub fn drop_collinear(ring: &[Point2]) -> Vec<Point2> {
    let mut out: Vec<Point2> = ring.to_vec();
    let mut changed = true;
    while changed && out.len() > 3 {
        changed = false;
        let n = out.len();
        for i in 0..n {
            let (a, b, c) = (out[(i + n - 1) % n], out[i], out[(i + 1) % n]);
            let u = [b[0] - a[0], b[1] - a[1]];
            let v = [c[0] - b[0], c[1] - b[1]];
            let (lu, lv) = (u[0].hypot(u[1]), v[0].hypot(v[1]));
            if cross(u, v).abs() <= 1e-12 * lu * lv && u[0] * v[0] + u[1] * v[1] > 0.0 {
                out.remove(i);
                changed = true;
                break;
            }
        }
    }
    out
}

/// `true` when `p` lies inside the polygon of `rings` by the even-odd rule.
pub fn inside_even_odd(rings: &[&[Point2]], p: Point2) -> bool {
    let mut inside = false;
    for ring in rings {
        let n = ring.len();
        for k in 0..n {
            let (a, b) = (ring[k], ring[(k + 1) % n]);
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if p[0] < x {
                    inside = !inside;
                }
            }
        }
    }
    inside
}

/// Splits the simple polygon `outer` (either winding) with the simple `holes` inside it
/// into convex pieces whose union is exactly the polygon: a constrained Delaunay
/// triangulation of the rings (spade), the triangles inside the polygon kept, then merged
/// by Hertel-Mehlhorn (parry). The rings must not cross or touch each other (check with
/// [`first_crossing`]); a crossing found while triangulating is reported as
/// [`PolygonError::SelfIntersecting`] with edge numbers counted over the rings in order.
pub fn convex_pieces(
    outer: &[Point2],
    holes: &[Vec<Point2>],
) -> Result<Vec<ConvexPolygon>, PolygonError> {
    let mut rings: Vec<Vec<Point2>> = vec![drop_collinear(outer)];
    rings.extend(holes.iter().map(|h| drop_collinear(h)));
    let mut cdt: ConstrainedDelaunayTriangulation<spade::Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let mut base = 0;
    for ring in &rings {
        let mut handles = Vec::with_capacity(ring.len());
        for (k, v) in ring.iter().enumerate() {
            let h = cdt.insert(spade::Point2::new(v[0], v[1])).map_err(|_| {
                PolygonError::NonFinite {
                    index: base + k,
                    x: v[0],
                    y: v[1],
                }
            })?;
            handles.push(h);
        }
        for k in 0..ring.len() {
            let (a, b) = (handles[k], handles[(k + 1) % ring.len()]);
            if a == b || cdt.try_add_constraint(a, b).is_empty() {
                return Err(PolygonError::SelfIntersecting {
                    edges: [base + k, base + k],
                });
            }
        }
        base += ring.len();
    }
    let refs: Vec<&[Point2]> = rings.iter().map(|r| r.as_slice()).collect();
    let vertices: Vec<Point<f64>> = cdt
        .vertices()
        .map(|v| Point::new(v.position().x, v.position().y))
        .collect();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    for face in cdt.inner_faces() {
        let [a, b, c] = face.vertices();
        let (pa, pb, pc) = (a.position(), b.position(), c.position());
        let centre = [(pa.x + pb.x + pc.x) / 3.0, (pa.y + pb.y + pc.y) / 3.0];
        if inside_even_odd(&refs, centre) {
            // spade's inner faces are counter-clockwise, as Hertel-Mehlhorn needs
            triangles.push([
                a.fix().index() as u32,
                b.fix().index() as u32,
                c.fix().index() as u32,
            ]);
        }
    }
    parry2d_f64::transformation::hertel_mehlhorn(&vertices, &triangles)
        .into_iter()
        .map(|piece| {
            let v: Vec<Point2> = piece.iter().map(|p| [p.x, p.y]).collect();
            ConvexPolygon::new(&v)
        })
        .collect()
}

/// The convex hull of the vertices (parry's), counter-clockwise.
pub fn convex_hull(points: &[Point2]) -> Result<ConvexPolygon, PolygonError> {
    let pts: Vec<Point<f64>> = points.iter().map(|v| Point::new(v[0], v[1])).collect();
    // parry asserts on a cloud of coinciding points: refuse those first
    let scale = bounding_scale(points);
    if points.len() < 3 || scale <= 1e-12 {
        return Err(PolygonError::TooFewVertices(points.len()));
    }
    let hull: Vec<Point2> = parry2d_f64::transformation::convex_hull(&pts)
        .iter()
        .map(|p| [p.x, p.y])
        .collect();
    ConvexPolygon::new(&hull)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(pieces: &[ConvexPolygon]) -> f64 {
        pieces.iter().map(|p| p.area()).sum()
    }

    #[test]
    fn l_and_u_split_exactly() {
        let l = [
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ];
        check_simple(&l).unwrap();
        let pieces = convex_pieces(&l, &[]).unwrap();
        assert_eq!(pieces.len(), 2);
        assert!((area(&pieces) - 5.0).abs() < 1e-12);
        let mut u: Vec<Point2> = vec![
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 3.0],
            [2.0, 3.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ];
        u.reverse();
        let pieces = convex_pieces(&u, &[]).unwrap();
        assert_eq!(pieces.len(), 3);
        assert!((area(&pieces) - 7.0).abs() < 1e-12);
        // no piece covers the bay
        assert!(pieces.iter().all(|p| !p.contains([1.5, 2.0], 1e-9)));
    }

    #[test]
    fn holes_stay_free() {
        let outer = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]];
        let hole = vec![[1.0, 1.0], [1.0, 3.0], [3.0, 3.0], [3.0, 1.0]];
        let pieces = convex_pieces(&outer, &[hole]).unwrap();
        assert!((area(&pieces) - 12.0).abs() < 1e-9);
        assert!(pieces.iter().all(|p| !p.contains([2.0, 2.0], 1e-9)));
    }

    #[test]
    fn crossings_are_named() {
        let bowtie = [[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]];
        assert_eq!(
            check_simple(&bowtie),
            Err(PolygonError::SelfIntersecting { edges: [0, 2] })
        );
        let touching = [[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [2.0, 0.0], [0.0, 2.0]];
        assert!(matches!(
            check_simple(&touching),
            Err(PolygonError::SelfIntersecting { .. })
        ));
        let hull = convex_hull(&[[0.0, 0.0], [3.0, 0.0], [1.0, 1.0], [0.0, 3.0]]).unwrap();
        assert!((hull.area() - 4.5).abs() < 1e-12);
    }
}
