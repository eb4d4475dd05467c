//! How a caller watches and stops a render: a progress observer and a cancellation token. The
//! library never draws or installs signal handlers itself; the command line does (`src/cmd/`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Told about a render's tiles as they finish (from the render threads).
pub trait Progress: Sync {
    /// The render has `tiles` tiles to do.
    fn start(&self, tiles: u64) {
        let _ = tiles;
    }
    /// One more tile is done.
    fn tile_done(&self) {}
    /// A finished tile traced `rays` rays (called before its `tile_done`).
    fn rays_traced(&self, rays: u64) {
        let _ = rays;
    }
}

/// A [`Progress`] that ignores everything.
pub struct NoProgress;

impl Progress for NoProgress {}

/// A flag shared between whoever may stop a render (a Ctrl-C handler, a farm worker's
/// deadline) and the render, which checks it before each tile. Clones share the flag.
#[derive(Clone, Debug, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    /// A token not yet cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks the render to stop (it finishes the tiles under way, then returns `Error::Interrupted`).
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether `cancel` has been called on this token or a clone of it.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}
