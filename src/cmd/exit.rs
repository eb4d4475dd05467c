//! The process's exit codes.

use whitted::Error;

/// What the process tells its caller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    /// Done as asked.
    Success = 0,
    /// The work ran and failed (a backend fault, an unwritable output, a failed validation).
    Failure = 1,
    /// Bad usage or bad input: nothing was done (clap also uses 2 for bad flags).
    BadInput = 2,
    /// Stopped by Ctrl-C (the shell's code for SIGINT); no final output was written.
    Interrupted = 130,
    /// Stopped by SIGTERM (128 + 15, what batch systems expect of a job they may requeue); no
    /// final output was written, and a checkpoint keeps the finished tiles.
    Terminated = 143,
}

impl Exit {
    /// The code for an error: the library's own kinds decide, anything else is a failure.
    pub fn of_error(e: &anyhow::Error) -> Exit {
        let ours = || e.chain().filter_map(|c| c.downcast_ref::<Error>());
        if ours().any(|e| matches!(e, Error::Interrupted)) {
            match super::progress::stopped_by() {
                Some(signal_hook::consts::SIGTERM) => Exit::Terminated,
                _ => Exit::Interrupted,
            }
        } else if ours().any(Error::is_bad_input) {
            Exit::BadInput
        } else {
            Exit::Failure
        }
    }
}

impl From<Exit> for std::process::ExitCode {
    fn from(e: Exit) -> Self {
        std::process::ExitCode::from(e as u8)
    }
}
