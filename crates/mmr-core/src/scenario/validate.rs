//! Semantic checks of a parsed scenario.

use super::{Scenario, ScenarioError};
use crate::geometry::ConvexPolygon;

fn finite(field: &str, values: &[f64]) -> Result<(), ScenarioError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(ScenarioError::InvalidValue { field: format!("{field}[{i}]"), message: format!("must be a finite number, got {v}") });
        }
    }
    Ok(())
}

fn positive(field: &str, v: f64) -> Result<(), ScenarioError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(ScenarioError::InvalidValue { field: field.to_string(), message: format!("must be a positive number, got {v}") });
    }
    Ok(())
}

fn non_negative(field: &str, v: f64) -> Result<(), ScenarioError> {
    if !(v.is_finite() && v >= 0.0) {
        return Err(ScenarioError::InvalidValue { field: field.to_string(), message: format!("must be a non-negative number, got {v}") });
    }
    Ok(())
}

impl Scenario {
    /// Checks every field; the first problem found is returned, naming its field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let b = self.world.bounds;
        finite("world.bounds", &b)?;
        if b[2] <= b[0] || b[3] <= b[1] {
            return Err(ScenarioError::InvalidValue {
                field: "world.bounds".into(),
                message: format!("must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin, got {b:?}"),
            });
        }
        let obstacles = self.obstacle_polygons()?;
        for (i, o) in obstacles.iter().enumerate() {
            for (k, v) in o.vertices().iter().enumerate() {
                let tol = 1e-9 * (b[2] - b[0]).max(b[3] - b[1]);
                if v[0] < b[0] - tol || v[0] > b[2] + tol || v[1] < b[1] - tol || v[1] > b[3] + tol {
                    return Err(ScenarioError::InvalidValue {
                        field: format!("world.obstacles[{i}]"),
                        message: format!("vertex {k} = [{}, {}] lies outside world.bounds {b:?}", v[0], v[1]),
                    });
                }
            }
        }
        for (field, pose) in [("task.start", self.task.start), ("task.goal", self.task.goal)] {
            finite(field, &pose)?;
            check_free(field, [pose[0], pose[1]], b, &obstacles)?;
        }
        positive("task.goal_tolerance_m", self.task.goal_tolerance_m)?;
        for (i, d) in self.dynamic_obstacles.iter().enumerate() {
            finite(&format!("dynamic_obstacles[{i}].position"), &d.position)?;
            finite(&format!("dynamic_obstacles[{i}].velocity"), &d.velocity)?;
            positive(&format!("dynamic_obstacles[{i}].radius"), d.radius)?;
            if let super::ObstacleMotion::Circular { angular_rate_radps } = d.motion {
                finite(&format!("dynamic_obstacles[{i}].motion.angular_rate_radps"), &[angular_rate_radps])?;
            }
        }
        self.team.validate().map_err(|source| ScenarioError::Team { source })?;
        let r = &self.regions;
        if !(r.coverage_target.is_finite() && r.coverage_target > 0.0 && r.coverage_target <= 1.0) {
            return Err(ScenarioError::InvalidValue {
                field: "regions.coverage_target".into(),
                message: format!("must be in (0, 1], got {}", r.coverage_target),
            });
        }
        if r.coverage_samples < 16 {
            return Err(ScenarioError::InvalidValue {
                field: "regions.coverage_samples".into(),
                message: format!("must be at least 16, got {}", r.coverage_samples),
            });
        }
        if r.iris.max_iterations == 0 {
            return Err(ScenarioError::InvalidValue { field: "regions.iris.max_iterations".into(), message: "must be at least 1, got 0".into() });
        }
        positive("regions.iris.relative_area_tolerance", r.iris.relative_area_tolerance)?;
        positive("regions.iris.initial_radius_m", r.iris.initial_radius_m)?;
        non_negative("planner.d_safe_m", self.planner.d_safe_m)?;
        non_negative("planner.d_safe_dyn_m", self.planner.d_safe_dyn_m)?;
        positive("planner.operating_speed_mps", self.planner.operating_speed_mps)?;
        positive("planner.step_s", self.planner.step_s)?;
        self.nmpc.validate(self.planner.step_s)?;
        Ok(())
    }
}

fn check_free(field: &str, p: [f64; 2], b: [f64; 4], obstacles: &[ConvexPolygon]) -> Result<(), ScenarioError> {
    if p[0] <= b[0] || p[0] >= b[2] || p[1] <= b[1] || p[1] >= b[3] {
        return Err(ScenarioError::NotInFreeSpace { field: field.into(), message: format!("[{}, {}] is outside world.bounds {b:?}", p[0], p[1]) });
    }
    for (i, o) in obstacles.iter().enumerate() {
        if o.contains(p, 0.0) {
            return Err(ScenarioError::NotInFreeSpace { field: field.into(), message: format!("[{}, {}] lies inside world.obstacles[{i}]", p[0], p[1]) });
        }
    }
    Ok(())
}
