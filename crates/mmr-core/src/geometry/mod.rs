//! Planar geometry: convex polygons in vertex and half-plane form, closest points,
//! and conversions to parry shapes for independent collision checks.

pub mod decompose;
pub mod halfspace;
pub mod polygon;

pub use halfspace::{
    clip_by_half_plane, closest_points, convex_polygons_intersect, half_planes_of, vertices_of,
    HalfPlane,
};
pub use polygon::{ConvexPolygon, PolygonError};

/// A point or vector in the plane, `[x, y]` in metres.
pub type Point2 = [f64; 2];

/// Relative tolerance used to call a polygon degenerate.
pub const GEOMETRY_EPS: f64 = 1e-9;

/// The z component of the cross product of two planar vectors.
#[inline]
pub fn cross(a: Point2, b: Point2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
