//! Which intersection backend answers the rays, by name.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which intersection backend answers the rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Intel Embree 4, through FFI.
    Embree,
    /// The project's own 8-wide BVH.
    Native,
}

impl Backend {
    /// Every backend, built in or not.
    pub const ALL: [Backend; 2] = [Backend::Embree, Backend::Native];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Embree => "embree",
            Backend::Native => "native",
        }
    }

    /// Whether this build includes the backend.
    pub fn is_available(self) -> bool {
        match self {
            Backend::Embree => cfg!(feature = "embree"),
            Backend::Native => true,
        }
    }

    /// Embree when built in, else native.
    pub fn default_available() -> Backend {
        if Backend::Embree.is_available() {
            Backend::Embree
        } else {
            Backend::Native
        }
    }

    /// The backends this build has.
    pub fn available() -> Vec<Backend> {
        Self::ALL.into_iter().filter(|b| b.is_available()).collect()
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "embree" => Ok(Backend::Embree),
            "native" => Ok(Backend::Native),
            _ => Err(format!("unknown backend '{s}' (expected embree or native)")),
        }
    }
}
