//! `stride`: the command line over the stride crates; errors become exit codes here only.

use clap::Parser;
use std::process::ExitCode;
mod commands;

use commands::{run, Cli};

fn main() -> ExitCode {
    // Like other Unix tools, end quietly when the reader of our output goes away
    // (`stride … | head`) instead of failing to print.
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; restores the default
    // action of one signal.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("stride: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
