//! Real-shape collision checks with parry: base footprints, the object polygon and the arm
//! segments against the static obstacles, the world bounds and the dynamic obstacles.

use super::SimulationError;
use crate::formation::FormationModel;
use crate::scenario::Scenario;
use parry2d_f64::math::{Isometry, Vector};
use parry2d_f64::query;
use parry2d_f64::shape::{Ball, ConvexPolygon, Shape};

/// Smallest distances (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// To static obstacles and the world bounds.
    pub static_m: f64,
    /// To dynamic obstacles (infinite without any).
    pub dynamic_m: f64,
}

impl Margins {
    /// Elementwise minimum.
    pub fn min(self, o: Margins) -> Margins {
        Margins {
            static_m: self.static_m.min(o.static_m),
            dynamic_m: self.dynamic_m.min(o.dynamic_m),
        }
    }
    /// Whether a shape touches an obstacle.
    pub fn collision(&self) -> bool {
        self.static_m <= 0.0 || self.dynamic_m <= 0.0
    }
}

/// The static world and the true dynamic obstacles of a scenario, ready for queries.
pub struct CollisionChecker<'a> {
    scenario: &'a Scenario,
    obstacles: Vec<ConvexPolygon>,
}

impl<'a> CollisionChecker<'a> {
    /// Builds the obstacle shapes.
    pub fn new(scenario: &'a Scenario, _model: &FormationModel) -> Result<Self, SimulationError> {
        let polys = scenario
            .obstacle_polygons()
            .map_err(|e| SimulationError::Geometry(e.to_string()))?;
        let obstacles = polys
            .iter()
            .map(|p| {
                p.to_parry()
                    .ok_or_else(|| SimulationError::Geometry("degenerate static obstacle".into()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(CollisionChecker {
            scenario,
            obstacles,
        })
    }

    /// Margins of configuration `x` at time `t` (s).
    pub fn margins(
        &self,
        model: &FormationModel,
        x: &[f64],
        t: f64,
    ) -> Result<Margins, SimulationError> {
        let id = Isometry::identity();
        let mut parts: Vec<(Isometry<f64>, Box<dyn Shape>)> =
            Vec::with_capacity(2 * model.n_robots() + 1);
        let mut vertices: Vec<[f64; 2]> = model.object_polygon_world(x)?;
        parts.push((
            model.object_isometry(x)?,
            Box::new(model.object_shape().clone()),
        ));
        for i in 0..model.n_robots() {
            parts.push((
                model.base_isometry(x, i)?,
                Box::new(model.base_shape().clone()),
            ));
            parts.push((id, Box::new(model.arm_segment_shape(x, i)?)));
            vertices.extend(model.base_footprint_world(x, i)?);
        }
        let dist = |a: &(Isometry<f64>, Box<dyn Shape>),
                    iso: &Isometry<f64>,
                    s: &dyn Shape|
         -> Result<f64, SimulationError> {
            query::distance(&a.0, a.1.as_ref(), iso, s)
                .map_err(|e| SimulationError::Geometry(format!("{e:?}")))
        };
        let mut st = f64::INFINITY;
        for o in &self.obstacles {
            for p in &parts {
                st = st.min(dist(p, &id, o)?);
            }
        }
        let b = self.scenario.world.bounds;
        for v in &vertices {
            st = st
                .min(v[0] - b[0])
                .min(b[2] - v[0])
                .min(v[1] - b[1])
                .min(b[3] - v[1]);
        }
        let dy = self
            .dynamic_distances_of(&parts, t)?
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        Ok(Margins {
            static_m: st,
            dynamic_m: dy,
        })
    }

    /// Distance (m) of the real shapes of configuration `x` to each dynamic obstacle at
    /// time `t` (s), in the scenario's order; `<= 0` where they overlap.
    pub fn dynamic_distances(
        &self,
        model: &FormationModel,
        x: &[f64],
        t: f64,
    ) -> Result<Vec<f64>, SimulationError> {
        let id = Isometry::identity();
        let mut parts: Vec<(Isometry<f64>, Box<dyn Shape>)> =
            Vec::with_capacity(2 * model.n_robots() + 1);
        parts.push((
            model.object_isometry(x)?,
            Box::new(model.object_shape().clone()),
        ));
        for i in 0..model.n_robots() {
            parts.push((
                model.base_isometry(x, i)?,
                Box::new(model.base_shape().clone()),
            ));
            parts.push((id, Box::new(model.arm_segment_shape(x, i)?)));
        }
        self.dynamic_distances_of(&parts, t)
    }

    fn dynamic_distances_of(
        &self,
        parts: &[(Isometry<f64>, Box<dyn Shape>)],
        t: f64,
    ) -> Result<Vec<f64>, SimulationError> {
        self.scenario
            .dynamic_obstacles
            .iter()
            .map(|o| {
                let c = o.position_at(t);
                let ball = Ball::new(o.radius);
                let iso = Isometry::new(Vector::new(c[0], c[1]), 0.0);
                parts.iter().try_fold(f64::INFINITY, |d, p| {
                    query::distance(&p.0, p.1.as_ref(), &iso, &ball)
                        .map(|q| d.min(q))
                        .map_err(|e| SimulationError::Geometry(format!("{e:?}")))
                })
            })
            .collect()
    }
}
