//! Typed errors of the rendering stage and their CLI exit codes.

use std::path::PathBuf;

/// Everything that can go wrong while reading a plan/run file or writing its figures.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The input file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The input file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The input file is not valid JSON or a field has the wrong type/shape.
    #[error("{path}: {message}")]
    Parse {
        /// The input file.
        path: PathBuf,
        /// What is wrong, with the JSON path of the field where known.
        message: String,
    },
    /// The input parses but its content cannot be drawn (bad scenario, robot count
    /// mismatch, no steps, ...).
    #[error("{path}: {message}")]
    Invalid {
        /// The input file (or `<memory>` for parsed input).
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A command-line option of `mmr render` is out of range for its input.
    #[error("{option}: {message}")]
    Option {
        /// The option, e.g. `--times`.
        option: &'static str,
        /// What is wrong, with the value.
        message: String,
    },
    /// An output file or directory could not be written.
    #[error("cannot write {path}: {message}")]
    Write {
        /// The output file.
        path: PathBuf,
        /// The underlying error.
        message: String,
    },
    /// An SVG we generated could not be rasterised or encoded (a bug, not bad input).
    #[error("cannot rasterise {what}: {message}")]
    Raster {
        /// Which figure.
        what: String,
        /// The underlying error.
        message: String,
    },
}

impl RenderError {
    /// The CLI exit code: 2 for a bad input file (unreadable, malformed, inconsistent),
    /// 1 for everything else.
    pub fn exit_code(&self) -> u8 {
        match self {
            RenderError::Read { .. }
            | RenderError::Parse { .. }
            | RenderError::Invalid { .. }
            | RenderError::Option { .. } => 2,
            RenderError::Write { .. } | RenderError::Raster { .. } => 1,
        }
    }

    pub(crate) fn write(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        RenderError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}

/// Result alias of this crate.
pub type Result<T, E = RenderError> = std::result::Result<T, E>;
