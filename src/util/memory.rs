//! How much memory the process may use: the system's, its cgroup's and the user's limits.

use std::path::Path;

/// The environment variable that sets a memory budget below what the machine has (bytes, or
/// with a `K`, `M` or `G` suffix): for a node shared with other jobs.
pub const MEMORY_LIMIT_VAR: &str = "WHITTED_MEMORY_LIMIT";

/// Memory a render may use: the least of what the system says is available (Linux
/// `MemAvailable`), what the process's cgroup has left (a batch scheduler's limit), and
/// [`MEMORY_LIMIT_VAR`]; `None` when none of them tells.
pub fn available_bytes() -> Option<u64> {
    let meminfo = || {
        let info = std::fs::read_to_string("/proc/meminfo").ok()?;
        let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kib * 1024)
    };
    let cgroup = || {
        let read = |f: &str| std::fs::read_to_string(Path::new("/sys/fs/cgroup").join(f)).ok();
        let max: u64 = read("memory.max")?.trim().parse().ok()?; // "max" when unlimited
        let current: u64 = read("memory.current")?.trim().parse().ok()?;
        Some(max.saturating_sub(current))
    };
    let budget = || parse_bytes(&std::env::var(MEMORY_LIMIT_VAR).ok()?);
    [meminfo(), cgroup(), budget()].into_iter().flatten().min()
}

/// `123`, `64K`, `512M`, `2G` (binary units) as bytes.
pub fn parse_bytes(s: &str) -> Option<u64> {
    let s = s.trim();
    let (digits, unit) = match s.char_indices().last()? {
        (i, c) if c.is_ascii_alphabetic() => (&s[..i], c.to_ascii_uppercase()),
        _ => (s, 'B'),
    };
    let shift = match unit {
        'B' => 0,
        'K' => 10,
        'M' => 20,
        'G' => 30,
        'T' => 40,
        _ => return None,
    };
    digits.trim().parse::<u64>().ok()?.checked_mul(1 << shift)
}
