//! `stride decode`: decode a hub stream from a file or a TCP connection.

use super::paths::Files;
use super::CliError;
use std::io::Read;
use std::path::PathBuf;
use stride_host::stream::{describe_losses, schema_error, StreamDecoder};

/// Decode a hub → host stream and summarise it.
///
/// Examples:
///   stride decode capture.bin
///   stride decode --tcp 127.0.0.1:4000 --csv segments.csv
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// A file holding the raw stream, or a stride recording.
    #[arg(required_unless_present = "tcp", conflicts_with = "tcp")]
    pub file: Option<PathBuf>,
    /// Read the stream from a TCP address (e.g. the firmware's UART under QEMU).
    #[arg(long)]
    pub tcp: Option<String>,
    /// Write the segment frames to this CSV file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<(), CliError> {
    Files::new()
        .input_opt("the stream", a.file.as_ref())
        .output_opt("--csv", a.csv.as_ref())
        .check()?;
    let mut d = StreamDecoder::new();
    let source;
    if let Some(path) = &a.file {
        source = path.display().to_string();
        let bytes = std::fs::read(path)
            .map_err(|e| CliError::Failed(format!("cannot read {source}: {e}")))?;
        if bytes.starts_with(&stride_host::recording::MAGIC) {
            // A recording: check its header, then decode the stream it holds.
            stride_host::recording::Header::parse(&bytes, path)
                .map_err(|e| CliError::InvalidData(e.to_string()))?;
            d.feed(&stride_host::recording::Recording::stream(&bytes));
        } else {
            d.feed(&bytes);
        }
    } else if let Some(addr) = &a.tcp {
        source = addr.clone();
        let mut s = std::net::TcpStream::connect(addr)
            .map_err(|e| CliError::Failed(format!("cannot connect to {addr}: {e}")))?;
        let mut buf = [0u8; 4096];
        loop {
            match s.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => {
                    d.feed(&buf[..n]);
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(CliError::Failed(format!("reading {addr}: {e}"))),
            }
        }
    } else {
        return Err(CliError::Failed("give a file or --tcp".into()));
    }
    let (decoded, stats, pending) = d.finish();
    refuse_empty(&source, &decoded, &stats)?;
    if let Some(path) = &a.csv {
        stride_lab::atomic::write(path, |w| {
            stride_host::segments_csv::write(w, &decoded.frames)
        })
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", path.display())))?;
    }
    let mean_bytes = if decoded.frame_bytes.is_empty() {
        0.0
    } else {
        decoded.frame_bytes.iter().sum::<usize>() as f64 / decoded.frame_bytes.len() as f64
    };
    if a.json {
        let v = serde_json::json!({
            "source": source.to_string(),
            "frames": decoded.frames.len(),
            "lost": stats.lost,
            "corrupt": stats.corrupt,
            "schema_mismatch": stats.schema_mismatch,
            "malformed": stats.malformed,
            "out_of_order_dropped": stats.out_of_order,
            "hub_restarts": stats.restarts,
            "time_breaks": decoded.time_breaks.len(),
            "truncated_tail_bytes": pending,
            "mean_frame_bytes": (mean_bytes * 10.0).round() / 10.0,
        });
        println!("{v}");
    } else {
        if let Some(dev) = &decoded.device {
            println!(
                "{source}: hub {} firmware {} (protocol v{}), {} Hz frames",
                dev.board, dev.firmware_version, dev.protocol_version, dev.frame_rate_hz
            );
        }
        println!(
            "{} segment frames, {mean_bytes:.1} bytes each on the wire",
            decoded.frames.len()
        );
        println!("{}", describe_losses(&stats, pending));
        if !decoded.time_breaks.is_empty() {
            println!(
                "{}",
                stride_host::stream::describe_time_breaks(&decoded.time_breaks)
            );
        }
        for e in decoded.errors.iter().take(10) {
            println!("  {source}: {e}");
        }
    }
    Ok(())
}

/// Refuses a stream with nothing valid in it — no bytes at all, only another protocol's frames,
/// or no message that decodes — before anything is written.
fn refuse_empty(
    source: &str,
    decoded: &stride_host::stream::Decoded,
    stats: &stride_core::protocol::DecoderStats,
) -> Result<(), CliError> {
    if stats.bytes == 0 {
        return Err(CliError::InvalidData(format!(
            "{source}: empty: no bytes of a stride stream in it"
        )));
    }
    if stats.ok == 0 {
        if let Some(e) = schema_error(&decoded.errors) {
            return Err(CliError::InvalidData(format!("{source}: {e}")));
        }
        return Err(CliError::InvalidData(format!(
            "{source}: no valid stride message in {} bytes",
            stats.bytes
        )));
    }
    Ok(())
}
