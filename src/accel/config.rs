//! How the acceleration structures are built: one [`BuildConfig`] for both backends, each
//! reading its own part. `whitted info` shows it; `render` takes it from its flags.

use super::native::{Isa, LEAF_PRIMITIVES};
use crate::error::{Error, Result};

/// From this many stored triangles Embree builds its compact BVH by default (about half the
/// memory, a few per cent slower rays).
pub const COMPACT_FROM_TRIANGLES: usize = 4_000_000;

/// Embree's BVH build quality (`RTC_BUILD_QUALITY_*`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Quality {
    /// `RTC_BUILD_QUALITY_LOW`: fastest build.
    Low,
    #[default]
    /// `RTC_BUILD_QUALITY_MEDIUM`: Embree's default.
    Medium,
    /// `RTC_BUILD_QUALITY_HIGH`: spatial splits, slowest build.
    High,
}

impl Quality {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Quality::Low => "low",
            Quality::Medium => "medium",
            Quality::High => "high",
        }
    }
}

/// When Embree builds its compact BVH (`RTC_SCENE_FLAG_COMPACT`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Compaction {
    /// From [`COMPACT_FROM_TRIANGLES`] stored triangles.
    #[default]
    Auto,
    /// Always.
    On,
    /// Never.
    Off,
}

impl Compaction {
    /// Whether a scene of `triangles` stored triangles is built compact.
    pub fn applies(self, triangles: usize) -> bool {
        match self {
            Compaction::Auto => triangles >= COMPACT_FROM_TRIANGLES,
            Compaction::On => true,
            Compaction::Off => false,
        }
    }
}

/// How to build an acceleration structure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuildConfig {
    /// Build threads (`None`: every core). The native build runs on the current rayon pool,
    /// so callers limit it with `ThreadPool::install`; Embree gets its own thread count.
    pub threads: Option<usize>,
    /// Embree: build quality.
    pub quality: Quality,
    /// Embree: when the BVH is compact.
    pub compact: Compaction,
    /// Native: the instruction set the queries run with (`None`: the best this CPU has).
    pub isa: Option<Isa>,
    /// Native: the most primitives a leaf holds before it is split (4 or 8: one or two blocks
    /// of four).
    pub leaf_primitives: usize,
}

impl Default for BuildConfig {
    fn default() -> Self {
        BuildConfig {
            threads: None,
            quality: Quality::default(),
            compact: Compaction::default(),
            isa: None,
            leaf_primitives: LEAF_PRIMITIVES[LEAF_PRIMITIVES.len() - 1],
        }
    }
}

impl BuildConfig {
    /// Checks what the flags cannot: an ISA this CPU runs and a leaf size the layout has.
    pub fn check(&self) -> Result<()> {
        if !LEAF_PRIMITIVES.contains(&self.leaf_primitives) {
            return Err(Error::InvalidInput(format!(
                "a native leaf holds {} primitives, not {}",
                LEAF_PRIMITIVES.map(|n| n.to_string()).join(" or "),
                self.leaf_primitives
            )));
        }
        Ok(())
    }

    /// The instruction set the native queries run with.
    pub fn native_isa(&self) -> Isa {
        self.isa.unwrap_or_else(Isa::best)
    }

    /// What it builds over a scene of `triangles` stored triangles, one line per backend.
    pub fn describe(&self, triangles: usize) -> [String; 2] {
        let compact = match (self.compact, self.compact.applies(triangles)) {
            (Compaction::Auto, on) => format!(
                "compact {} (auto: from {COMPACT_FROM_TRIANGLES} triangles)",
                if on { "on" } else { "off" }
            ),
            (_, on) => format!("compact {}", if on { "on" } else { "off" }),
        };
        [
            format!("embree  quality {}, {compact}", self.quality.name()),
            format!(
                "native  8-wide BVH, leaves of up to {} primitives, queries in {}{}",
                self.leaf_primitives,
                self.native_isa().description(),
                if self.isa.is_none() {
                    " (the best this CPU runs)"
                } else {
                    ""
                }
            ),
        ]
    }
}
