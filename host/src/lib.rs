#![doc = include_str!("../README.md")]

pub mod analysis_folder;
#[cfg(feature = "sim")]
pub mod demo;
pub mod export;
pub mod health;
pub mod imu_import;
pub mod kinetics;
pub mod link;
pub mod recording;
pub mod report;
pub mod segments_csv;
pub mod session_analysis;
#[cfg(feature = "sim")]
pub mod simhub;
pub mod stream;
pub mod summary;
