//! What stops an IMU import.

/// An import that cannot be made from the sensors given.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// A sensor the mapping names that no file brings, or a file no mapping names.
    #[error("{0}")]
    Mapping(String),
    /// A sensor without the channels the import needs.
    #[error("sensor {sensor} ({segment}): {message}")]
    Sensor {
        sensor: String,
        segment: &'static str,
        message: String,
    },
    /// The sensors' recordings do not overlap in time.
    #[error("the sensors' recordings do not overlap in time: {0}")]
    NoOverlap(String),
    /// The heading cannot be set.
    #[error("{0}")]
    Heading(String),
}
