//! Where a byte offset falls in a text file: its 1-based line and column, for messages that
//! name the place an input is wrong.

/// The 1-based (line, column) of byte `offset` in `text` (an offset past the end is taken as
/// the end); the column counts bytes.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text.as_bytes()[..offset.min(text.len())];
    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
    let column = 1 + before.iter().rev().take_while(|&&b| b != b'\n').count();
    (line, column)
}

#[cfg(test)]
mod tests {
    #[test]
    fn lines_and_columns_count_from_one() {
        let t = "ab\ncd\n\nef";
        assert_eq!(super::line_column(t, 0), (1, 1));
        assert_eq!(super::line_column(t, 4), (2, 2));
        assert_eq!(super::line_column(t, 7), (4, 1));
        assert_eq!(super::line_column(t, 999), (4, 3));
    }
}
