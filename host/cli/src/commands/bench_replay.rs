//! `stride bench replay`: how fast raw IMU samples go through the hub's own fusion in process
//! (`stride import imu` and `stride eval imu` replay every sample through stride-core's
//! pipeline, [`stride_host::imu_import::replay`]), against real time.

use super::{values, CliError};
use std::path::Path;
use std::time::Instant;
use stride_lab::formats::imu::ImuSeries;

/// Time the replay of raw samples through the hub's fusion: SENSORS sensors at RATE Hz for
/// SECONDS of a gait-like motion (each sensor swinging about its own axis at 0.9 Hz with a
/// step-rate bounce), one thread; the fastest and the median of RUNS, and how many times faster
/// than real time.
///
/// Example: stride bench replay --sensors 17 --rate 1000 --seconds 60
#[derive(clap::Args, Debug)]
pub struct BenchReplay {
    /// Sensors (1–17).
    #[arg(long, default_value_t = 17, value_parser = clap::value_parser!(u8).range(1..=17))]
    pub sensors: u8,
    /// Sample rate, Hz (50–4000).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u16).range(50..=4000))]
    pub rate: u16,
    /// Recording length, s (1–3600).
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u16).range(1..=3600))]
    pub seconds: u16,
    /// Runs (the fastest and the median are reported).
    #[arg(long, default_value_t = 3, value_parser = values::repeat)]
    pub runs: usize,
}

/// One sensor's samples: a swing about an axis of its own, gravity and a bounce.
fn sensor(i: usize, rate: f64, seconds: f64) -> ImuSeries {
    let n = (rate * seconds) as usize;
    let mut s = ImuSeries::new(Path::new("bench"), format!("sensor {i}"));
    s.rate_hz = rate;
    s.time_s = (0..n).map(|k| k as f64 / rate).collect();
    let phase = i as f64 * 0.37;
    let axis = [phase.cos(), phase.sin(), 0.3];
    let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let omega = 2.0 * std::f64::consts::PI * 0.9;
    s.gyr = Some(
        s.time_s
            .iter()
            .map(|t| {
                let w = 3.0 * (omega * t + phase).cos();
                axis.map(|a| a / norm * w)
            })
            .collect(),
    );
    s.acc = Some(
        s.time_s
            .iter()
            .map(|t| {
                let bounce = 1.5 * (2.0 * omega * t).sin();
                [0.8 * (omega * t).sin(), bounce, 9.80665 + bounce]
            })
            .collect(),
    );
    s
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub fn run(b: &BenchReplay) -> Result<(), CliError> {
    let (rate, seconds) = (f64::from(b.rate), f64::from(b.seconds));
    let series: Vec<ImuSeries> = (0..usize::from(b.sensors))
        .map(|i| sensor(i, rate, seconds))
        .collect();
    let mut times = Vec::new();
    let mut frames = 0;
    for _ in 0..b.runs {
        let start = Instant::now();
        let fused = stride_host::imu_import::fuse(&series).map_err(|e| CliError::from_error(&e))?;
        times.push(start.elapsed().as_secs_f64());
        frames = fused.series.first().map_or(0, |s| s.time_s.len());
    }
    let best = times.iter().copied().fold(f64::INFINITY, f64::min);
    let med = median(&mut times);
    println!(
        "replay through the hub's fusion: {} sensors × {} Hz × {} s ({} samples, {frames} frames), {} runs",
        b.sensors,
        b.rate,
        b.seconds,
        usize::from(b.sensors) * series[0].time_s.len(),
        b.runs
    );
    println!(
        "  fastest {best:.3} s ({:.0}× real time), median {med:.3} s ({:.0}× real time); {:.0} ns per sample",
        seconds / best,
        seconds / med,
        best * 1e9 / (usize::from(b.sensors) * series[0].time_s.len()) as f64
    );
    Ok(())
}
