//! Messages on stderr, by importance: errors always, warnings and statistics unless `--quiet`,
//! details only with `--verbose`.

/// Where the commands say things.
pub struct Log {
    quiet: bool,
    verbose: bool,
}

impl Log {
    pub fn new(quiet: bool, verbose: bool) -> Self {
        Log { quiet, verbose }
    }

    pub fn error(&self, e: &anyhow::Error) {
        eprintln!("whitted: error: {e:#}");
    }

    pub fn warn(&self, message: impl std::fmt::Display) {
        if !self.quiet {
            eprintln!("whitted: warning: {message}");
        }
    }

    /// Statistics and the names of files written.
    pub fn stat(&self, message: impl std::fmt::Display) {
        if !self.quiet {
            eprintln!("whitted: {message}");
        }
    }

    pub fn detail(&self, message: impl std::fmt::Display) {
        if self.verbose {
            eprintln!("whitted: {message}");
        }
    }

    pub fn is_quiet(&self) -> bool {
        self.quiet
    }
}

/// `n` and the noun, in the plural unless `n` is 1 ("1 plane", "2 planes").
pub fn count(n: impl Into<u64>, singular: &str, plural: &str) -> String {
    let n = n.into();
    format!("{n} {}", if n == 1 { singular } else { plural })
}
