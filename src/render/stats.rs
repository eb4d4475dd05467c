//! Ray counts by kind, gathered per tile and summed.

use std::ops::AddAssign;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
/// Rays traced, by kind.
pub struct RayCounts {
    /// Camera rays (including adaptive refinements and AOV centre rays).
    pub primary: u64,
    /// Rays towards lights, one per transparent layer crossed.
    pub shadow: u64,
    /// Mirror rays.
    pub reflection: u64,
    /// Refracted rays.
    pub refraction: u64,
}

impl RayCounts {
    /// All rays.
    pub fn total(&self) -> u64 {
        self.primary + self.shadow + self.reflection + self.refraction
    }
}

impl AddAssign for RayCounts {
    fn add_assign(&mut self, o: Self) {
        self.primary += o.primary;
        self.shadow += o.shadow;
        self.reflection += o.reflection;
        self.refraction += o.refraction;
    }
}

/// What a render did and how long it took.
#[derive(Clone, Debug, Default)]
pub struct RenderStats {
    /// The rays it traced.
    pub rays: RayCounts,
    /// Wall-clock time of the render, in seconds.
    pub seconds: f64,
    /// Pixels rendered.
    pub pixels: u64,
}

impl RenderStats {
    /// Primary rays traced per pixel, on average (what adaptive sampling actually spent).
    pub fn primary_per_pixel(&self) -> f64 {
        self.rays.primary as f64 / self.pixels.max(1) as f64
    }

    /// Millions of rays per second, all kinds together.
    pub fn mrays_per_second(&self) -> f64 {
        if self.seconds > 0.0 {
            self.rays.total() as f64 / self.seconds / 1e6
        } else {
            0.0
        }
    }
}

/// Peak resident memory of this process so far (Linux `VmHWM`), if the system tells.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}
