//! Numbers as lab files write them: decimal, with `inf`/`nan` in any case.

/// Parses a number as OpenSim writes them (also `inf`, `-Inf`, `NaN`).
pub fn parse_f64(s: &str) -> Option<f64> {
    let t = s.trim();
    match t.to_ascii_lowercase().as_str() {
        "inf" | "+inf" | "infinity" | "+infinity" => Some(f64::INFINITY),
        "-inf" | "-infinity" => Some(f64::NEG_INFINITY),
        "nan" => Some(f64::NAN),
        _ => t.parse().ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_decimals_and_the_spelled_out_specials() {
        assert_eq!(parse_f64(" 1.5e3 "), Some(1500.0));
        assert_eq!(parse_f64("-Infinity"), Some(f64::NEG_INFINITY));
        assert!(parse_f64("NaN").is_some_and(f64::is_nan));
        assert_eq!(parse_f64("1,5"), None);
    }
}
