//! Standard output of the commands, and how a command ends.
//!
//! Every line a command prints goes through [`outln!`] / [`out!`], which write to stdout,
//! flush, and turn a write error into a [`CliError`] instead of panicking as `println!`
//! does. A closed stdout (`EPIPE`: `graspd score ... | head`) is [`CliError::StdoutClosed`],
//! which the command returns like any error and [`super::main`] ends with exit status 0 and
//! nothing on stderr.

use std::fmt;
use std::io::{self, Write};

/// Why a command stopped before finishing.
#[derive(Debug)]
pub enum CliError {
    /// What went wrong, for stderr (exit status 2).
    Failed(String),
    /// The reader of stdout went away (`EPIPE`): nothing more can be printed, and nothing
    /// is wrong (exit status 0, nothing on stderr).
    StdoutClosed,
}

impl From<String> for CliError {
    fn from(message: String) -> Self {
        CliError::Failed(message)
    }
}

impl From<&str> for CliError {
    fn from(message: &str) -> Self {
        CliError::Failed(message.to_string())
    }
}

/// Writes `args` to stdout and flushes, so that a closed pipe is seen at this write.
/// `BrokenPipe` is [`CliError::StdoutClosed`]; any other error fails the command.
pub fn write_stdout(args: fmt::Arguments) -> Result<(), CliError> {
    let mut out = io::stdout().lock();
    out.write_fmt(args)
        .and_then(|()| out.flush())
        .map_err(|e| match e.kind() {
            io::ErrorKind::BrokenPipe => CliError::StdoutClosed,
            _ => CliError::Failed(format!("cannot write to stdout: {e}")),
        })
}

/// `print!` for commands: writes to stdout and evaluates to `Result<(), CliError>`
/// (see [`write_stdout`]).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::output::write_stdout(format_args!($($arg)*))
    };
}

/// `println!` for commands: writes a line to stdout and evaluates to
/// `Result<(), CliError>` (see [`write_stdout`]).
macro_rules! outln {
    () => {
        $crate::cli::output::write_stdout(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::cli::output::write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}

pub(crate) use {out, outln};
