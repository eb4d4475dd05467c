//! Progress on the terminal: a spinner per phase and a tile bar while rendering, drawn only
//! when stderr is a terminal; and the Ctrl-C handler that cancels a render.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use whitted::render::{CancelToken, Progress};

fn drawn() -> bool {
    std::io::stderr().is_terminal()
}

/// A spinner naming a phase (loading, building), cleared when dropped.
pub struct Phase(ProgressBar);

impl Phase {
    pub fn start(message: String, quiet: bool) -> Phase {
        if quiet || !drawn() {
            return Phase(ProgressBar::hidden());
        }
        let spinner = ProgressBar::new_spinner().with_message(message);
        spinner.enable_steady_tick(std::time::Duration::from_millis(120));
        Phase(spinner)
    }
}

impl Drop for Phase {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

/// A tile progress bar, cleared when dropped.
pub struct TileBar(ProgressBar);

impl TileBar {
    pub fn new(quiet: bool) -> TileBar {
        if quiet || !drawn() {
            return TileBar(ProgressBar::hidden());
        }
        let bar = ProgressBar::new(0);
        if let Ok(style) = ProgressStyle::with_template("rendering [{bar:40}] {percent:>3}% {elapsed} (eta {eta})") {
            bar.set_style(style.progress_chars("=> "));
        }
        TileBar(bar)
    }
}

impl Progress for TileBar {
    fn start(&self, tiles: u64) {
        self.0.set_length(tiles);
    }

    fn tile_done(&self) {
        self.0.inc(1);
    }
}

impl Drop for TileBar {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

/// A token that Ctrl-C cancels. The handler is installed once per process (a second render in
/// the same process gets a fresh token the handler cancels instead).
pub fn cancel_on_ctrl_c() -> CancelToken {
    use std::sync::{Mutex, OnceLock};
    static CURRENT: OnceLock<Mutex<CancelToken>> = OnceLock::new();
    let token = CancelToken::new();
    let slot = CURRENT.get_or_init(|| {
        let _ = ctrlc::set_handler(|| {
            if let Some(t) = CURRENT.get().and_then(|m| m.lock().ok()) {
                t.cancel();
            }
        });
        Mutex::new(token.clone())
    });
    if let Ok(mut t) = slot.lock() {
        *t = token.clone();
    }
    token
}
