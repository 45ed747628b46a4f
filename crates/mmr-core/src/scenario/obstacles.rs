//! The convex obstacles the planners use, and where each came from: the listed obstacles
//! of `world.obstacles` (convex ones as written; non-convex ones split into convex pieces
//! or replaced by their hull, `world.non_convex`) and the outlines of the occupancy map
//! (`world.occupancy_map`), split into convex pieces and clipped to `world.bounds`.

use super::{Scenario, ScenarioError};
use crate::geometry::decompose::{check_simple, convex_hull, convex_pieces};
use crate::geometry::polygon::signed_area;
use crate::geometry::{clip_by_half_plane, ConvexPolygon, HalfPlane, Point2, PolygonError};
use crate::occupancy::MapOutline;
use serde::{Deserialize, Serialize};

/// How a non-convex listed obstacle becomes convex obstacles (the paper's conclusion).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum NonConvex {
    /// Convex pieces whose union is exactly the polygon.
    #[default]
    Split,
    /// The convex hull (free area given up: [`StaticObstacles::hull_added_area_m2`]).
    Hull,
}

impl NonConvex {
    /// `true` for the default, [`NonConvex::Split`] (not written out).
    pub fn is_default(&self) -> bool {
        *self == NonConvex::Split
    }
}

/// What unknown cells of an occupancy map are.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum UnknownCells {
    /// Blocked, like occupied cells (a robot should not drive where no one has looked).
    #[default]
    Occupied,
    /// Free.
    Free,
}

impl UnknownCells {
    /// `true` for the default, [`UnknownCells::Occupied`] (not written out).
    pub fn is_default(&self) -> bool {
        *self == UnknownCells::Occupied
    }
}

/// Where a convex obstacle came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ObstacleSource {
    /// `world.obstacles[index]` (the whole of it, a piece of its split, or its hull).
    Listed {
        /// Index into `world.obstacles`.
        index: usize,
    },
    /// A group of blocked cells of the occupancy map.
    Map {
        /// The map (as written in `world.occupancy_map`).
        source: String,
        /// Index into the map outline's components.
        component: usize,
    },
}

impl ObstacleSource {
    /// How messages name it: `world.obstacles[2]`, `map office.yaml, group 4`.
    pub fn describe(&self) -> String {
        match self {
            ObstacleSource::Listed { index } => format!("world.obstacles[{index}]"),
            ObstacleSource::Map { source, component } => {
                format!("the occupancy map {source} (group of cells {component})")
            }
        }
    }
}

/// One convex obstacle as output files record it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConvexObstacle {
    /// Counter-clockwise vertices (m).
    pub vertices: Vec<Point2>,
    /// Where it came from.
    pub source: ObstacleSource,
    /// Its group: one per listed obstacle, then one per map component (what the targeted
    /// seeding treats as one obstacle).
    pub group: usize,
}

/// The convex obstacles of a scenario with their sources.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticObstacles {
    /// The convex obstacles (pieces).
    pub pieces: Vec<ConvexPolygon>,
    /// The source of each piece.
    pub sources: Vec<ObstacleSource>,
    /// The group of each piece: listed obstacle `i` is group `i`, map component `c` is group
    /// `world.obstacles.len() + c`. Pieces of one group are one obstacle for Algorithms 1-2.
    pub groups: Vec<usize>,
    /// The number of groups.
    pub group_count: usize,
    /// Per listed obstacle: `true` when it was convex as written (one piece, itself).
    pub listed_convex: Vec<bool>,
    /// Free area the hulls of the non-convex listed obstacles cover (m^2; zero with
    /// `split`).
    pub hull_added_area_m2: f64,
    /// The map outline the map's pieces come from, if any.
    pub map: Option<MapOutline>,
}

impl StaticObstacles {
    /// The records written to regions.json, plan.json and run.json.
    pub fn records(&self) -> Vec<ConvexObstacle> {
        self.pieces
            .iter()
            .zip(&self.sources)
            .zip(&self.groups)
            .map(|((p, s), &g)| ConvexObstacle {
                vertices: p.vertices().to_vec(),
                source: s.clone(),
                group: g,
            })
            .collect()
    }
}

/// Clips `piece` to the box `b`; `None` when nothing of positive area is left.
fn clip_to_bounds(piece: &ConvexPolygon, b: [f64; 4]) -> Option<ConvexPolygon> {
    let [x0, y0, x1, y1] = piece.bounding_box();
    if x0 >= b[0] && y0 >= b[1] && x1 <= b[2] && y1 <= b[3] {
        return Some(piece.clone());
    }
    let mut v = piece.vertices().to_vec();
    for (normal, offset) in [
        ([-1.0, 0.0], -b[0]),
        ([0.0, -1.0], -b[1]),
        ([1.0, 0.0], b[2]),
        ([0.0, 1.0], b[3]),
    ] {
        let h = HalfPlane::new(normal, offset)?;
        v = clip_by_half_plane(&v, &h);
        if v.len() < 3 {
            return None;
        }
    }
    ConvexPolygon::new(&v).ok()
}

impl Scenario {
    /// The convex obstacles the planners use (see the module documentation), each with its
    /// source and group. Errors name the listed obstacle (with the crossing edges of a
    /// self-intersecting one) or the map.
    pub fn static_obstacles(&self) -> Result<StaticObstacles, ScenarioError> {
        let mut set = StaticObstacles {
            pieces: Vec::new(),
            sources: Vec::new(),
            groups: Vec::new(),
            group_count: 0,
            listed_convex: Vec::new(),
            hull_added_area_m2: 0.0,
            map: None,
        };
        for (i, o) in self.world.obstacles.iter().enumerate() {
            let field = || format!("world.obstacles[{i}]");
            let pieces = match ConvexPolygon::new(o) {
                Ok(p) => {
                    set.listed_convex.push(true);
                    vec![p]
                }
                Err(PolygonError::NonConvex { .. }) => {
                    set.listed_convex.push(false);
                    check_simple(o).map_err(|source| ScenarioError::Obstacle {
                        field: field(),
                        source,
                    })?;
                    let result = match self.world.non_convex {
                        NonConvex::Split => convex_pieces(o, &[]),
                        NonConvex::Hull => convex_hull(o).map(|h| {
                            set.hull_added_area_m2 += h.area() - signed_area(o).abs();
                            vec![h]
                        }),
                    };
                    result.map_err(|source| ScenarioError::Obstacle {
                        field: field(),
                        source,
                    })?
                }
                Err(source) => {
                    // a zero-area list may be a crossing one (a symmetric bow tie): say so
                    let source = match (&source, check_simple(o)) {
                        (
                            PolygonError::Degenerate { .. },
                            Err(crossing @ PolygonError::SelfIntersecting { .. }),
                        ) => crossing,
                        _ => source,
                    };
                    return Err(ScenarioError::Obstacle {
                        field: field(),
                        source,
                    });
                }
            };
            for p in pieces {
                set.pieces.push(p);
                set.sources.push(ObstacleSource::Listed { index: i });
                set.groups.push(i);
            }
        }
        set.group_count = self.world.obstacles.len();
        if let Some(map) = &self.world.map_outline {
            self.add_map(map, &mut set)?;
            set.map = Some(map.clone());
        }
        Ok(set)
    }

    fn add_map(&self, map: &MapOutline, set: &mut StaticObstacles) -> Result<(), ScenarioError> {
        let b = self.world.bounds;
        for (c, comp) in map.components.iter().enumerate() {
            let pieces = convex_pieces(&comp.outer, &comp.holes).map_err(|e| {
                let at = comp.outer.first().copied().unwrap_or([0.0, 0.0]);
                // the outline's first corner is a corner of one of its cells
                let cell = map
                    .cell_of([at[0] + 1e-9, at[1] + 1e-9])
                    .map(|(col, row)| format!(", cell (column {col}, row {row} from the top)"))
                    .unwrap_or_default();
                ScenarioError::InvalidValue {
                    field: "world.occupancy_map".into(),
                    message: format!(
                        "{}: the outline of the cells at [{:.3}, {:.3}] m (group {c}{cell}) cannot be split: {e}",
                        map.source, at[0], at[1]
                    ),
                }
            })?;
            let group = set.group_count;
            let mut any = false;
            for p in pieces.iter().filter_map(|p| clip_to_bounds(p, b)) {
                any = true;
                set.pieces.push(p);
                set.sources.push(ObstacleSource::Map {
                    source: map.source.clone(),
                    component: c,
                });
                set.groups.push(group);
            }
            // a group wholly outside the bounds takes no number, so groups stay dense
            if any {
                set.group_count += 1;
            }
        }
        Ok(())
    }
}
