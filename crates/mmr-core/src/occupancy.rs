//! Occupancy-grid maps in the ROS `map_server` format: a YAML file naming a PGM or PNG
//! image (relative to the YAML), its `resolution` (m per cell), the pose `origin`
//! `[x, y, yaw]` of the lower-left pixel, `negate`, `occupied_thresh`, `free_thresh` and
//! `mode` (`trinary` by default, `scale`, `raw`), read with the ROS semantics.
//!
//! The occupied cells (and the unknown ones, unless told otherwise) become outlines: the
//! boundary of every 4-connected group of cells (its outer ring and its holes), simplified
//! within a tolerance by chords that only ever move the boundary outwards, into free cells
//! no further than the tolerance from an occupied one. So the outlines cover every
//! occupied cell, and the convex pieces of their split ([`crate::geometry::decompose`])
//! cover exactly the outlines.

use crate::geometry::{cross, Point2};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a map could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MapError {
    /// A file could not be read.
    #[error("cannot read map file {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The YAML is not a `map_server` map description.
    #[error("{path}: {message}")]
    Yaml {
        /// The YAML file.
        path: String,
        /// What is wrong (with line and column where known).
        message: String,
    },
    /// A field of the YAML is out of its range.
    #[error("{path}: field `{field}`: {message}")]
    InvalidValue {
        /// The YAML file.
        path: String,
        /// The field.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// The image could not be decoded.
    #[error("map image {path}: {message}")]
    Image {
        /// The image file.
        path: String,
        /// The decoder's message.
        message: String,
    },
    /// The outline of the cells around a cell could not be turned into polygons.
    #[error("{source_name}: the occupied cells around cell (column {column}, row {row} from the top) give no usable polygon: {message}")]
    Contour {
        /// The map (its YAML file).
        source_name: String,
        /// Image column of a cell of the group.
        column: usize,
        /// Image row (from the top) of a cell of the group.
        row: usize,
        /// What is wrong.
        message: String,
    },
}

/// `negate` as ROS files write it: `0`/`1` or `false`/`true`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(untagged)]
enum Flag {
    Int(i64),
    Bool(bool),
}

/// How pixel values become occupancy (ROS `mode`).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum MapMode {
    /// Occupied above `occupied_thresh`, free below `free_thresh`, unknown between.
    #[default]
    Trinary,
    /// As trinary, and fully transparent pixels are unknown.
    Scale,
    /// The pixel value is the occupancy in percent (0..=100); other values are unknown.
    Raw,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapYaml {
    image: String,
    resolution: f64,
    origin: Vec<f64>,
    #[serde(default = "no_flag")]
    negate: Flag,
    #[serde(default = "default_occupied")]
    occupied_thresh: f64,
    #[serde(default = "default_free")]
    free_thresh: f64,
    #[serde(default)]
    mode: MapMode,
}

fn no_flag() -> Flag {
    Flag::Int(0)
}
fn default_occupied() -> f64 {
    0.65
}
fn default_free() -> f64 {
    0.196
}

/// The state of one cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cell {
    /// Known free.
    Free,
    /// Known occupied.
    Occupied,
    /// Not observed.
    Unknown,
}

/// A grid of cells with its place in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Cell size (m).
    pub resolution_m: f64,
    /// World pose `[x, y, yaw]` (m, m, rad) of the lower-left corner of the lower-left cell.
    pub origin: [f64; 3],
    /// Row-major cells, row 0 at the top (as in the image).
    pub cells: Vec<Cell>,
    /// What the grid was read from (the YAML file, or `<array>`), for messages.
    pub source: String,
}

/// Largest accepted image side (cells): a 20 km map at 1 cm is far beyond any floor.
pub const MAX_SIDE_CELLS: usize = 20_000;

fn invalid(path: &str, field: &str, message: String) -> MapError {
    MapError::InvalidValue {
        path: path.to_string(),
        field: field.to_string(),
        message,
    }
}

impl OccupancyGrid {
    /// Reads a `map_server` YAML file and its image (path relative to the YAML).
    pub fn from_yaml_file(path: &Path) -> Result<Self, MapError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| MapError::Io {
            path: name.clone(),
            message: e.to_string(),
        })?;
        let y: MapYaml = serde_yaml_ng::from_str(&text).map_err(|e| MapError::Yaml {
            path: name.clone(),
            message: e.to_string(),
        })?;
        if !(y.resolution.is_finite() && y.resolution >= 1e-4 && y.resolution <= 10.0) {
            return Err(invalid(
                &name,
                "resolution",
                format!(
                    "{} is out of range: must be in [1e-4, 10] m per cell",
                    y.resolution
                ),
            ));
        }
        if y.origin.len() != 3 || y.origin.iter().any(|v| !v.is_finite() || v.abs() > 1e4) {
            return Err(invalid(
                &name,
                "origin",
                format!(
                    "{:?} must be [x, y, yaw], finite, within 1e4 m (rad)",
                    y.origin
                ),
            ));
        }
        for (field, v) in [
            ("occupied_thresh", y.occupied_thresh),
            ("free_thresh", y.free_thresh),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(invalid(
                    &name,
                    field,
                    format!("{v} is out of range: must be in [0, 1]"),
                ));
            }
        }
        if y.free_thresh > y.occupied_thresh {
            return Err(invalid(
                &name,
                "free_thresh",
                format!(
                    "{} is above occupied_thresh {}",
                    y.free_thresh, y.occupied_thresh
                ),
            ));
        }
        let negate = match y.negate {
            Flag::Int(0) | Flag::Bool(false) => false,
            Flag::Int(1) | Flag::Bool(true) => true,
            Flag::Int(v) => return Err(invalid(&name, "negate", format!("{v}: must be 0 or 1"))),
        };
        let image_path: PathBuf = match path.parent() {
            Some(dir) => dir.join(&y.image),
            None => PathBuf::from(&y.image),
        };
        let image_name = image_path.display().to_string();
        let bytes = std::fs::read(&image_path).map_err(|e| MapError::Io {
            path: image_name.clone(),
            message: e.to_string(),
        })?;
        let decoded = image::load_from_memory(&bytes).map_err(|e| MapError::Image {
            path: image_name.clone(),
            message: e.to_string(),
        })?;
        let (w, h) = (decoded.width() as usize, decoded.height() as usize);
        if w == 0 || h == 0 || w > MAX_SIDE_CELLS || h > MAX_SIDE_CELLS {
            return Err(MapError::Image {
                path: image_name,
                message: format!("{w} x {h} pixels: each side must be in [1, {MAX_SIDE_CELLS}]"),
            });
        }
        let rgba = decoded.to_rgba8();
        let has_alpha = decoded.color().has_alpha();
        let channels = if decoded.color().has_color() { 3 } else { 1 };
        let cells = rgba
            .pixels()
            .map(|p| {
                let [r, g, b, a] = p.0;
                let value = if channels == 3 {
                    (f64::from(r) + f64::from(g) + f64::from(b)) / 3.0
                } else {
                    f64::from(r)
                };
                classify(
                    value,
                    has_alpha.then_some(a),
                    negate,
                    y.occupied_thresh,
                    y.free_thresh,
                    y.mode,
                )
            })
            .collect();
        Ok(OccupancyGrid {
            width: w,
            height: h,
            resolution_m: y.resolution,
            origin: [y.origin[0], y.origin[1], y.origin[2]],
            cells,
            source: name,
        })
    }

    /// A grid from cells given in memory (row-major, row 0 at the top), checked like a map
    /// file's fields: `resolution_m` in `[1e-4, 10]` m, `origin` finite within `1e4`,
    /// `width * height == cells.len()`, each side in `[1, MAX_SIDE_CELLS]`. `source` names
    /// the grid in messages.
    pub fn from_cells(
        width: usize,
        height: usize,
        resolution_m: f64,
        origin: [f64; 3],
        cells: Vec<Cell>,
        source: &str,
    ) -> Result<Self, MapError> {
        if !(resolution_m.is_finite() && (1e-4..=10.0).contains(&resolution_m)) {
            return Err(invalid(
                source,
                "resolution",
                format!("{resolution_m} is out of range: must be in [1e-4, 10] m per cell"),
            ));
        }
        if origin.iter().any(|v| !v.is_finite() || v.abs() > 1e4) {
            return Err(invalid(
                source,
                "origin",
                format!("{origin:?} must be finite, within 1e4 m (rad)"),
            ));
        }
        if width == 0
            || height == 0
            || width > MAX_SIDE_CELLS
            || height > MAX_SIDE_CELLS
            || width * height != cells.len()
        {
            return Err(invalid(
                source,
                "cells",
                format!(
                    "{width} x {height} cells ({} given): each side must be in [1, {MAX_SIDE_CELLS}]",
                    cells.len()
                ),
            ));
        }
        Ok(OccupancyGrid {
            width,
            height,
            resolution_m,
            origin,
            cells,
            source: source.to_string(),
        })
    }

    /// The cell at image column `c` and image row `r` (row 0 at the top).
    pub fn cell(&self, c: usize, r: usize) -> Cell {
        self.cells[r * self.width + c]
    }

    /// World position (m) of a point given in cell units from the lower-left corner.
    pub fn to_world(&self, p: Point2) -> Point2 {
        let (s, c) = self.origin[2].sin_cos();
        let (x, y) = (p[0] * self.resolution_m, p[1] * self.resolution_m);
        [
            self.origin[0] + c * x - s * y,
            self.origin[1] + s * x + c * y,
        ]
    }

    /// The outlines of the blocked cells (occupied, and unknown when `unknown_occupied`),
    /// simplified within `tolerance_cells` cells: see the module documentation.
    pub fn outline(
        &self,
        unknown_occupied: bool,
        tolerance_cells: f64,
    ) -> Result<MapOutline, MapError> {
        let (w, h) = (self.width, self.height);
        // blocked[y * w + x], y counted from the bottom
        let mut blocked: Vec<bool> = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                let cell = self.cell(x, h - 1 - y);
                blocked[y * w + x] =
                    cell == Cell::Occupied || (unknown_occupied && cell == Cell::Unknown);
            }
        }
        fill_saddles(&mut blocked, w, h);
        let label = components(&blocked, w, h);
        let n_components = label
            .iter()
            .filter(|&&l| l != usize::MAX)
            .max()
            .map_or(0, |m| m + 1);
        // every ring as traced and simplified, grouped by the component on its left
        let mut by_comp: Vec<Vec<(Vec<Point2>, Vec<Point2>)>> = vec![Vec::new(); n_components];
        for (cell, ring) in trace(&blocked, w, h) {
            let simplified = simplify(&ring, tolerance_cells);
            by_comp[label[cell]].push((ring, simplified));
        }
        let mut out = Vec::with_capacity(n_components);
        for (comp, rings) in by_comp.iter().enumerate() {
            // the simplified rings, unless they cross: then the rings as traced (simple,
            // as no saddle is left)
            let simplified: Vec<&[Point2]> = rings.iter().map(|r| r.1.as_slice()).collect();
            let chosen: Vec<&[Point2]> =
                if crate::geometry::decompose::first_crossing(&simplified).is_some() {
                    rings.iter().map(|r| r.0.as_slice()).collect()
                } else {
                    simplified
                };
            let mut outer: Option<Vec<Point2>> = None;
            let mut holes = Vec::new();
            for r in chosen {
                let world: Vec<Point2> = r.iter().map(|&p| self.to_world(p)).collect();
                if crate::geometry::polygon::signed_area(r) > 0.0 && outer.is_none() {
                    outer = Some(world);
                } else {
                    holes.push(world);
                }
            }
            let Some(outer) = outer else {
                let (column, row) = component_cell(&label, comp, w, h);
                return Err(MapError::Contour {
                    source_name: self.source.clone(),
                    column,
                    row,
                    message: "no outer boundary".into(),
                });
            };
            out.push(OutlineComponent { outer, holes });
        }
        Ok(MapOutline {
            source: self.source.clone(),
            resolution_m: self.resolution_m,
            origin: self.origin,
            size_cells: [w, h],
            components: out,
        })
    }
}

/// A cell (image column, image row from the top) of component `comp`.
pub(crate) fn component_cell(label: &[usize], comp: usize, w: usize, h: usize) -> (usize, usize) {
    let k = label.iter().position(|&l| l == comp).unwrap_or(0);
    (k % w.max(1), h.saturating_sub(1 + k / w.max(1)))
}

/// ROS `map_server`'s reading of one pixel (`value` 0..=255, `alpha` if the image has one).
fn classify(
    value: f64,
    alpha: Option<u8>,
    negate: bool,
    occupied_thresh: f64,
    free_thresh: f64,
    mode: MapMode,
) -> Cell {
    if mode == MapMode::Raw {
        let v = if negate { 255.0 - value } else { value };
        return if v > 100.0 {
            Cell::Unknown
        } else if v > 100.0 * occupied_thresh {
            Cell::Occupied
        } else if v < 100.0 * free_thresh {
            Cell::Free
        } else {
            Cell::Unknown
        };
    }
    if mode == MapMode::Scale && alpha == Some(0) {
        return Cell::Unknown;
    }
    let p = if negate {
        value / 255.0
    } else {
        (255.0 - value) / 255.0
    };
    if p > occupied_thresh {
        Cell::Occupied
    } else if p < free_thresh {
        Cell::Free
    } else {
        Cell::Unknown
    }
}

/// The outlines of a map's blocked cells, in world coordinates (m): what the planner's
/// convex obstacles of the map are the split of, and what figures draw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapOutline {
    /// The map it came from (the YAML file as written in the scenario, or `<array>`).
    pub source: String,
    /// The map's cell size (m).
    pub resolution_m: f64,
    /// The map's origin `[x, y, yaw]` (m, m, rad): the lower-left corner of its lower-left
    /// cell.
    #[serde(default)]
    pub origin: [f64; 3],
    /// The map's `[width, height]` in cells.
    #[serde(default)]
    pub size_cells: [usize; 2],
    /// One entry per 4-connected group of blocked cells.
    pub components: Vec<OutlineComponent>,
}

impl MapOutline {
    /// The cell holding the world point `p` (m), as `(image column, image row from the
    /// top)`, or `None` outside the map.
    pub fn cell_of(&self, p: Point2) -> Option<(usize, usize)> {
        let (s, c) = self.origin[2].sin_cos();
        let (dx, dy) = (p[0] - self.origin[0], p[1] - self.origin[1]);
        let (u, v) = (
            (c * dx + s * dy) / self.resolution_m,
            (-s * dx + c * dy) / self.resolution_m,
        );
        let [w, h] = self.size_cells;
        if !(u >= 0.0 && v >= 0.0 && u < w as f64 && v < h as f64) {
            return None;
        }
        Some((u as usize, h - 1 - v as usize))
    }
}

/// The outline of one group of blocked cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OutlineComponent {
    /// The outer boundary, counter-clockwise when the map's yaw keeps orientation (m).
    pub outer: Vec<Point2>,
    /// Free holes inside it (m).
    #[serde(default)]
    pub holes: Vec<Vec<Point2>>,
}

/// Fills one free cell of every saddle (two blocked cells meeting only at a corner), so
/// that every outline is a simple polygon; a filled cell shares an edge with two blocked
/// cells.
fn fill_saddles(blocked: &mut [bool], w: usize, h: usize) {
    let at = |b: &[bool], x: usize, y: usize| b[y * w + x];
    let mut changed = true;
    while changed {
        changed = false;
        for y in 1..h {
            for x in 1..w {
                let (a, b, c, d) = (
                    at(blocked, x - 1, y - 1),
                    at(blocked, x, y - 1),
                    at(blocked, x - 1, y),
                    at(blocked, x, y),
                );
                if a && d && !b && !c {
                    blocked[(y - 1) * w + x] = true;
                    changed = true;
                } else if b && c && !a && !d {
                    blocked[(y - 1) * w + x - 1] = true;
                    changed = true;
                }
            }
        }
    }
}

/// 4-connected component of every blocked cell (`usize::MAX` for free cells).
fn components(blocked: &[bool], w: usize, h: usize) -> Vec<usize> {
    let mut label = vec![usize::MAX; w * h];
    let mut next = 0;
    let mut stack = Vec::new();
    for start in 0..w * h {
        if !blocked[start] || label[start] != usize::MAX {
            continue;
        }
        label[start] = next;
        stack.push(start);
        while let Some(k) = stack.pop() {
            let (x, y) = (k % w, k / w);
            let mut visit = |n: usize| {
                if blocked[n] && label[n] == usize::MAX {
                    label[n] = next;
                    stack.push(n);
                }
            };
            if x > 0 {
                visit(k - 1);
            }
            if x + 1 < w {
                visit(k + 1);
            }
            if y > 0 {
                visit(k - w);
            }
            if y + 1 < h {
                visit(k + w);
            }
        }
        next += 1;
    }
    label
}

/// The boundary rings of the blocked cells in cell units (corner `(x, y)`, y from the
/// bottom), each with the blocked cell on the left of its first edge; only corners where
/// the direction turns are kept. Outer rings run counter-clockwise, holes clockwise.
fn trace(blocked: &[bool], w: usize, h: usize) -> Vec<(usize, Vec<Point2>)> {
    let corner = |x: usize, y: usize| y * (w + 1) + x;
    let is = |x: isize, y: isize| {
        x >= 0
            && y >= 0
            && (x as usize) < w
            && (y as usize) < h
            && blocked[y as usize * w + x as usize]
    };
    let none = u32::MAX;
    let mut next = vec![none; (w + 1) * (h + 1)];
    let mut owner = vec![0usize; (w + 1) * (h + 1)];
    for y in 0..h {
        for x in 0..w {
            if !blocked[y * w + x] {
                continue;
            }
            let (xi, yi) = (x as isize, y as isize);
            let cell = y * w + x;
            let mut link = |from: usize, to: usize| {
                next[from] = to as u32;
                owner[from] = cell;
            };
            if !is(xi, yi - 1) {
                link(corner(x, y), corner(x + 1, y));
            }
            if !is(xi + 1, yi) {
                link(corner(x + 1, y), corner(x + 1, y + 1));
            }
            if !is(xi, yi + 1) {
                link(corner(x + 1, y + 1), corner(x, y + 1));
            }
            if !is(xi - 1, yi) {
                link(corner(x, y + 1), corner(x, y));
            }
        }
    }
    let xy = |c: usize| [(c % (w + 1)) as f64, (c / (w + 1)) as f64];
    let mut rings = Vec::new();
    for start in 0..next.len() {
        if next[start] == none {
            continue;
        }
        let cell = owner[start];
        let mut chain = Vec::new();
        let mut c = start;
        while next[c] != none {
            chain.push(c);
            let n = next[c] as usize;
            next[c] = none;
            c = n;
        }
        // keep the turning corners
        let m = chain.len();
        let ring: Vec<Point2> = (0..m)
            .filter(|&i| {
                let (a, b, cc) = (
                    xy(chain[(i + m - 1) % m]),
                    xy(chain[i]),
                    xy(chain[(i + 1) % m]),
                );
                cross([b[0] - a[0], b[1] - a[1]], [cc[0] - b[0], cc[1] - b[1]]) != 0.0
            })
            .map(|i| xy(chain[i]))
            .collect();
        rings.push((cell, ring));
    }
    rings
}

/// How many vertices past the last valid chord end [`simplify`] tries.
const LOOKAHEAD: usize = 16;

/// Outward-only simplification of a closed ring (blocked side on the left): a chord from
/// vertex `i` to vertex `j` replaces the vertices between when each of them lies on the
/// chord's blocked side (or on it), projects onto the chord and is at most `tolerance`
/// from it. The chord then only adds free area within `tolerance` of the ring.
fn simplify(ring: &[Point2], tolerance: f64) -> Vec<Point2> {
    let n = ring.len();
    if tolerance <= 0.0 || n <= 4 {
        return ring.to_vec();
    }
    let ok = |i: usize, j: usize| {
        let (a, b) = (ring[i % n], ring[j % n]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let l2 = e[0] * e[0] + e[1] * e[1];
        if l2 <= 0.0 {
            return false;
        }
        ((i + 1)..j).all(|k| {
            let p = ring[k % n];
            let v = [p[0] - a[0], p[1] - a[1]];
            let side = cross(e, v);
            let t = (v[0] * e[0] + v[1] * e[1]) / l2;
            side >= -1e-12 && (0.0..=1.0).contains(&t) && side / l2.sqrt() <= tolerance
        })
    };
    // start at a vertex no chord can skip well: the lowest-leftmost corner is convex
    let start = (0..n)
        .min_by(|&a, &b| {
            ring[a][1]
                .total_cmp(&ring[b][1])
                .then(ring[a][0].total_cmp(&ring[b][0]))
        })
        .unwrap_or(0);
    let mut out = vec![ring[start]];
    let mut i = start;
    let end = start + n;
    while i < end {
        // the furthest valid chord, looking up to LOOKAHEAD vertices past the last valid
        // one (a staircase alternates valid and invalid ends)
        let mut j = i + 1;
        let mut k = i + 2;
        while k <= end && k <= j + LOOKAHEAD {
            if ok(i, k) {
                j = k;
            }
            k += 1;
        }
        if j < end {
            out.push(ring[j % n]);
        }
        i = j;
    }
    if out.len() < 3 {
        return ring.to_vec();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> OccupancyGrid {
        let h = rows.len();
        let w = rows[0].len();
        let cells = rows
            .iter()
            .flat_map(|r| {
                r.chars().map(|c| match c {
                    '#' => Cell::Occupied,
                    '?' => Cell::Unknown,
                    _ => Cell::Free,
                })
            })
            .collect();
        OccupancyGrid {
            width: w,
            height: h,
            resolution_m: 1.0,
            origin: [0.0; 3],
            cells,
            source: "test".into(),
        }
    }

    #[test]
    fn rings_holes_and_unknown() {
        let g = grid(&["#####..", "#...#..", "#...#.?", "#####.."]);
        let o = g.outline(true, 0.0).unwrap();
        assert_eq!(o.components.len(), 2);
        let ring = &o.components[0];
        assert_eq!(ring.holes.len(), 1);
        assert!((crate::geometry::polygon::signed_area(&ring.outer) - 20.0).abs() < 1e-12);
        assert!((crate::geometry::polygon::signed_area(&ring.holes[0]) + 6.0).abs() < 1e-12);
        let o = g.outline(false, 0.0).unwrap();
        assert_eq!(o.components.len(), 1);
    }

    #[test]
    fn saddles_are_filled_and_staircases_simplified() {
        let g = grid(&["#.", ".#"]);
        let o = g.outline(true, 1.0).unwrap();
        assert_eq!(o.components.len(), 1);
        let stairs = grid(&["#.....", "##....", "###...", "####..", "#####.", "######"]);
        let o = stairs.outline(true, 1.0).unwrap();
        let c = &o.components[0];
        assert!(c.outer.len() <= 5, "{:?}", c.outer);
        // only free area was added
        assert!(crate::geometry::polygon::signed_area(&c.outer) >= 21.0);
    }

    #[test]
    fn ros_semantics() {
        // white free, black occupied, mid-grey unknown; negate flips
        assert_eq!(
            classify(254.0, None, false, 0.65, 0.196, MapMode::Trinary),
            Cell::Free
        );
        assert_eq!(
            classify(0.0, None, false, 0.65, 0.196, MapMode::Trinary),
            Cell::Occupied
        );
        assert_eq!(
            classify(205.0, None, false, 0.65, 0.196, MapMode::Trinary),
            Cell::Unknown
        );
        assert_eq!(
            classify(0.0, None, true, 0.65, 0.196, MapMode::Trinary),
            Cell::Free
        );
        assert_eq!(
            classify(254.0, Some(0), false, 0.65, 0.196, MapMode::Scale),
            Cell::Unknown
        );
        assert_eq!(
            classify(100.0, None, false, 0.65, 0.196, MapMode::Raw),
            Cell::Occupied
        );
        assert_eq!(
            classify(255.0, None, false, 0.65, 0.196, MapMode::Raw),
            Cell::Unknown
        );
    }
}
