//! The library's error type. The binary maps [`Error::is_bad_input`] to exit code 2.

use std::path::PathBuf;

/// Everything that can go wrong, by whose fault it is (see [`Error::is_bad_input`]).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An input file could not be read.
    #[error("{}: {}", path.display(), io_message(cause))]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said (not a `source`: the message above already says it, and
        /// error reports that print the chain would say it twice).
        cause: std::io::Error,
    },
    /// A scene file is malformed or asks for something impossible.
    #[error("{}: {message}", path.display())]
    SceneFile {
        /// The scene file.
        path: PathBuf,
        /// What is wrong, with the line where known.
        message: String,
    },
    /// An OBJ (or MTL) file is malformed.
    #[error("{}: {message}", path.display())]
    Obj {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line where known.
        message: String,
    },
    /// A glTF file is malformed, or needs what whitted does not support.
    #[error("{}: {message}", path.display())]
    Gltf {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the object (`mesh 'Box' (0), primitive 1`).
        message: String,
    },
    /// A value or a combination of values that cannot work.
    #[error("{0}")]
    InvalidInput(String),
    /// Embree reported an error (its own message).
    #[error("Embree: {0}")]
    Embree(String),
    /// A backend this build does not include.
    #[error("backend '{0}' is not available in this build")]
    BackendUnavailable(String),
    /// An output file could not be written.
    #[error("{}: {message}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A fault while rendering (e.g. a panic caught at the FFI boundary).
    #[error("{0}")]
    Render(String),
    /// Cancelled through the render's `CancelToken`.
    #[error("interrupted")]
    Interrupted,
}

/// The system's message without Rust's " (os error N)" suffix, which says nothing to a user.
fn io_message(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

impl Error {
    /// True when the fault is in what the user gave us (exit code 2), not in the machine.
    pub fn is_bad_input(&self) -> bool {
        match self {
            // Io errors are raised reading the user's inputs (outputs use `Output`).
            Error::Io { .. } => true,
            Error::SceneFile { .. }
            | Error::Obj { .. }
            | Error::Gltf { .. }
            | Error::InvalidInput(_)
            | Error::BackendUnavailable(_) => true,
            Error::Embree(_) | Error::Output { .. } | Error::Render(_) | Error::Interrupted => false,
        }
    }

    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, cause: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            cause,
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
