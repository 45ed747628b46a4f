//! Spatial indexing: a uniform grid of axis-aligned boxes, so that a stage looking up the
//! obstacles or regions near a point or a box visits only the grid cells it overlaps, not
//! every item of the map.
//!
//! **Guarantee.** [`BoxIndex::query`] returns every item whose box overlaps the query box
//! (closed boxes: touching counts), each once, in increasing item order, and possibly a
//! few more whose boxes share a cell with the query but do not overlap it (callers test
//! the exact geometry anyway). With items of bounded size spread over the map, a query
//! visits a bounded number of cells and items whatever the map's size.

use crate::geometry::Point2;

/// An axis-aligned box `[xmin, ymin, xmax, ymax]` (m).
pub type Aabb = [f64; 4];

/// The bounding box of a point set (`None` when it is empty or has a non-finite value).
pub fn aabb_of(points: &[Point2]) -> Option<Aabb> {
    let b = points.iter().fold(
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ],
        |b, p| {
            [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ]
        },
    );
    (b.iter().all(|v| v.is_finite()) && b[0] <= b[2] && b[1] <= b[3]).then_some(b)
}

/// `true` when the closed boxes `a` and `b` overlap.
pub fn aabb_overlap(a: &Aabb, b: &Aabb) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

/// Distance between two boxes (m; zero when they overlap).
pub fn aabb_distance(a: &Aabb, b: &Aabb) -> f64 {
    let dx = (a[0] - b[2]).max(b[0] - a[2]).max(0.0);
    let dy = (a[1] - b[3]).max(b[1] - a[3]).max(0.0);
    dx.hypot(dy)
}

/// A box grown by `margin` metres on every side.
pub fn aabb_grow(a: &Aabb, margin: f64) -> Aabb {
    [a[0] - margin, a[1] - margin, a[2] + margin, a[3] + margin]
}

/// A uniform grid over the items' boxes: each item is listed in every cell its box
/// overlaps. Items whose box is `None` (degenerate input) are listed nowhere and never
/// returned.
#[derive(Debug, Clone)]
pub struct BoxIndex {
    origin: Point2,
    cell_m: f64,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<usize>>,
    boxes: Vec<Option<Aabb>>,
}

/// Upper bound on the number of cells along one side of a [`BoxIndex`].
const MAX_CELLS_PER_SIDE: usize = 1024;

impl BoxIndex {
    /// Indexes `boxes` (item `k` is `boxes[k]`). The cell side is the mean box extent
    /// (at least `min_cell_m` metres, and coarse enough that the grid has at most
    /// 1024 x 1024 cells), so an item spans a few cells and a cell holds a few items.
    pub fn new(boxes: Vec<Option<Aabb>>, min_cell_m: f64) -> Self {
        let valid: Vec<&Aabb> = boxes.iter().flatten().collect();
        let Some(all) = valid.iter().copied().copied().reduce(|a, b| {
            [
                a[0].min(b[0]),
                a[1].min(b[1]),
                a[2].max(b[2]),
                a[3].max(b[3]),
            ]
        }) else {
            return BoxIndex {
                origin: [0.0, 0.0],
                cell_m: 1.0,
                nx: 1,
                ny: 1,
                cells: vec![Vec::new()],
                boxes,
            };
        };
        let mean = valid
            .iter()
            .map(|b| (b[2] - b[0]).max(b[3] - b[1]))
            .sum::<f64>()
            / valid.len() as f64;
        let span = (all[2] - all[0]).max(all[3] - all[1]);
        let cell_m = mean
            .max(min_cell_m)
            .max(span / MAX_CELLS_PER_SIDE as f64)
            .max(1e-9);
        let nx = (((all[2] - all[0]) / cell_m).floor() as usize + 1).min(MAX_CELLS_PER_SIDE);
        let ny = (((all[3] - all[1]) / cell_m).floor() as usize + 1).min(MAX_CELLS_PER_SIDE);
        let mut index = BoxIndex {
            origin: [all[0], all[1]],
            cell_m,
            nx,
            ny,
            cells: vec![Vec::new(); nx * ny],
            boxes: Vec::new(),
        };
        for (k, b) in boxes.iter().enumerate() {
            if let Some(b) = b {
                let (i0, j0, i1, j1) = index.cell_range(b);
                for j in j0..=j1 {
                    for i in i0..=i1 {
                        index.cells[j * nx + i].push(k);
                    }
                }
            }
        }
        index.boxes = boxes;
        index
    }

    /// An empty index whose grid covers `extent` with cells of `cell_m` metres (coarser
    /// where `extent` would need more than 1024 cells a side), for items added one at a
    /// time ([`Self::push`]) whose sizes are known in advance rather than from the items:
    /// the regions of a decomposition, at most `regions.max_extent_m` across. Items
    /// reaching beyond `extent` are kept in its border cells, so the guarantee holds for
    /// them too.
    pub fn over(extent: Aabb, cell_m: f64) -> Self {
        let span = (extent[2] - extent[0]).max(extent[3] - extent[1]);
        let cell_m = cell_m.max(span / MAX_CELLS_PER_SIDE as f64).max(1e-9);
        let nx = (((extent[2] - extent[0]) / cell_m).floor() as usize + 1).min(MAX_CELLS_PER_SIDE);
        let ny = (((extent[3] - extent[1]) / cell_m).floor() as usize + 1).min(MAX_CELLS_PER_SIDE);
        BoxIndex {
            origin: [extent[0], extent[1]],
            cell_m,
            nx,
            ny,
            cells: vec![Vec::new(); nx * ny],
            boxes: Vec::new(),
        }
    }

    /// Adds an item with box `b` (`None`: listed nowhere) and returns its index, the next
    /// one after those already held.
    pub fn push(&mut self, b: Option<Aabb>) -> usize {
        let k = self.boxes.len();
        if let Some(b) = &b {
            let (i0, j0, i1, j1) = self.cell_range(b);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    self.cells[j * self.nx + i].push(k);
                }
            }
        }
        self.boxes.push(b);
        k
    }

    /// Number of items (including those without a box).
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    /// `true` when there are no items.
    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// The box of item `k`.
    pub fn aabb(&self, k: usize) -> Option<Aabb> {
        self.boxes.get(k).copied().flatten()
    }

    fn cell_range(&self, b: &Aabb) -> (usize, usize, usize, usize) {
        let clamp = |v: f64, n: usize| -> usize {
            if v.is_nan() || v <= 0.0 {
                0
            } else {
                (v.floor() as usize).min(n - 1)
            }
        };
        let i0 = clamp((b[0] - self.origin[0]) / self.cell_m, self.nx);
        let i1 = clamp((b[2] - self.origin[0]) / self.cell_m, self.nx);
        let j0 = clamp((b[1] - self.origin[1]) / self.cell_m, self.ny);
        let j1 = clamp((b[3] - self.origin[1]) / self.cell_m, self.ny);
        (i0, j0, i1, j1)
    }

    /// Every item whose box overlaps `b` (see the module docs), in increasing order.
    pub fn query(&self, b: &Aabb) -> Vec<usize> {
        let (i0, j0, i1, j1) = self.cell_range(b);
        let mut out = Vec::new();
        for j in j0..=j1 {
            for i in i0..=i1 {
                out.extend(
                    self.cells[j * self.nx + i]
                        .iter()
                        .copied()
                        .filter(|&k| self.boxes[k].is_some_and(|kb| aabb_overlap(&kb, b))),
                );
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Every item whose box lies within `radius` metres of `b`, in increasing order.
    pub fn within(&self, b: &Aabb, radius: f64) -> Vec<usize> {
        let mut out = self.query(&aabb_grow(b, radius));
        out.retain(|&k| self.boxes[k].is_some_and(|kb| aabb_distance(&kb, b) <= radius));
        out
    }

    /// The items whose box lies within `radius` metres of `b`, with that box distance (m),
    /// nearest first; ties in increasing item order.
    pub fn nearest_first(&self, b: &Aabb, radius: f64) -> Vec<(f64, usize)> {
        let mut items: Vec<(f64, usize)> = self
            .within(b, radius)
            .into_iter()
            .filter_map(|k| self.boxes[k].map(|kb| (aabb_distance(&kb, b), k)))
            .collect();
        items.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        items
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn query_returns_exactly_the_overlapping_boxes() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let boxes: Vec<Option<Aabb>> = (0..300)
            .map(|_| {
                let x = rng.random_range(0.0..50.0);
                let y = rng.random_range(0.0..50.0);
                let w = rng.random_range(0.01..4.0);
                let h = rng.random_range(0.01..4.0);
                Some([x, y, x + w, y + h])
            })
            .chain([None])
            .collect();
        let index = BoxIndex::new(boxes.clone(), 0.5);
        for _ in 0..200 {
            let x = rng.random_range(-5.0..55.0);
            let y = rng.random_range(-5.0..55.0);
            let q = [
                x,
                y,
                x + rng.random_range(0.0..8.0),
                y + rng.random_range(0.0..8.0),
            ];
            let brute: Vec<usize> = (0..boxes.len())
                .filter(|&k| boxes[k].is_some_and(|b| aabb_overlap(&b, &q)))
                .collect();
            assert_eq!(index.query(&q), brute);
            let r = rng.random_range(0.0..3.0);
            let near: Vec<usize> = (0..boxes.len())
                .filter(|&k| boxes[k].is_some_and(|b| aabb_distance(&b, &q) <= r))
                .collect();
            assert_eq!(index.within(&q, r), near);
        }
    }

    /// Items pushed one at a time into a grid over part of the map (some reaching past it)
    /// are found exactly as by an index built over all of them.
    #[test]
    fn an_index_filled_by_push_answers_as_one_built_at_once() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut pushed = BoxIndex::over([0.0, 0.0, 40.0, 40.0], 3.0);
        let mut boxes: Vec<Option<Aabb>> = Vec::new();
        for step in 0..250 {
            let x = rng.random_range(-5.0..50.0);
            let y = rng.random_range(-5.0..50.0);
            let b = (step % 50 != 7).then(|| {
                [
                    x,
                    y,
                    x + rng.random_range(0.0..6.0),
                    y + rng.random_range(0.0..6.0),
                ]
            });
            assert_eq!(pushed.push(b), boxes.len());
            boxes.push(b);
            let q = [x - 2.0, y - 2.0, x + rng.random_range(0.0..9.0), y + 1.0];
            let brute: Vec<usize> = (0..boxes.len())
                .filter(|&k| boxes[k].is_some_and(|b| aabb_overlap(&b, &q)))
                .collect();
            assert_eq!(pushed.query(&q), brute);
        }
        assert_eq!(pushed.len(), boxes.len());
    }
}
