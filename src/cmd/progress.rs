//! Progress on the terminal: a spinner per phase and a tile bar while rendering, drawn only
//! when stderr is a terminal; and the Ctrl-C handler that cancels a render.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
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

/// Tile progress: a bar on a terminal (tiles done, rays a second, ETA); elsewhere (a farm manager's log) `Progress: NN%` lines,
/// flushed, at most one a second and none in the first second, which Deadline-style progress
/// regexes parse.
pub enum TileBar {
    /// Drawn on the terminal, cleared when dropped, with the rays traced so far and since when.
    Bar(ProgressBar, AtomicU64, Instant),
    /// Lines on a log.
    Lines(LineProgress),
    /// Nothing (`--quiet`).
    Silent,
}

/// The state of [`TileBar::Lines`].
pub struct LineProgress {
    total: AtomicU64,
    done: AtomicU64,
    /// When the render started.
    started: Instant,
    /// The last percentage printed and when, behind a lock so lines come out in order.
    printed: Mutex<(Option<u64>, Instant)>,
}

impl TileBar {
    pub fn new(quiet: bool) -> TileBar {
        if quiet {
            return TileBar::Silent;
        }
        if !drawn() {
            return TileBar::Lines(LineProgress {
                total: AtomicU64::new(0),
                done: AtomicU64::new(0),
                started: Instant::now(),
                printed: Mutex::new((None, Instant::now())),
            });
        }
        let bar = ProgressBar::new(0);
        if let Ok(style) =
            ProgressStyle::with_template("rendering [{bar:32}] {pos}/{len} tiles {msg} {elapsed} (eta {eta})")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        TileBar::Bar(bar, AtomicU64::new(0), Instant::now())
    }
}

impl LineProgress {
    /// Prints the percentage done, at most once a second and not in a render's first second
    /// (a short render's log is its statistics alone), and 100% at the end of a longer one.
    fn report(&self) {
        let total = self.total.load(Ordering::Relaxed).max(1);
        let done = self.done.load(Ordering::Relaxed).min(total);
        let percent = done * 100 / total;
        let now = Instant::now();
        if now - self.started < LINE_INTERVAL {
            return;
        }
        if let Ok(mut last) = self.printed.lock() {
            let (last_percent, last_time) = *last;
            if last_percent < Some(percent) && (now - last_time >= LINE_INTERVAL || percent == 100) {
                *last = (Some(percent), now);
                let mut err = std::io::stderr().lock();
                let _ = writeln!(err, "Progress: {percent}%");
                let _ = err.flush();
            }
        }
    }
}

/// The least time between two progress lines in a log, and before the first.
const LINE_INTERVAL: Duration = Duration::from_secs(1);

impl Progress for TileBar {
    fn start(&self, tiles: u64) {
        match self {
            TileBar::Bar(b, ..) => b.set_length(tiles),
            TileBar::Lines(l) => {
                l.total.store(tiles, Ordering::Relaxed);
                l.done.store(0, Ordering::Relaxed);
                l.report();
            }
            TileBar::Silent => {}
        }
    }

    fn rays_traced(&self, rays: u64) {
        if let TileBar::Bar(b, traced, started) = self {
            let total = traced.fetch_add(rays, Ordering::Relaxed) + rays;
            let seconds = started.elapsed().as_secs_f64().max(1e-3);
            b.set_message(format!("{:.1} Mrays/s", total as f64 / seconds / 1e6));
        }
    }

    fn tile_done(&self) {
        match self {
            TileBar::Bar(b, ..) => b.inc(1),
            TileBar::Lines(l) => {
                l.done.fetch_add(1, Ordering::Relaxed);
                l.report();
            }
            TileBar::Silent => {}
        }
    }
}

impl Drop for TileBar {
    fn drop(&mut self) {
        if let TileBar::Bar(b, ..) = self {
            b.finish_and_clear();
        }
    }
}

/// The signal that stopped the work, if one did: `SIGINT` (Ctrl-C) or `SIGTERM` (what Slurm,
/// Kubernetes and AWS Batch send before they kill or pre-empt a job).
static STOPPED_BY: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(0);

/// The signal that stopped the work, if one did.
pub fn stopped_by() -> Option<i32> {
    match STOPPED_BY.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// The token the next signal cancels.
static CURRENT: std::sync::OnceLock<Mutex<CancelToken>> = std::sync::OnceLock::new();

/// Catches `SIGINT` and `SIGTERM` from now on (called once, as the command starts, so that a
/// signal during loading is not lost): each records itself and cancels the current token.
pub fn watch_signals() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let slot = CURRENT.get_or_init(|| Mutex::new(CancelToken::new()));
    if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) {
        std::thread::spawn(move || {
            for signal in signals.forever() {
                STOPPED_BY.store(signal, Ordering::SeqCst);
                if let Ok(t) = slot.lock() {
                    t.cancel();
                }
            }
        });
    }
}

/// A token that `SIGINT` or `SIGTERM` cancels: the render stops taking tiles, finishes those
/// under way, and returns `Error::Interrupted`. Cancelled already if a signal came first.
pub fn cancel_on_ctrl_c() -> CancelToken {
    let token = CancelToken::new();
    if stopped_by().is_some() {
        token.cancel();
    }
    if let Some(Ok(mut t)) = CURRENT.get().map(|m| m.lock()) {
        *t = token.clone();
    }
    // A signal between the first look and the swap cancelled the old token.
    if stopped_by().is_some() {
        token.cancel();
    }
    token
}
