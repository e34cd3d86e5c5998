//! `stride simulate`: a simulated hub to connect `stride live` or `stride record` to.

use super::{values, CliError};
use std::io::Write;
use std::net::TcpListener;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use stride_host::simhub;
use stride_sim::Scenario;

/// Serve simulated walking as a hub on a TCP port.
///
/// For one client: 17 virtual IMUs at 1 kHz
/// through stride-core's hub (in process) or the hub firmware under QEMU (--firmware), in real
/// time unless --fast. The subject stands in N-pose for 2 s (the hub calibrates on it), then
/// walks; samples flow while the client has the hub streaming. Prints `serving on <addr>` once
/// listening.
///
/// Examples:
///   stride simulate --serve 127.0.0.1:4000 --seconds 60 &
///   stride live --tcp 127.0.0.1:4000
///   stride simulate --serve 127.0.0.1:0 --firmware firmware/target/thumbv7em-none-eabihf/release/qemu
///
/// Exit codes: 0 served; 1 could not listen or run the firmware; 2 bad usage.
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Address to listen on (port 0: any free port, printed).
    #[arg(long)]
    pub serve: String,
    /// Seconds of simulated time.
    #[arg(long, default_value_t = 60.0, value_parser = values::simulated_s)]
    pub seconds: f64,
    /// Seed of the sensors' noise and bias.
    #[arg(long, default_value_t = 1, value_parser = values::seed)]
    pub seed: u64,
    /// Not in real time: samples as fast as the client reads (in process), ticks as fast as the
    /// firmware runs under QEMU (--firmware).
    #[arg(long)]
    pub fast: bool,
    /// Run this hub firmware image under QEMU instead of the hub in process.
    #[arg(long)]
    pub firmware: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let l = TcpListener::bind(&a.serve)
        .map_err(|e| CliError::Failed(format!("cannot listen on {}: {e}", a.serve)))?;
    let addr = l
        .local_addr()
        .map_err(|e| CliError::Failed(format!("{}: {e}", a.serve)))?;
    println!("serving on {addr}");
    let _ = std::io::stdout().flush();
    let scenario = Scenario::walk(a.seconds, a.seed);
    let stop = AtomicBool::new(false);
    let served = match &a.firmware {
        Some(elf) => simhub::serve_qemu(&l, elf, &scenario, !a.fast, &stop)
            .map_err(|e| CliError::Failed(e.to_string()))?,
        None => simhub::serve_in_process(&l, &scenario, !a.fast, &stop)
            .map_err(|e| CliError::Failed(format!("{addr}: {e}")))?,
    };
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "sample_sets": served.sample_sets,
                "bytes_sent": served.bytes_sent,
                "commands": served.commands,
                "bad_commands": served.bad_commands,
                "client_left": served.client_left,
            })
        );
    } else {
        println!(
            "served {} sample sets, {} bytes; {} commands ({} bad){}",
            served.sample_sets,
            served.bytes_sent,
            served.commands,
            served.bad_commands,
            if served.client_left {
                "; the client left first"
            } else {
                ""
            }
        );
    }
    Ok(())
}
