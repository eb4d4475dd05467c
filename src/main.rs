//! The `whitted` binary: parse the command line and hand it to the subcommands in `cmd/`.

mod cmd;

use clap::Parser;

fn main() -> std::process::ExitCode {
    cmd::run(cmd::args::Cli::parse()).into()
}
