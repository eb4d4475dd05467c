//! The command line's named choices (`--backend native`, `--embree-quality high`, ...): each a
//! clap value enum and the library value it stands for.

use clap::ValueEnum;
use whitted::accel::{Backend, Quality};
use whitted::render::Aov;
use whitted::settings::{ExrCompression, PngCompression, TextureFilter};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PngCompressionArg {
    Fast,
    Default,
    Best,
}

impl From<PngCompressionArg> for PngCompression {
    fn from(c: PngCompressionArg) -> PngCompression {
        match c {
            PngCompressionArg::Fast => PngCompression::Fast,
            PngCompressionArg::Default => PngCompression::Default,
            PngCompressionArg::Best => PngCompression::Best,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExrCompressionArg {
    None,
    Rle,
    Zips,
    Zip,
    Piz,
}

impl From<ExrCompressionArg> for ExrCompression {
    fn from(c: ExrCompressionArg) -> ExrCompression {
        match c {
            ExrCompressionArg::None => ExrCompression::None,
            ExrCompressionArg::Rle => ExrCompression::Rle,
            ExrCompressionArg::Zips => ExrCompression::Zips,
            ExrCompressionArg::Zip => ExrCompression::Zip,
            ExrCompressionArg::Piz => ExrCompression::Piz,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TextureFilterArg {
    Ewa,
    Trilinear,
    Bilinear,
    Nearest,
}

impl From<TextureFilterArg> for TextureFilter {
    fn from(f: TextureFilterArg) -> TextureFilter {
        match f {
            TextureFilterArg::Ewa => TextureFilter::Ewa,
            TextureFilterArg::Trilinear => TextureFilter::Trilinear,
            TextureFilterArg::Bilinear => TextureFilter::Bilinear,
            TextureFilterArg::Nearest => TextureFilter::Nearest,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    Embree,
    Native,
}

impl From<BackendArg> for Backend {
    fn from(b: BackendArg) -> Backend {
        match b {
            BackendArg::Embree => Backend::Embree,
            BackendArg::Native => Backend::Native,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CompactArg {
    Auto,
    On,
    Off,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum QualityArg {
    Low,
    #[default]
    Medium,
    High,
}

impl From<QualityArg> for Quality {
    fn from(q: QualityArg) -> Self {
        match q {
            QualityArg::Low => Self::Low,
            QualityArg::Medium => Self::Medium,
            QualityArg::High => Self::High,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AovArg {
    Depth,
    Normal,
    Albedo,
}

impl From<AovArg> for Aov {
    fn from(a: AovArg) -> Aov {
        match a {
            AovArg::Depth => Aov::Depth,
            AovArg::Normal => Aov::Normal,
            AovArg::Albedo => Aov::Albedo,
        }
    }
}
