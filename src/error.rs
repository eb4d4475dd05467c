//! The library's error type. The binary maps [`Error::is_bad_input`] to exit code 2.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: {message}", path.display())]
    SceneFile { path: PathBuf, message: String },
    #[error("{}: {message}", path.display())]
    Obj { path: PathBuf, message: String },
    #[error("{0}")]
    InvalidInput(String),
    #[error("Embree: {0}")]
    Embree(String),
    #[error("backend '{0}' is not available in this build")]
    BackendUnavailable(String),
    #[error("{}: {message}", path.display())]
    Output { path: PathBuf, message: String },
    #[error("{0}")]
    Render(String),
    #[error("interrupted")]
    Interrupted,
}

impl Error {
    /// True when the fault is in what the user gave us (exit code 2), not in the machine.
    pub fn is_bad_input(&self) -> bool {
        match self {
            // Io errors are raised reading the user's inputs (outputs use `Output`).
            Error::Io { .. } => true,
            Error::SceneFile { .. } | Error::Obj { .. } | Error::InvalidInput(_) | Error::BackendUnavailable(_) => true,
            Error::Embree(_) | Error::Output { .. } | Error::Render(_) | Error::Interrupted => false,
        }
    }

    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
