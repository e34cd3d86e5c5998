use clap::Parser;
use std::process::ExitCode;
use stride_host::cli::{run, Cli};

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("stride: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
