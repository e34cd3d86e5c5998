//! A sensor axis as settings files write it: `x`, `y`, `z`, signed by a leading `-` (or `+`),
//! in any case — OpenSense's `base_heading_axis`, a sensor map's `left_axis`, `--heading`.

/// The axis' index (0 x, 1 y, 2 z) and sign.
pub fn parse_axis(s: &str) -> Option<(usize, f64)> {
    let s = s.trim().to_ascii_lowercase();
    let (sign, name) = match s.strip_prefix('-') {
        Some(rest) => (-1.0, rest),
        None => (1.0, s.strip_prefix('+').unwrap_or(&s)),
    };
    let index = ["x", "y", "z"].iter().position(|a| *a == name)?;
    Some((index, sign))
}

/// The axis as a unit vector.
pub fn unit_axis(s: &str) -> Option<[f64; 3]> {
    let (i, sign) = parse_axis(s)?;
    let mut v = [0.0; 3];
    v[i] = sign;
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_axes_in_any_case() {
        assert_eq!(parse_axis("z"), Some((2, 1.0)));
        assert_eq!(parse_axis("-X"), Some((0, -1.0)));
        assert_eq!(unit_axis("+y"), Some([0.0, 1.0, 0.0]));
        assert_eq!(parse_axis("w"), None);
    }
}
