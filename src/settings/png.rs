//! How hard a PNG is compressed: the `png` crate's levels by the names `--png-compression`
//! takes. The picture is the same at every level; only the file's size and the time to write
//! it differ (docs/perf/2026-12-25-gltf/README.md has the figures).

use serde::{Deserialize, Serialize};

/// How hard a PNG is compressed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PngCompression {
    /// `fdeflate`'s fast encoder with the adaptive filter: the quickest to write.
    #[default]
    Fast,
    /// zlib's balanced level.
    Default,
    /// zlib's best level, for a file that is written once and kept.
    Best,
}

impl PngCompression {
    /// Every level, fastest first.
    pub const ALL: [PngCompression; 3] = [PngCompression::Fast, PngCompression::Default, PngCompression::Best];

    /// The name the command line and scene files use.
    pub fn name(self) -> &'static str {
        match self {
            PngCompression::Fast => "fast",
            PngCompression::Default => "default",
            PngCompression::Best => "best",
        }
    }
}
