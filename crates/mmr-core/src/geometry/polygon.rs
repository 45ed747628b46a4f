//! Convex polygons in vertex form (V-polygons) and their basic measures.

use super::{cross, Point2, GEOMETRY_EPS};
use thiserror::Error;

/// Why a vertex list is not a usable convex polygon.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PolygonError {
    /// Fewer than three vertices.
    #[error("a polygon needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    /// A coordinate is NaN or infinite.
    #[error("vertex {index} has a non-finite coordinate ({x}, {y})")]
    NonFinite {
        /// Index of the offending vertex.
        index: usize,
        /// Its x coordinate (metres).
        x: f64,
        /// Its y coordinate (metres).
        y: f64,
    },
    /// Zero (or numerically zero) area, or repeated vertices.
    #[error("the polygon is degenerate (area {area_m2:.3e} m^2, or repeated/collinear vertices at index {index})")]
    Degenerate {
        /// Signed area of the vertex list (square metres).
        area_m2: f64,
        /// A vertex index where degeneracy was found.
        index: usize,
    },
    /// The vertices do not form a convex polygon (a reflex corner or a self-intersection).
    #[error("the polygon is not convex (reflex or self-intersecting corner at vertex {index})")]
    NonConvex {
        /// The vertex index where convexity fails.
        index: usize,
    },
    /// Two edges of a polygon cross or touch (edge `k` runs from vertex `k` to `k + 1`).
    #[error("the polygon intersects itself: edge {} crosses edge {} (edge k joins vertex k to vertex k + 1, the last edge back to vertex 0)", edges[0], edges[1])]
    SelfIntersecting {
        /// The two crossing edges, lower index first.
        edges: [usize; 2],
    },
}

/// A convex polygon stored counter-clockwise, without repeated or collinear vertices.
///
/// Built by [`ConvexPolygon::new`], which accepts either winding and rejects
/// non-convex or degenerate input with a [`PolygonError`].
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPolygon {
    vertices: Vec<Point2>,
}

impl ConvexPolygon {
    /// Validates `vertices` (either winding) and stores them counter-clockwise.
    ///
    /// Collinear middle vertices are dropped; repeated vertices, zero area, reflex
    /// corners or a winding number other than one are errors.
    pub fn new(vertices: &[Point2]) -> Result<Self, PolygonError> {
        check_vertices(vertices)?;
        let area = signed_area(vertices);
        let scale = bounding_scale(vertices);
        if area.abs() <= GEOMETRY_EPS * scale * scale {
            return Err(PolygonError::Degenerate {
                area_m2: area,
                index: 0,
            });
        }
        let mut ccw: Vec<Point2> = vertices.to_vec();
        if area < 0.0 {
            ccw.reverse();
        }
        let n = ccw.len();
        // Remove collinear middle vertices, detect repeats and reflex corners.
        let mut kept = Vec::with_capacity(n);
        for i in 0..n {
            let prev = ccw[(i + n - 1) % n];
            let cur = ccw[i];
            let next = ccw[(i + 1) % n];
            let e1 = [cur[0] - prev[0], cur[1] - prev[1]];
            let e2 = [next[0] - cur[0], next[1] - cur[1]];
            let l1 = (e1[0] * e1[0] + e1[1] * e1[1]).sqrt();
            let l2 = (e2[0] * e2[0] + e2[1] * e2[1]).sqrt();
            if l1 <= GEOMETRY_EPS * scale || l2 <= GEOMETRY_EPS * scale {
                return Err(PolygonError::Degenerate {
                    area_m2: area.abs(),
                    index: i,
                });
            }
            let c = cross(e1, e2) / (l1 * l2);
            if c < -1e-9 {
                return Err(PolygonError::NonConvex { index: i });
            }
            if c > 1e-9 {
                kept.push(cur);
            } else if e1[0] * e2[0] + e1[1] * e2[1] < 0.0 {
                // A spike back along the previous edge.
                return Err(PolygonError::NonConvex { index: i });
            }
        }
        if kept.len() < 3 {
            return Err(PolygonError::Degenerate {
                area_m2: area.abs(),
                index: 0,
            });
        }
        // The total turning of a simple convex polygon is exactly 2*pi; a star-shaped
        // self-intersecting list turns 4*pi or more while every corner still turns left.
        let m = kept.len();
        let mut turning = 0.0;
        for i in 0..m {
            let a = kept[(i + m - 1) % m];
            let b = kept[i];
            let c = kept[(i + 1) % m];
            let e1 = [b[0] - a[0], b[1] - a[1]];
            let e2 = [c[0] - b[0], c[1] - b[1]];
            turning += cross(e1, e2).atan2(e1[0] * e2[0] + e1[1] * e2[1]);
        }
        if (turning - 2.0 * std::f64::consts::PI).abs() > 1e-6 {
            return Err(PolygonError::NonConvex { index: 0 });
        }
        Ok(Self { vertices: kept })
    }

    /// The vertices, counter-clockwise (metres).
    pub fn vertices(&self) -> &[Point2] {
        &self.vertices
    }

    /// Area in square metres.
    pub fn area(&self) -> f64 {
        signed_area(&self.vertices)
    }

    /// Vertex average (metres); inside the polygon because it is convex.
    pub fn centroid_of_vertices(&self) -> Point2 {
        let n = self.vertices.len() as f64;
        let (sx, sy) = self
            .vertices
            .iter()
            .fold((0.0, 0.0), |(sx, sy), v| (sx + v[0], sy + v[1]));
        [sx / n, sy / n]
    }

    /// `true` when `p` lies inside or on the boundary (within `tolerance` metres).
    pub fn contains(&self, p: Point2, tolerance: f64) -> bool {
        let n = self.vertices.len();
        (0..n).all(|i| {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            let e = [b[0] - a[0], b[1] - a[1]];
            let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
            cross(e, [p[0] - a[0], p[1] - a[1]]) / len >= -tolerance
        })
    }

    /// Euclidean distance from `p` to the polygon (zero inside), metres.
    pub fn distance_to_point(&self, p: Point2) -> f64 {
        if self.contains(p, 0.0) {
            return 0.0;
        }
        let q = self.closest_boundary_point(p);
        ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt()
    }

    /// The point of the boundary nearest to `p` (metres).
    pub fn closest_boundary_point(&self, p: Point2) -> Point2 {
        let n = self.vertices.len();
        let mut best = self.vertices[0];
        let mut best_d2 = f64::INFINITY;
        for i in 0..n {
            let q = closest_point_on_segment(p, self.vertices[i], self.vertices[(i + 1) % n]);
            let d2 = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
            if d2 < best_d2 {
                best_d2 = d2;
                best = q;
            }
        }
        best
    }

    /// Axis-aligned bounding box `[xmin, ymin, xmax, ymax]` (metres).
    pub fn bounding_box(&self) -> [f64; 4] {
        self.vertices.iter().fold(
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
        )
    }

    /// The same polygon as a parry shape, for independent collision checks.
    pub fn to_parry(&self) -> Option<parry2d_f64::shape::ConvexPolygon> {
        let pts: Vec<parry2d_f64::math::Point<f64>> = self
            .vertices
            .iter()
            .map(|v| parry2d_f64::math::Point::new(v[0], v[1]))
            .collect();
        parry2d_f64::shape::ConvexPolygon::from_convex_polyline(pts)
    }
}

/// Closest point to `p` on the segment `a`-`b`.
pub fn closest_point_on_segment(p: Point2, a: Point2, b: Point2) -> Point2 {
    let e = [b[0] - a[0], b[1] - a[1]];
    let l2 = e[0] * e[0] + e[1] * e[1];
    if l2 <= 0.0 {
        return a;
    }
    let t = (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / l2).clamp(0.0, 1.0);
    [a[0] + t * e[0], a[1] + t * e[1]]
}

/// Signed area (positive for counter-clockwise), square metres.
pub fn signed_area(vertices: &[Point2]) -> f64 {
    let n = vertices.len();
    let mut s = 0.0;
    for i in 0..n {
        let a = vertices[i];
        let b = vertices[(i + 1) % n];
        s += a[0] * b[1] - a[1] * b[0];
    }
    0.5 * s
}

/// At least three vertices, every coordinate finite (the checks every polygon of a
/// scenario starts with).
pub(crate) fn check_vertices(vertices: &[Point2]) -> Result<(), PolygonError> {
    if vertices.len() < 3 {
        return Err(PolygonError::TooFewVertices(vertices.len()));
    }
    for (index, v) in vertices.iter().enumerate() {
        if !v[0].is_finite() || !v[1].is_finite() {
            return Err(PolygonError::NonFinite {
                index,
                x: v[0],
                y: v[1],
            });
        }
    }
    Ok(())
}

/// The larger side of the bounding box (m, at least 1e-12): the scale of the relative
/// tolerances.
pub(crate) fn bounding_scale(vertices: &[Point2]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in vertices {
        for k in 0..2 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_both_windings_and_drops_collinear_vertices() {
        let cw = [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.5], [1.0, 0.0]];
        let p = ConvexPolygon::new(&cw).unwrap();
        assert_eq!(p.vertices().len(), 4);
        assert!((p.area() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rejects_reflex_star_and_degenerate() {
        let reflex = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]];
        assert!(matches!(
            ConvexPolygon::new(&reflex),
            Err(PolygonError::NonConvex { .. })
        ));
        let star: Vec<Point2> = (0..5)
            .map(|k| {
                let a = k as f64 * 4.0 * std::f64::consts::PI / 5.0;
                [a.cos(), a.sin()]
            })
            .collect();
        assert!(matches!(
            ConvexPolygon::new(&star),
            Err(PolygonError::NonConvex { .. })
        ));
        let line = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert!(matches!(
            ConvexPolygon::new(&line),
            Err(PolygonError::Degenerate { .. })
        ));
        let nan = [[0.0, 0.0], [f64::NAN, 0.0], [0.0, 1.0]];
        assert!(matches!(
            ConvexPolygon::new(&nan),
            Err(PolygonError::NonFinite { index: 1, .. })
        ));
    }
}
