//! Convex polygons as intersections of half-planes (H-polygons, `A x <= b`).

use super::polygon::ConvexPolygon;
use super::{cross, Point2};

/// One half-plane `a . x <= b` with a unit normal `a` (so `b - a . x` is a distance in metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    /// Unit outward normal.
    pub normal: Point2,
    /// Offset: the signed distance of the line from the origin along `normal` (metres).
    pub offset: f64,
}

impl HalfPlane {
    /// Builds a half-plane from any non-zero normal, normalising the row.
    /// Returns `None` for a zero or non-finite normal.
    pub fn new(normal: Point2, offset: f64) -> Option<Self> {
        let len = (normal[0] * normal[0] + normal[1] * normal[1]).sqrt();
        if !(len.is_finite() && len > 0.0 && offset.is_finite()) {
            return None;
        }
        Some(Self {
            normal: [normal[0] / len, normal[1] / len],
            offset: offset / len,
        })
    }

    /// Signed distance of `p` beyond the line (positive outside), metres.
    pub fn violation(&self, p: Point2) -> f64 {
        self.normal[0] * p[0] + self.normal[1] * p[1] - self.offset
    }
}

/// Clips a convex polygon (counter-clockwise vertex list) by one half-plane
/// (Sutherland–Hodgman for a single edge). The result stays counter-clockwise.
pub fn clip_by_half_plane(vertices: &[Point2], h: &HalfPlane) -> Vec<Point2> {
    let n = vertices.len();
    let mut out = Vec::with_capacity(n + 1);
    for i in 0..n {
        let a = vertices[i];
        let b = vertices[(i + 1) % n];
        let da = h.violation(a);
        let db = h.violation(b);
        if da <= 0.0 {
            out.push(a);
        }
        if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
            let t = da / (da - db);
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    out
}

/// The vertices of `{x : A x <= b}` inside the box `bounds = [xmin, ymin, xmax, ymax]`,
/// counter-clockwise, with vertices closer than `1e-12` m merged.
pub fn vertices_of(half_planes: &[HalfPlane], bounds: [f64; 4]) -> Vec<Point2> {
    let mut poly = vec![
        [bounds[0], bounds[1]],
        [bounds[2], bounds[1]],
        [bounds[2], bounds[3]],
        [bounds[0], bounds[3]],
    ];
    for h in half_planes {
        poly = clip_by_half_plane(&poly, h);
        if poly.is_empty() {
            return poly;
        }
    }
    let mut merged: Vec<Point2> = Vec::with_capacity(poly.len());
    for p in poly {
        if merged
            .last()
            .is_none_or(|q: &Point2| (q[0] - p[0]).hypot(q[1] - p[1]) > 1e-12)
        {
            merged.push(p);
        }
    }
    while merged.len() > 1 {
        let (f, l) = (merged[0], merged[merged.len() - 1]);
        if (f[0] - l[0]).hypot(f[1] - l[1]) <= 1e-12 {
            merged.pop();
        } else {
            break;
        }
    }
    merged
}

/// Closest pair between two disjoint convex polygons (counter-clockwise vertex lists):
/// `(point on p, point on q, distance)`. Exact: the minimum over every vertex–edge pair.
/// When the polygons overlap the distance returned is that of the nearest boundaries,
/// so call [`convex_polygons_intersect`] first where overlap is possible.
pub fn closest_points(p: &[Point2], q: &[Point2]) -> (Point2, Point2, f64) {
    let mut best = (p[0], q[0], f64::INFINITY);
    let mut consider = |a: Point2, b: Point2| {
        let d = (a[0] - b[0]).hypot(a[1] - b[1]);
        if d < best.2 {
            best = (a, b, d);
        }
    };
    for (i, &v) in p.iter().enumerate() {
        let _ = i;
        for j in 0..q.len() {
            let c = super::polygon::closest_point_on_segment(v, q[j], q[(j + 1) % q.len()]);
            consider(v, c);
        }
    }
    for &v in q {
        for i in 0..p.len() {
            let c = super::polygon::closest_point_on_segment(v, p[i], p[(i + 1) % p.len()]);
            consider(c, v);
        }
    }
    best
}

/// Separating-axis test for two convex counter-clockwise polygons (touching counts as
/// intersecting).
pub fn convex_polygons_intersect(p: &[Point2], q: &[Point2]) -> bool {
    fn separated_by_edges_of(p: &[Point2], q: &[Point2]) -> bool {
        let n = p.len();
        (0..n).any(|i| {
            let a = p[i];
            let b = p[(i + 1) % n];
            let e = [b[0] - a[0], b[1] - a[1]];
            q.iter().all(|v| cross(e, [v[0] - a[0], v[1] - a[1]]) < 0.0)
        })
    }
    !(separated_by_edges_of(p, q) || separated_by_edges_of(q, p))
}

/// Half-planes of a convex polygon, one per edge, normals pointing out.
pub fn half_planes_of(polygon: &ConvexPolygon) -> Vec<HalfPlane> {
    let v = polygon.vertices();
    let n = v.len();
    (0..n)
        .filter_map(|i| {
            let a = v[i];
            let b = v[(i + 1) % n];
            let normal = [b[1] - a[1], -(b[0] - a[0])];
            HalfPlane::new(normal, normal[0] * a[0] + normal[1] * a[1])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_clipped_by_diagonal_is_a_triangle() {
        let h = HalfPlane::new([1.0, 1.0], 1.0).unwrap();
        let v = vertices_of(&[h], [0.0, 0.0, 1.0, 1.0]);
        assert_eq!(v.len(), 3);
        assert!((super::super::polygon::signed_area(&v) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn closest_points_of_two_squares() {
        let a = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let b = [[3.0, 0.5], [4.0, 0.5], [4.0, 1.5], [3.0, 1.5]];
        let (pa, pb, d) = closest_points(&a, &b);
        assert!((d - 2.0).abs() < 1e-12);
        assert!((pa[0] - 1.0).abs() < 1e-12 && (pb[0] - 3.0).abs() < 1e-12);
        assert!(!convex_polygons_intersect(&a, &b));
        let c = [[0.5, 0.5], [2.0, 0.5], [2.0, 2.0]];
        assert!(convex_polygons_intersect(&a, &c));
    }
}
