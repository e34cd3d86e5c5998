//! The fuzz targets: each reader of a file or a stream stride accepts, fed arbitrary bytes.
//! A target returns whatever the reader returns — an error is a fine outcome; a panic, a hang,
//! an abort or a runaway allocation is a finding.
//!
//! [`TARGETS`] lists them by name; `fuzz/fuzz_targets/<name>.rs` wraps each for cargo-fuzz
//! (libFuzzer), and the [`replay`] module runs each over seeds and their mutations on stable
//! Rust, inside `cargo test`.

use std::path::Path;

pub mod replay;

/// A target: its name (the cargo-fuzz binary's), what its seeds are (file extensions, from the
/// shared data folder), and the function.
pub struct Target {
    /// The cargo-fuzz binary's name (`fuzz/fuzz_targets/<name>.rs`).
    pub name: &'static str,
    /// The extensions of the shared data's files that seed it.
    pub seeds: &'static [&'static str],
    /// What it runs on one input.
    pub run: fn(&[u8]),
}

/// Every target.
pub const TARGETS: [Target; 10] = [
    Target {
        name: "stream_decoder",
        seeds: &["bin"],
        run: stream_decoder,
    },
    Target {
        name: "recording",
        seeds: &["rec"],
        run: recording,
    },
    Target {
        name: "bvh",
        seeds: &["bvh"],
        run: bvh,
    },
    Target {
        name: "trc",
        seeds: &["trc"],
        run: trc,
    },
    Target {
        name: "storage",
        seeds: &["mot", "sto"],
        run: storage,
    },
    Target {
        name: "osim",
        seeds: &["osim", "xml"],
        run: osim,
    },
    Target {
        name: "trial",
        seeds: &["toml"],
        run: trial,
    },
    Target {
        name: "c3d",
        seeds: &["c3d"],
        run: c3d,
    },
    Target {
        name: "xsens_mt",
        seeds: &["txt"],
        run: xsens_mt,
    },
    Target {
        name: "mvnx",
        seeds: &["mvnx"],
        run: mvnx,
    },
];

/// The name a target's input is given in messages.
const PATH: &str = "fuzz-input";

/// The hub's stream decoder, then the host's (time breaks, duplicates), byte by byte.
pub fn stream_decoder(data: &[u8]) {
    let (decoded, stats, _) = stride_host::stream::decode_all(data);
    let _ = stride_host::stream::describe_losses(&stats, 0);
    let _ = stride_host::stream::describe_time_breaks(&decoded.time_breaks);
}

/// A recording file: the scan for records, their decoding and the health bins.
pub fn recording(data: &[u8]) {
    if let Ok(r) = stride_host::recording::Recording::from_bytes(data, Path::new(PATH)) {
        let _ = r.describe_integrity();
        let _ = stride_host::session_analysis::session_summary(&r);
    }
}

/// A BVH motion file, and its mapping onto stride's segments.
pub fn bvh(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    if let Ok(b) = stride_lab::formats::bvh::Bvh::parse(&text, Path::new(PATH)) {
        let _ = stride_lab::formats::bvh::to_frames(&b, Path::new(PATH), 0.01);
    }
}

/// A `.trc` marker file.
pub fn trc(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let _ = stride_lab::formats::trc::Markers::parse(&text, Path::new(PATH));
}

/// An OpenSim `.mot` / `.sto` table.
pub fn storage(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let _ = stride_lab::formats::storage::Table::parse(&text, Path::new(PATH));
}

/// An OpenSim model (and so every XML input: they share the reader).
pub fn osim(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let _ = stride_msk::model::Model::parse(&text, PATH);
}

/// A trial file.
pub fn trial(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let _ = stride_lab::trial::TrialSpec::parse(&text, Path::new(PATH));
}

/// A C3D file: points, analog channels, force plates, events, subject parameters.
pub fn c3d(data: &[u8]) {
    let Ok(rec) = stride_lab::formats::c3d::parse_c3d(
        Path::new(PATH),
        data,
        stride_lab::formats::c3d::PlateOptions::default(),
    ) else {
        return;
    };
    // The IMU channels among its analog channels, and through the hub's fusion.
    if let Ok(imus) = stride_lab::formats::imu::c3d_imu::imus(&rec) {
        let _ = stride_host::imu_import::fuse(&imus);
    }
}

/// An Xsens MVN export (a streaming XML reader).
pub fn mvnx(data: &[u8]) {
    let _ = stride_lab::formats::imu::mvnx::parse(Path::new(PATH), data);
}

/// An Xsens MT Manager text export, and the import of its sensor as a pelvis with its own
/// heading (the segment frames a recording would hold).
pub fn xsens_mt(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    if let Ok(series) = stride_lab::formats::imu::xsens_mt::parse(Path::new(PATH), &text) {
        let placed = [stride_host::imu_import::Placed {
            segment: stride_core::body::Segment::Pelvis,
            series,
        }];
        let opts = stride_host::imu_import::ImportOptions {
            calibrate_s: 1.0,
            heading: stride_host::imu_import::Heading {
                segment: stride_core::body::Segment::Pelvis,
                axis: 0,
                sign: 1.0,
            },
            global_up: [0.0, 0.0, 1.0],
            common_heading: true,
            origin_s: None,
        };
        let _ = stride_host::imu_import::frames_from_orientations(&placed, &opts);
    }
}
