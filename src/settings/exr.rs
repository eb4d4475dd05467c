//! How an EXR is compressed: OpenEXR's lossless methods by the names `--exr-compression` takes.
//! The samples are the same with every one; only the file's size and the time to write it
//! differ (docs/perf/2026-12-25-epyc-zen5-image-write/README.md has the figures).

use serde::{Deserialize, Serialize};

/// How an EXR is compressed (all lossless).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExrCompression {
    /// None: the quickest to write, the largest file.
    None,
    /// Run lengths: quick, and small where the image is flat (a background).
    #[default]
    Rle,
    /// zlib over single scan lines.
    Zips,
    /// zlib over blocks of 16 scan lines: smaller, several times slower to write.
    Zip,
    /// Wavelets and Huffman codes: smallest for noisy images, the slowest.
    Piz,
}

impl ExrCompression {
    /// Every method, fastest first.
    pub const ALL: [ExrCompression; 5] = [
        ExrCompression::None,
        ExrCompression::Rle,
        ExrCompression::Zips,
        ExrCompression::Zip,
        ExrCompression::Piz,
    ];

    /// The name the command line and scene files use.
    pub fn name(self) -> &'static str {
        match self {
            ExrCompression::None => "none",
            ExrCompression::Rle => "rle",
            ExrCompression::Zips => "zips",
            ExrCompression::Zip => "zip",
            ExrCompression::Piz => "piz",
        }
    }
}
