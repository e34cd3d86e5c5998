//! The parameter section's records, walked again for the few parameters c3dio 0.8 parses but
//! does not hand on.
//!
//! c3dio takes the groups it understands out of its parameter table as it builds its own
//! structures, and in 0.8.0 some values are lost on the way:
//! - `EVENT:TIMES`: read into an empty list (it loops `0..len % 2`), so every event's time
//!   comes from the header's event block, which Vicon Nexus and Qualisys leave empty (all 0 s);
//!   `EVENT:LABELS` is dropped unless the header carries the event-label key;
//! - `FORCE_PLATFORM:CAL_MATRIX`: each TYPE-4 plate's matrix is appended after the plates' list,
//!   so no plate ever receives one;
//! - `FORCE_PLATFORM:CHANNEL`: narrowed to `u8` (a channel past 255 wraps).
//!
//! This module is no second C3D reader: it walks only the record chain of the parameter section
//! (C3D User Guide, "The Parameter Section": a record per group or parameter, each with its
//! name, its group id, the offset of the next record and, for a parameter, its type,
//! dimensions and values) and keeps the values as they are stored. c3dio has parsed the same
//! section first, so a file reaching here is one c3dio accepted; every read is still checked.

use super::error::C3dError;
use std::path::Path;

/// The number encoding of a C3D file, from the parameter section's processor byte.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Encoding {
    /// Intel (84): little-endian IEEE.
    Intel,
    /// DEC (85): little-endian integers, VAX F-floating reals.
    Dec,
    /// SGI/MIPS (86): big-endian IEEE.
    Mips,
}

impl Encoding {
    fn u16(self, b: [u8; 2]) -> u16 {
        match self {
            Encoding::Intel | Encoding::Dec => u16::from_le_bytes(b),
            Encoding::Mips => u16::from_be_bytes(b),
        }
    }

    fn i16(self, b: [u8; 2]) -> i16 {
        match self {
            Encoding::Intel | Encoding::Dec => i16::from_le_bytes(b),
            Encoding::Mips => i16::from_be_bytes(b),
        }
    }

    fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Encoding::Intel => f32::from_le_bytes(b),
            Encoding::Mips => f32::from_be_bytes(b),
            // VAX F-floating: the two 16-bit words swapped, and an exponent bias and hidden-bit
            // position that together make the IEEE reading 4 times the value.
            Encoding::Dec => f32::from_le_bytes([b[2], b[3], b[0], b[1]]) / 4.0,
        }
    }
}

/// A parameter's values, as stored.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Values {
    /// Type −1: characters (a `dims[0]`-wide string per column).
    Chars(Vec<u8>),
    /// Type 1: bytes.
    Bytes(Vec<u8>),
    /// Type 2: 16-bit integers.
    Ints(Vec<i16>),
    /// Type 4: 32-bit reals.
    Floats(Vec<f32>),
}

/// One parameter record.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Record {
    /// Its group's name, upper case.
    pub group: String,
    /// Its name, upper case.
    pub name: String,
    /// Its dimensions (empty for a scalar).
    pub dims: Vec<usize>,
    pub values: Values,
}

impl Record {
    /// The values as reals (integers and bytes converted), if numeric.
    pub fn reals(&self) -> Option<Vec<f64>> {
        match &self.values {
            Values::Floats(v) => Some(v.iter().map(|&x| f64::from(x)).collect()),
            Values::Ints(v) => Some(v.iter().map(|&x| f64::from(x)).collect()),
            Values::Bytes(v) => Some(v.iter().map(|&x| f64::from(x)).collect()),
            Values::Chars(_) => None,
        }
    }

    /// The values as strings: one per column of a character array, trimmed.
    pub fn strings(&self) -> Vec<String> {
        let Values::Chars(c) = &self.values else {
            return Vec::new();
        };
        let width = self.dims.first().copied().unwrap_or(c.len()).max(1);
        c.chunks(width)
            .map(|s| String::from_utf8_lossy(s).trim().to_string())
            .collect()
    }
}

/// The parameter records of a file.
#[derive(Debug, Clone, Default)]
pub(crate) struct Records {
    records: Vec<Record>,
}

impl Records {
    /// The record `group:name` (any case), if present.
    pub fn get(&self, group: &str, name: &str) -> Option<&Record> {
        self.records
            .iter()
            .find(|r| r.group.eq_ignore_ascii_case(group) && r.name.eq_ignore_ascii_case(name))
    }

    /// Walks the parameter section of the C3D file `bytes`.
    pub fn read(path: &Path, bytes: &[u8]) -> Result<Records, C3dError> {
        let bad = |offset: usize| C3dError::ParameterSection {
            path: path.to_path_buf(),
            offset,
        };
        // Header word 1, low byte: the parameter section's first 512-byte block (1-based).
        let first_block = usize::from(*bytes.first().ok_or_else(|| bad(0))?);
        let start = first_block.checked_sub(1).ok_or_else(|| bad(0))? * 512;
        let encoding = match bytes.get(start + 3) {
            Some(84) => Encoding::Intel,
            Some(85) => Encoding::Dec,
            Some(86) => Encoding::Mips,
            _ => return Err(bad(start + 3)),
        };
        let mut groups: Vec<(u8, String)> = Vec::new();
        let mut pending: Vec<(u8, Record)> = Vec::new();
        let mut at = start + 4;
        loop {
            let mut cur = Cursor {
                bytes,
                at,
                encoding,
            };
            let record_start = at;
            let name_len = cur.u8().ok_or_else(|| bad(record_start))? as i8;
            let id = cur.u8().ok_or_else(|| bad(record_start))? as i8;
            if name_len == 0 || id == 0 {
                break;
            }
            let name = cur.text(usize::from(name_len.unsigned_abs()));
            let name = name.ok_or_else(|| bad(record_start))?.to_ascii_uppercase();
            let link_at = cur.at;
            let next = usize::from(cur.u16().ok_or_else(|| bad(record_start))?);
            if id < 0 {
                // −128 has no positive i8: the group's number is kept unsigned.
                groups.push((id.unsigned_abs(), name));
            } else {
                let record = cur.parameter(name).ok_or_else(|| bad(record_start))?;
                pending.push((id.unsigned_abs(), record));
            }
            if next == 0 {
                break;
            }
            at = link_at + next;
        }
        let records = pending
            .into_iter()
            .filter_map(|(id, mut r)| {
                let (_, group) = groups.iter().find(|(g, _)| *g == id)?;
                r.group = group.clone();
                Some(r)
            })
            .collect();
        Ok(Records { records })
    }
}

/// A reading position in the file's bytes.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
    encoding: Encoding,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let s = self.bytes.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }

    fn u8(&mut self) -> Option<u8> {
        self.take(1).map(|b| b[0])
    }

    fn u16(&mut self) -> Option<u16> {
        let e = self.encoding;
        self.take(2).map(|b| e.u16([b[0], b[1]]))
    }

    fn text(&mut self, n: usize) -> Option<String> {
        self.take(n)
            .map(|b| String::from_utf8_lossy(b).into_owned())
    }

    /// A parameter's type, dimensions and values, after its name and link.
    fn parameter(&mut self, name: String) -> Option<Record> {
        let kind = self.u8()? as i8;
        let n_dims = usize::from(self.u8()?);
        let dims: Vec<usize> = self.take(n_dims)?.iter().map(|&d| usize::from(d)).collect();
        // Up to 255 dimensions of up to 255 each: a damaged record's product can overflow.
        let count = dims.iter().try_fold(1usize, |n, &d| n.checked_mul(d))?;
        let e = self.encoding;
        let values = match kind {
            -1 => Values::Chars(self.take(count)?.to_vec()),
            1 => Values::Bytes(self.take(count)?.to_vec()),
            2 => Values::Ints(
                self.take(count.checked_mul(2)?)?
                    .chunks_exact(2)
                    .map(|b| e.i16([b[0], b[1]]))
                    .collect(),
            ),
            4 => Values::Floats(
                self.take(count.checked_mul(4)?)?
                    .chunks_exact(4)
                    .map(|b| e.f32([b[0], b[1], b[2], b[3]]))
                    .collect(),
            ),
            _ => return None,
        };
        Some(Record {
            group: String::new(),
            name,
            dims,
            values,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal file: a header block pointing to a parameter section in block 2 holding the
    /// group EVENT (id 3) and its parameter TIMES (2 × 2 reals), Intel encoding.
    fn file(encoding: u8, times: [f32; 4]) -> Vec<u8> {
        let mut b = vec![0u8; 1024];
        b[0] = 2;
        b[512 + 3] = encoding;
        let mut p = Vec::new();
        // group: name length, id −3, name, next offset, description length
        p.extend([5u8, (-3i8) as u8]);
        p.extend(b"EVENT");
        p.extend(3u16.to_le_bytes());
        p.push(0);
        // parameter: name length, group id 3, name, next (0 = last), type 4, dims 2 [2, 2]
        p.extend([5u8, 3]);
        p.extend(b"TIMES");
        p.extend(0u16.to_le_bytes());
        p.extend([4u8, 2, 2, 2]);
        for t in times {
            let v = match encoding {
                85 => {
                    let l = (t * 4.0).to_le_bytes();
                    [l[2], l[3], l[0], l[1]]
                }
                _ => t.to_le_bytes(),
            };
            p.extend(v);
        }
        p.push(0);
        b[516..516 + p.len()].copy_from_slice(&p);
        b
    }

    #[test]
    fn a_parameter_is_found_by_group_and_name_in_intel_and_dec_encodings() {
        for enc in [84u8, 85] {
            let bytes = file(enc, [0.0, 3.59, 0.0, 4.05]);
            let r = Records::read(Path::new("t.c3d"), &bytes).expect("walks");
            let t = r.get("event", "Times").expect("EVENT:TIMES");
            assert_eq!(t.dims, vec![2, 2]);
            let v = t.reals().expect("reals");
            assert!(
                (v[1] - 3.59).abs() < 1e-6 && (v[3] - 4.05).abs() < 1e-6,
                "{v:?}"
            );
        }
    }

    #[test]
    fn a_record_cut_short_names_its_byte() {
        let mut bytes = file(84, [0.0; 4]);
        bytes.truncate(540);
        let err = Records::read(Path::new("t.c3d"), &bytes).expect_err("cut");
        assert!(matches!(err, C3dError::ParameterSection { offset, .. } if offset > 512));
    }

    #[test]
    fn dimensions_whose_product_overflows_and_group_minus_128_are_damage_not_a_panic() {
        // A group numbered −128, then a parameter of 255 dimensions of 255 each.
        let mut b = vec![0u8; 2048];
        b[0] = 2;
        b[512 + 3] = 84;
        let mut p = vec![1u8, 0x80, b'G'];
        p.extend(3u16.to_le_bytes());
        p.push(0);
        p.extend([1u8, 1, b'P']);
        p.extend(0u16.to_le_bytes());
        p.extend([4u8, 255]);
        p.extend([255u8; 255]);
        b[516..516 + p.len()].copy_from_slice(&p);
        let err = Records::read(Path::new("t.c3d"), &b).expect_err("damaged");
        assert!(matches!(err, C3dError::ParameterSection { offset, .. } if offset > 512));
    }
}
