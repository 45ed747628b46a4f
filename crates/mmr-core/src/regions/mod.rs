//! Free-space decomposition (section "Static Obstacle-free Region"): targeted seeds in
//! narrow gaps first (Algorithms 1 and 2), then random seeds in what no region covers yet,
//! each grown into a convex obstacle-free polygon by IRIS region inflation; last, corridor
//! regions along the formation's disc route ([`route`]) wherever no region holds the
//! disc yet, so that a formation that fits in a disc which passes from the start to the
//! goal always has consecutive polygons to move through.

pub mod iris;
pub mod route;
pub mod seeding;

use crate::geometry::{clip_by_half_plane, ConvexPolygon, HalfPlane, Point2};
use crate::scenario::Scenario;
use iris::{Ellipse, IrisWorkspace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use seeding::ObstacleEdge;
use serde::Serialize;
use std::time::Instant;
use thiserror::Error;

/// Why the decomposition failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RegionError {
    /// The scenario itself is invalid.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The ellipse SOCP did not solve.
    #[error("maximum inscribed ellipse near [{:.3}, {:.3}] failed: Clarabel status {status}", origin[0], origin[1])]
    Solver {
        /// Where (metres).
        origin: Point2,
        /// Clarabel's status or error.
        status: String,
    },
    /// The ellipse collapsed (zero area), so no polygon could be grown.
    #[error("region inflation from seed [{:.3}, {:.3}] produced a degenerate ellipse", seed[0], seed[1])]
    DegenerateEllipse {
        /// The seed (metres).
        seed: Point2,
    },
    /// The team could not be modelled (the corridor needs the formation's size).
    #[error("team: {0}")]
    Formation(#[from] crate::formation::FormationError),
    /// The seed is not in free space.
    #[error("seed [{:.3}, {:.3}] is not in free space", seed[0], seed[1])]
    SeedNotFree {
        /// The seed (metres).
        seed: Point2,
    },
}

/// How a region's seed was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SeedKind {
    /// Midpoint of a connecting edge of Algorithm 2 (a narrow gap).
    Targeted,
    /// A random free point not yet covered by any region.
    Random,
    /// The object's start or goal position: the start and goal formations must sit well
    /// inside some region, and a region grown from the point itself is the roomiest one
    /// around it.
    Endpoint,
    /// A point of the formation's disc route ([`route::DiscRoute`]) that no region held
    /// with the disc: the region holds the disc the route keeps there about it.
    Corridor,
}

/// A convex obstacle-free polygon `P = {x : A x <= b}` (Eqn. 12) with unit rows.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct FreeRegion {
    /// The seed it was grown from, `[x, y]` metres; always inside the region.
    pub seed: Point2,
    /// Targeted or random.
    pub kind: SeedKind,
    /// Unit outward face normals `a_i` (rows of `A`).
    #[serde(rename = "A")]
    pub normals: Vec<Point2>,
    /// Offsets `b_i` (metres): `a_i . x <= b_i`.
    #[serde(rename = "b")]
    pub offsets: Vec<f64>,
    /// Counter-clockwise vertices (metres).
    pub vertices: Vec<Point2>,
    /// Area in square metres.
    pub area_m2: f64,
    /// The maximum-area inscribed ellipse found by IRIS.
    pub ellipse: Ellipse,
    /// IRIS iterations used.
    pub iterations: usize,
}

impl FreeRegion {
    /// The region of an inflation grown from `seed`.
    fn of(seed: Point2, kind: SeedKind, inflation: iris::Inflation) -> Self {
        let area_m2 = crate::geometry::polygon::signed_area(&inflation.vertices);
        FreeRegion {
            seed,
            kind,
            normals: inflation.half_planes.iter().map(|h| h.normal).collect(),
            offsets: inflation.half_planes.iter().map(|h| h.offset).collect(),
            vertices: inflation.vertices,
            area_m2,
            ellipse: inflation.ellipse,
            iterations: inflation.iterations,
        }
    }

    /// The faces as half-planes.
    pub fn half_planes(&self) -> impl Iterator<Item = HalfPlane> + '_ {
        self.normals
            .iter()
            .zip(&self.offsets)
            .map(|(&normal, &offset)| HalfPlane { normal, offset })
    }

    /// `true` when `p` satisfies every face within `tolerance` metres.
    pub fn contains(&self, p: Point2, tolerance: f64) -> bool {
        self.half_planes().all(|h| h.violation(p) <= tolerance)
    }

    /// Signed clearance of `p`: the smallest `b_i - a_i . p` (metres; negative outside).
    pub fn clearance(&self, p: Point2) -> f64 {
        self.half_planes()
            .map(|h| -h.violation(p))
            .fold(f64::INFINITY, f64::min)
    }
}

/// The polygon `P_i ∩ P_j` as vertices (empty if they do not overlap with positive area).
pub fn intersection_vertices(a: &FreeRegion, b: &FreeRegion) -> Vec<Point2> {
    let mut poly = a.vertices.clone();
    for h in b.half_planes() {
        poly = clip_by_half_plane(&poly, &h);
        if poly.len() < 3 {
            return Vec::new();
        }
    }
    if crate::geometry::polygon::signed_area(&poly) <= 1e-9 {
        return Vec::new();
    }
    poly
}

/// A targeted seed of Algorithm 1 and what became of it.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct TargetedSeed {
    /// Rank in the sorted seed list (1 = shortest edge), as numbered in the paper's Fig. 4.
    pub rank: usize,
    /// The seed point (metres).
    pub point: Point2,
    /// The connecting edge it is the midpoint of. Its obstacle indices are the groups of
    /// [`crate::scenario::StaticObstacles`] (listed obstacle `i` is `i`, then the map's
    /// groups of cells); indices at or beyond the group count denote the sides of the
    /// bounds (left, bottom, right, top).
    pub edge: ObstacleEdge,
    /// Index of the region grown from it, if any.
    pub region: Option<usize>,
    /// Why it was skipped, if it was.
    pub skipped: Option<String>,
}

/// The decomposition of the free space into convex regions.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct FreeRegions {
    /// Targeted regions first (in seed order), then the start and goal regions, then random
    /// ones, then the corridor ones.
    pub regions: Vec<FreeRegion>,
    /// Every targeted seed with its fate.
    pub targeted_seeds: Vec<TargetedSeed>,
    /// Estimated fraction of the free area covered by the union of the regions.
    pub coverage: f64,
    /// How many random seeds were drawn.
    pub random_seeds_drawn: usize,
    /// Whether the regions grown from the start and the goal are joined through the region
    /// graph (regions linked where they overlap with positive area) before the corridor
    /// step. Random seeds are drawn past `coverage_target` until they are, up to
    /// `max_random_seeds` plus [`CONNECTING_SEEDS`] (drawing further sample points where
    /// every one is covered); `false` where that budget ran out.
    pub start_goal_joined: bool,
    /// The formation's disc route from the start to the goal object centre, and the
    /// bounds on the widest route's clearance (the global planner's no-path certificate).
    pub route: route::DiscRoute,
    /// Wall time of the decomposition (seconds).
    pub elapsed_s: f64,
    /// The convex obstacles the regions avoid, with their sources (listed obstacle or map)
    /// and groups.
    pub static_obstacles: Vec<crate::scenario::ConvexObstacle>,
    /// Free area given up by the hulls of non-convex listed obstacles (m^2; zero with
    /// `world.non_convex: split`).
    pub hull_added_area_m2: f64,
    /// The [`Scenario::world_key`] of the scenario decomposed: the planners refuse these
    /// regions with another scenario.
    #[serde(skip)]
    pub scenario_key: u64,
}

impl FreeRegions {
    /// Indices of the regions containing `p` (within `tolerance` metres).
    pub fn containing(&self, p: Point2, tolerance: f64) -> Vec<usize> {
        (0..self.regions.len())
            .filter(|&i| self.regions[i].contains(p, tolerance))
            .collect()
    }
}

/// Random seeds that may be drawn beyond `max_random_seeds` while the start's and the
/// goal's regions are not yet joined.
pub const CONNECTING_SEEDS: usize = 400;

/// How many times the sample points may be extended (by another `coverage_samples` points
/// of the same low-discrepancy sequence) while every sample is covered but the start's and
/// the goal's regions are not joined.
pub const CONNECTING_BATCHES: usize = 4;

/// Connected components of the region graph (union-find), regions added one at a time;
/// candidate overlaps come from the regions' boxes.
#[derive(Debug, Default)]
struct RegionComponents {
    parent: Vec<usize>,
}

/// The first region (lowest index) of `regions` that contains `p`, looked up in `index`
/// (the regions' boxes, [`crate::spatial::BoxIndex::push`]ed as regions are added).
fn first_containing(
    index: &crate::spatial::BoxIndex,
    regions: &[FreeRegion],
    p: Point2,
) -> Option<usize> {
    index
        .query(&[p[0], p[1], p[0], p[1]])
        .into_iter()
        .find(|&r| regions[r].contains(p, 0.0))
}

impl RegionComponents {
    fn find(&mut self, mut k: usize) -> usize {
        while self.parent[k] != k {
            self.parent[k] = self.parent[self.parent[k]];
            k = self.parent[k];
        }
        k
    }

    /// Adds region `k` (all before it added already, and in `index`, the regions' boxes)
    /// and joins it to those it overlaps.
    fn add(&mut self, regions: &[FreeRegion], k: usize, index: &crate::spatial::BoxIndex) {
        self.parent.push(k);
        let Some(b) = index.aabb(k) else { return };
        for j in index.query(&b).into_iter().filter(|&j| j < k) {
            if self.find(j) != self.find(k)
                && !intersection_vertices(&regions[j], &regions[k]).is_empty()
            {
                let (rj, rk) = (self.find(j), self.find(k));
                self.parent[rj] = rk;
            }
        }
    }

    fn joined(&mut self, a: usize, b: usize) -> bool {
        self.find(a) == self.find(b)
    }
}

/// Thin strips just outside the world bounds, standing for its four walls in Algorithm 1.
fn bound_strips(b: [f64; 4]) -> Vec<ConvexPolygon> {
    let t = 0.05 * (b[2] - b[0]).max(b[3] - b[1]);
    let rects = [
        [b[0] - t, b[1] - t, b[0], b[3] + t],
        [b[0] - t, b[1] - t, b[2] + t, b[1]],
        [b[2], b[1] - t, b[2] + t, b[3] + t],
        [b[0] - t, b[3], b[2] + t, b[3] + t],
    ];
    rects
        .iter()
        .filter_map(|r| {
            ConvexPolygon::new(&[[r[0], r[1]], [r[2], r[1]], [r[2], r[3]], [r[0], r[3]]]).ok()
        })
        .collect()
}

/// Low-discrepancy (Halton, bases 2 and 3) sample points in the bounds.
fn halton_points(count: usize, b: [f64; 4]) -> Vec<Point2> {
    fn radical_inverse(mut i: usize, base: usize) -> f64 {
        let (mut f, mut r) = (1.0, 0.0);
        while i > 0 {
            f /= base as f64;
            r += f * (i % base) as f64;
            i /= base;
        }
        r
    }
    (1..=count)
        .map(|i| {
            [
                b[0] + (b[2] - b[0]) * radical_inverse(i, 2),
                b[1] + (b[3] - b[1]) * radical_inverse(i, 3),
            ]
        })
        .collect()
}

/// Decomposes the scenario's free space: Algorithm 1 seeds (skipping those inside an
/// obstacle or an existing region, as in the paper's Fig. 4), one region at the start and
/// one at the goal, then random seeds drawn among uncovered free sample points until
/// `regions.coverage_target` or the try budget.
pub fn decompose(scenario: &Scenario) -> Result<FreeRegions, RegionError> {
    let started = Instant::now();
    let settings = &scenario.regions;
    let bounds = scenario.world.bounds;
    let set = scenario.static_obstacles()?;
    let obstacles = &set.pieces;
    let obstacle_vertices: Vec<&[Point2]> = obstacles.iter().map(|o| o.vertices()).collect();
    let near = NearObstacles::new(&obstacle_vertices, settings.max_extent_m);
    let mut rng = ChaCha8Rng::seed_from_u64(scenario.random_seed);
    let mut workspace = IrisWorkspace::default();

    // the pieces of one obstacle (a split non-convex one, a group of map cells) are one
    // obstacle for Algorithms 1-2; the sides of the bounds come after the groups
    let mut seeding_obstacles = obstacles.clone();
    let mut groups = set.groups.clone();
    let mut group_count = set.group_count;
    if settings.bounds_as_obstacles {
        for strip in bound_strips(bounds) {
            seeding_obstacles.push(strip);
            groups.push(group_count);
            group_count += 1;
        }
    }
    let seeds = seeding::targeted_group_seeds(&seeding_obstacles, &groups, group_count, &mut rng);

    let inside_bounds =
        |p: Point2| p[0] > bounds[0] && p[0] < bounds[2] && p[1] > bounds[1] && p[1] < bounds[3];
    // (the test holds `p` within 1e-9 m of every edge's line, which reaches past a vertex
    // of angle `a` by 1e-9 / sin(a / 2): the query box's 1 um margin covers every vertex
    // wider than 0.12 degrees)
    let in_obstacle = |p: Point2| {
        let m = 1e-6;
        near.index
            .query(&[p[0] - m, p[1] - m, p[0] + m, p[1] + m])
            .into_iter()
            .find(|&k| obstacles[k].contains(p, 1e-9))
    };
    // the regions' boxes, added with the regions (a region is at most the window across,
    // so it lies in a few cells of that side)
    let mut grid = crate::spatial::BoxIndex::over(bounds, settings.max_extent_m);

    let mut regions: Vec<FreeRegion> = Vec::new();
    let mut targeted_seeds = Vec::with_capacity(seeds.len());
    for (rank, (point, edge)) in seeds.into_iter().enumerate() {
        let skipped = if !inside_bounds(point) {
            Some("outside the world bounds".to_string())
        } else if let Some(o) = in_obstacle(point) {
            Some(format!("inside (or on) obstacle {}", set.groups[o]))
        } else {
            first_containing(&grid, &regions, point).map(|r| format!("inside region {r}"))
        };
        let region = if skipped.is_none() {
            let segment = targeted_segment(&edge, &near.around(&edge.points));
            regions.push(grow(
                segment,
                SeedKind::Targeted,
                &near,
                bounds,
                scenario,
                &mut workspace,
            )?);
            grid.push(crate::spatial::aabb_of(
                &regions[regions.len() - 1].vertices,
            ));
            Some(regions.len() - 1)
        } else {
            None
        };
        targeted_seeds.push(TargetedSeed {
            rank: rank + 1,
            point,
            edge,
            region,
            skipped,
        });
    }

    for p in [scenario.task.start, scenario.task.goal] {
        regions.push(grow(
            [[p[0], p[1]], [p[0], p[1]]],
            SeedKind::Endpoint,
            &near,
            bounds,
            scenario,
            &mut workspace,
        )?);
        grid.push(crate::spatial::aabb_of(
            &regions[regions.len() - 1].vertices,
        ));
    }

    // Coverage bookkeeping on free sample points.
    let mut samples: Vec<Point2> = halton_points(settings.coverage_samples, bounds)
        .into_iter()
        .filter(|&p| in_obstacle(p).is_none())
        .collect();
    let mut covered: Vec<bool> = samples
        .iter()
        .map(|&p| first_containing(&grid, &regions, p).is_some())
        .collect();
    let mut covered_count = covered.iter().filter(|&&c| c).count();
    let original = samples.len();
    let total = original.max(1);
    let mut drawn = 0;
    // The region graph's components (regions joined where they overlap with positive
    // area), kept as regions are added: coverage goes on past the target until the start's
    // and the goal's regions are in one component.
    let start_region = regions.len() - 2;
    let goal_region = regions.len() - 1;
    let mut components = RegionComponents::default();
    for k in 0..regions.len() {
        components.add(&regions, k, &grid);
    }
    let mut batch = 1;
    loop {
        let joined = components.joined(start_region, goal_region);
        let below_target = (covered_count as f64) / (total as f64) < settings.coverage_target;
        let budget = if joined {
            settings.max_random_seeds
        } else {
            settings.max_random_seeds + CONNECTING_SEEDS
        };
        if (joined && !below_target) || drawn >= budget {
            break;
        }
        let mut uncovered: Vec<usize> = (0..samples.len()).filter(|&i| !covered[i]).collect();
        if uncovered.is_empty() {
            if joined || batch >= CONNECTING_BATCHES {
                break;
            }
            // every sample point is covered but the regions are not joined: the gap lies
            // between the samples, so draw the next points of the same sequence
            let more: Vec<Point2> = halton_points((batch + 1) * settings.coverage_samples, bounds)
                .into_iter()
                .skip(batch * settings.coverage_samples)
                .filter(|&p| {
                    in_obstacle(p).is_none() && first_containing(&grid, &regions, p).is_none()
                })
                .collect();
            batch += 1;
            let first = samples.len();
            samples.extend(more);
            covered.resize(samples.len(), false);
            uncovered = (first..samples.len()).collect();
            if uncovered.is_empty() {
                continue;
            }
        }
        drawn += 1;
        let seed = samples[uncovered[rng.random_range(0..uncovered.len())]];
        let region = grow(
            [seed, seed],
            SeedKind::Random,
            &near,
            bounds,
            scenario,
            &mut workspace,
        )?;
        for &i in &uncovered {
            if region.contains(samples[i], 0.0) {
                covered[i] = true;
                if i < original {
                    covered_count += 1;
                }
            }
        }
        regions.push(region);
        grid.push(crate::spatial::aabb_of(
            &regions[regions.len() - 1].vertices,
        ));
        components.add(&regions, regions.len() - 1, &grid);
    }
    let start_goal_joined = components.joined(start_region, goal_region);
    let route = corridor(
        scenario,
        &obstacle_vertices,
        &mut regions,
        &mut grid,
        &mut workspace,
    )?;
    Ok(FreeRegions {
        regions,
        targeted_seeds,
        coverage: covered_count as f64 / total as f64,
        random_seeds_drawn: drawn,
        start_goal_joined,
        route,
        elapsed_s: started.elapsed().as_secs_f64(),
        static_obstacles: set.records(),
        hull_added_area_m2: set.hull_added_area_m2,
        scenario_key: scenario.world_key(),
    })
}

/// The corridor step of [`decompose`]: the formation's disc route ([`route::disc_route`],
/// disc of the start formation with nominal arms, plus `d_safe`) and, at every route point
/// that no region holds with the clearance the route keeps there
/// ([`route::DiscRoute::needed_clearance_m`]: the formation's disc radius plus the step to
/// the next point), a new region that does: the polygon of one separating step around the
/// clearance disc ([`iris::disc_polygon`]) of the route point furthest ahead whose
/// clearance disc still holds that disc. The regions of two consecutive points then both
/// hold the formation's disc about the second: the formation fits in their intersection at
/// any heading (see [`route`]).
fn corridor(
    scenario: &Scenario,
    obstacles: &[&[Point2]],
    regions: &mut Vec<FreeRegion>,
    grid: &mut crate::spatial::BoxIndex,
    workspace: &mut IrisWorkspace,
) -> Result<route::DiscRoute, RegionError> {
    let model = crate::formation::FormationModel::new(&scenario.team)?;
    let d_safe = scenario.planner.d_safe_m;
    let arms = crate::formation::extent::nominal_joints(&model);
    let mut radius: f64 = 0.0;
    for pose in [scenario.task.start, scenario.task.goal] {
        let x = model.formation_from_object_pose(pose, &arms)?;
        radius = radius.max(crate::formation::extent::disc_radius(&model, &x, d_safe)?);
    }
    let bounds = scenario.world.bounds;
    let s = scenario.task.start;
    let g = scenario.task.goal;
    let half_width = 0.5 * crate::formation::extent::minimum_formation_width(&model, d_safe);
    let route = route::disc_route(
        obstacles,
        bounds,
        [s[0], s[1]],
        [g[0], g[1]],
        radius,
        half_width,
        route::ROUTE_GRID_M,
    );
    let clearance = route::point_clearances(&route.points, obstacles, bounds);
    for (k, &p) in route.points.iter().enumerate() {
        let need = route.needed_clearance_m(k);
        // (a region with that clearance at `p` holds `p`, so its box does)
        if grid
            .query(&[p[0], p[1], p[0], p[1]])
            .into_iter()
            .any(|r| regions[r].clearance(p) >= need)
        {
            continue;
        }
        // the seed: the route point furthest ahead whose clearance disc still holds the
        // disc of `need` about `p` (so one region serves as many points as it can)
        let mut seed = k;
        for j in k + 1..route.points.len() {
            let q = route.points[j];
            let d = (q[0] - p[0]).hypot(q[1] - p[1]);
            if d > clearance[j] - need {
                if d > 2.0 * route.formation_radius_m + 1.0 {
                    break;
                }
                continue;
            }
            seed = j;
        }
        let q = route.points[seed];
        let inflation = iris::disc_polygon(q, clearance[seed], obstacles, bounds, workspace)?;
        regions.push(FreeRegion::of(q, SeedKind::Corridor, inflation));
        grid.push(crate::spatial::aabb_of(
            &regions[regions.len() - 1].vertices,
        ));
    }
    Ok(route)
}

/// The seed segment of a targeted region: the connecting edge pulled in by
/// [`TARGETED_SEGMENT_INSET_M`] at both ends (its ends lie on the obstacles themselves).
/// Where the edge crosses a third obstacle only its midpoint seeds the region.
fn targeted_segment(edge: &ObstacleEdge, obstacles: &[&[Point2]]) -> [Point2; 2] {
    let [p, q] = edge.points;
    let len = edge.length_m;
    let m = edge.midpoint();
    if len <= 2.0 * TARGETED_SEGMENT_INSET_M {
        return [m, m];
    }
    let t = TARGETED_SEGMENT_INSET_M / len;
    let segment = [
        [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])],
        [q[0] - t * (q[0] - p[0]), q[1] - t * (q[1] - p[1])],
    ];
    if obstacles
        .iter()
        .any(|o| crate::geometry::convex_polygons_intersect(o, &segment))
    {
        [m, m]
    } else {
        segment
    }
}

/// How far inside the obstacles' closest points a targeted region's seed segment ends
/// (metres): a targeted region contains its whole connecting edge up to this distance.
pub const TARGETED_SEGMENT_INSET_M: f64 = 1e-6;

/// The obstacles indexed by their boxes, for the window a region is grown in
/// (`regions.max_extent_m`).
struct NearObstacles<'a> {
    all: &'a [&'a [Point2]],
    index: crate::spatial::BoxIndex,
    extent_m: f64,
}

impl<'a> NearObstacles<'a> {
    fn new(all: &'a [&'a [Point2]], extent_m: f64) -> Self {
        let boxes = all.iter().map(|o| crate::spatial::aabb_of(o)).collect();
        Self {
            all,
            index: crate::spatial::BoxIndex::new(boxes, 1e-3),
            extent_m,
        }
    }

    /// The obstacles whose boxes overlap the box of `points` (in their order).
    fn around(&self, points: &[Point2]) -> Vec<&'a [Point2]> {
        let Some(b) = crate::spatial::aabb_of(points) else {
            return Vec::new();
        };
        self.index
            .query(&b)
            .into_iter()
            .map(|k| self.all[k])
            .collect()
    }

    /// The window of a seed segment: its box grown by half the extent on every side,
    /// clipped to `bounds`; and the obstacles whose boxes overlap it (in their order). The
    /// others lie outside the window, so no region grown in it can meet them. Where the
    /// window is the whole bounds, every obstacle (the region is the one without a window).
    fn window(&self, seed: [Point2; 2], bounds: [f64; 4]) -> ([f64; 4], Vec<&'a [Point2]>) {
        let half = 0.5 * self.extent_m;
        let window = [
            (seed[0][0].min(seed[1][0]) - half).max(bounds[0]),
            (seed[0][1].min(seed[1][1]) - half).max(bounds[1]),
            (seed[0][0].max(seed[1][0]) + half).min(bounds[2]),
            (seed[0][1].max(seed[1][1]) + half).min(bounds[3]),
        ];
        if window == bounds {
            return (window, self.all.to_vec());
        }
        let near = self.index.query(&window);
        (window, near.into_iter().map(|k| self.all[k]).collect())
    }
}

/// One region by IRIS from `seed`, inside the seed's window (`regions.max_extent_m`).
fn grow(
    seed: [Point2; 2],
    kind: SeedKind,
    obstacles: &NearObstacles,
    bounds: [f64; 4],
    scenario: &Scenario,
    workspace: &mut IrisWorkspace,
) -> Result<FreeRegion, RegionError> {
    let (window, near) = obstacles.window(seed, bounds);
    let inflation = iris::inflate(seed, &near, window, &scenario.regions.iris, workspace)?;
    let seed = [
        (seed[0][0] + seed[1][0]) / 2.0,
        (seed[0][1] + seed[1][1]) / 2.0,
    ];
    Ok(FreeRegion::of(seed, kind, inflation))
}
