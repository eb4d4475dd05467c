//! Tests' files on disk: a uniquely named file under the system's temporary folder, removed
//! when the handle is dropped.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A file written for a test, removed on drop.
pub(crate) struct TempFile(PathBuf);

impl TempFile {
    /// Writes `bytes` to a new file named `whitted-{stem}-{pid}-{n}.{ext}`.
    pub fn new(stem: &str, ext: &str, bytes: &[u8]) -> TempFile {
        static N: AtomicUsize = AtomicUsize::new(0);
        let path = std::env::temp_dir().join(format!(
            "whitted-{stem}-{}-{}.{ext}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::write(&path, bytes).unwrap();
        TempFile(path)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}
