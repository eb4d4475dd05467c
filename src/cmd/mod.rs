//! The subcommands: each file turns checked arguments into library calls and prints the
//! results. Nothing here traces a ray; everything here may print.

/// `println!` for results on stdout, except that a reader gone away (`whitted info x | head -1`)
/// ends the process quietly with the status a shell gives a process its pipe closed on (128 +
/// SIGPIPE), where `println!` would panic.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout().lock(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(141);
            }
            eprintln!("whitted: error: cannot write to stdout: {e}");
            std::process::exit(1);
        }
    }};
}

pub mod args;
mod bench;
mod checkpoint;
pub mod choices;
mod exit;
mod generate;
mod info;
mod job;
mod log;
mod merge;
mod paths;
mod plan;
mod progress;
mod render;
mod status;
mod task;
mod validate;
mod values;

pub use exit::Exit;

use args::{Cli, Command};
use log::Log;

/// Runs one command line to its exit code.
pub fn run(cli: Cli) -> Exit {
    let log = Log::new(cli.quiet, cli.verbose);
    progress::watch_signals();
    let result = match cli.command {
        Command::Render(a) => render::run(a, &log),
        Command::Generate(a) => generate::run(a, &log),
        Command::Bench(a) => bench::run(a, &log),
        Command::Validate(a) => validate::run(a, &log),
        Command::Info(a) => info::run(a, &log),
        Command::Plan(a) => plan::run(a, &log),
        Command::Merge(a) => merge::run(a, &log),
        Command::Status(a) => status::run(a, &log),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            log.error(&e);
            Exit::of_error(&e)
        }
    }
}
