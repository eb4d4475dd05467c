//! Ray counts by kind, gathered per tile and summed.

use std::ops::AddAssign;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayCounts {
    pub primary: u64,
    pub shadow: u64,
    pub reflection: u64,
    pub refraction: u64,
}

impl RayCounts {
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
    pub rays: RayCounts,
    pub seconds: f64,
    /// Pixels rendered.
    pub pixels: u64,
}

impl RenderStats {
    /// Primary rays traced per pixel, on average (what adaptive sampling actually spent).
    pub fn primary_per_pixel(&self) -> f64 {
        self.rays.primary as f64 / self.pixels.max(1) as f64
    }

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
