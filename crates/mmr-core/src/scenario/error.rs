use crate::formation::FormationError;
use crate::geometry::PolygonError;
use thiserror::Error;

/// Everything that can be wrong with a scenario. Each variant names the field.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario {path}: {message}")]
    Io {
        /// The path given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The YAML does not match the scenario format (syntax, unknown field, wrong type).
    #[error("{origin}:{line}:{column}: field `{path}`: {message}")]
    Parse {
        /// The file name (or `<string>`).
        origin: String,
        /// The field path, e.g. `world.obstacles[2][0]`.
        path: String,
        /// 1-based line (0 when unknown).
        line: usize,
        /// 1-based column (0 when unknown).
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A static obstacle is not a usable convex polygon.
    #[error("field `{field}`: {source}")]
    Obstacle {
        /// e.g. `world.obstacles[3]`.
        field: String,
        /// Why.
        source: PolygonError,
    },
    /// A numeric field is out of its valid range (NaN, negative radius, bad bounds, ...).
    #[error("field `{field}`: {message}")]
    InvalidValue {
        /// The field path.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// The team (robots, arm limits, object, grasps) is invalid.
    #[error("field `team`: {source}")]
    Team {
        /// What is wrong, naming the sub-field.
        source: FormationError,
    },
    /// A start or goal pose is not in free space.
    #[error("field `{field}`: {message}")]
    NotInFreeSpace {
        /// `task.start` or `task.goal`.
        field: String,
        /// Which obstacle it is in, or that it is outside the bounds.
        message: String,
    },
    /// A semantic error with the place in the source file where the field is written.
    #[error("{origin}:{line}:{column}: {source}")]
    Located {
        /// The file name (or `<string>`).
        origin: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The error, which names the field.
        source: Box<ScenarioError>,
    },
    /// Objects computed for another scenario (regions, a plan) were passed with this one:
    /// they would index regions or robots that do not exist here.
    #[error("{what} computed for another scenario (identity {found:016x}, this scenario's {expected:016x}): compute them from this scenario")]
    Mismatch {
        /// `regions` or `plan`.
        what: String,
        /// The identity of this scenario's world ([`super::Scenario::world_key`]).
        expected: u64,
        /// The identity the object carries.
        found: u64,
    },
    /// The resolved scenario could not be written as YAML.
    #[error("cannot serialise scenario: {0}")]
    Serialize(String),
}

impl ScenarioError {
    /// The field path this error is about, if it names one.
    pub fn field(&self) -> Option<&str> {
        match self {
            ScenarioError::Parse { path, .. } => Some(path),
            ScenarioError::Obstacle { field, .. }
            | ScenarioError::InvalidValue { field, .. }
            | ScenarioError::NotInFreeSpace { field, .. } => Some(field),
            ScenarioError::Located { source, .. } => source.field(),
            ScenarioError::Team { .. } => Some("team"),
            ScenarioError::Mismatch { what, .. } => Some(what),
            ScenarioError::Io { .. } | ScenarioError::Serialize(_) => None,
        }
    }

    /// The error itself, without the source location wrapper.
    pub fn inner(&self) -> &ScenarioError {
        match self {
            ScenarioError::Located { source, .. } => source.inner(),
            other => other,
        }
    }

    /// Attaches the line and column of the named field in `text`, when it can be found.
    pub(crate) fn located(self, origin: &str, text: &str) -> ScenarioError {
        let Some(field) = self.field() else {
            return self;
        };
        match super::locate::locate(text, field) {
            Some((line, column)) => ScenarioError::Located {
                origin: origin.to_string(),
                line,
                column,
                source: Box::new(self),
            },
            None => self,
        }
    }
}
