//! The `stride` command line: one module per subcommand, [`values`], the quantities of
//! their numeric options as value parsers, and [`paths`], the check that no output replaces an
//! input.
//!
//! Exit codes: 0 success; 1 an error (file, network, firmware); 2 bad usage; 3 the input was read
//! but is not valid stride data (another protocol version, nothing decodable).

pub mod analyze;
pub mod bench;
#[cfg(feature = "eval")]
pub mod bench_opensense;
pub mod bench_replay;
pub mod convert;
pub mod decode;
#[cfg(feature = "sim")]
pub mod demo;
#[cfg(feature = "eval")]
pub mod eval;
pub mod ik;
pub mod import;
pub mod live;
pub mod model;
pub mod paths;
pub mod record;
pub mod report;
#[cfg(feature = "sim")]
pub mod simulate;
pub mod values;

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "stride",
    version,
    about = "Gait kinetics from 17 body-worn IMUs",
    long_about = None,
    after_help = "A session: stride record --port /dev/ttyACM0 --calibrate 1 walk.rec; \
stride analyze walk.rec --out results/; stride report results/\n\
Try it without a hub: stride simulate --serve 127.0.0.1:4000 & stride live --tcp 127.0.0.1:4000\n\
Exit codes: 0 success; 1 an error (file, network, firmware); 2 bad usage; \
3 the input was read but is not valid stride data (another version, nothing decodable). \
`stride <command> --help` for each command's examples."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    Analyze(analyze::Args),
    Bench(bench::Args),
    Convert(convert::Args),
    Decode(decode::Args),
    #[cfg(feature = "sim")]
    Demo(demo::Args),
    /// Evaluations against reference data (e.g. orientation on BROAD).
    #[cfg(feature = "eval")]
    #[command(subcommand_required = true)]
    Eval(eval::Args),
    Ik(ik::Args),
    /// The built-in lower-limb model: write it as .osim, compare its moment arms.
    #[command(subcommand_required = true)]
    Model(model::Args),
    /// Import another system's recording (Xsens MVN BVH).
    #[command(subcommand_required = true)]
    Import(import::Args),
    Live(live::Args),
    Record(record::Args),
    Report(report::Args),
    #[cfg(feature = "sim")]
    Simulate(simulate::Args),
}

/// An error with the exit code it maps to.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("{0}")]
    Failed(String),
    #[error("{0}")]
    InvalidData(String),
    /// Bad usage found past clap: an output that is an input, an output folder of another run.
    #[error("{0}")]
    Usage(String),
}

impl CliError {
    /// A library error as the CLI's: a failure to read or write (exit 1) when an I/O error
    /// that is not about the data is among its causes (a permission, a missing file, a full
    /// disk), else invalid data (exit 3).
    pub fn from_error(e: &(dyn std::error::Error + 'static)) -> CliError {
        let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
        while let Some(c) = cause {
            if let Some(io) = c.downcast_ref::<std::io::Error>() {
                use std::io::ErrorKind::{InvalidData, UnexpectedEof};
                if !matches!(io.kind(), InvalidData | UnexpectedEof) {
                    return CliError::Failed(e.to_string());
                }
            }
            cause = c.source();
        }
        CliError::InvalidData(e.to_string())
    }

    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Failed(_) => 1,
            CliError::InvalidData(_) => 3,
            CliError::Usage(_) => 2,
        }
    }
}

pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Analyze(a) => analyze::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Convert(a) => convert::run(a),
        Command::Decode(a) => decode::run(a),
        #[cfg(feature = "sim")]
        Command::Demo(a) => demo::run(a),
        #[cfg(feature = "eval")]
        Command::Eval(a) => eval::run(a),
        Command::Ik(a) => ik::run(a),
        Command::Model(a) => model::run(a),
        Command::Import(a) => import::run(a),
        Command::Live(a) => live::run(a),
        Command::Record(a) => record::run(a),
        Command::Report(a) => report::run(a),
        #[cfg(feature = "sim")]
        Command::Simulate(a) => simulate::run(a),
    }
}
