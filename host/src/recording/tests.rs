//! The recording's tests: a simulated hub's stream recorded, read back, cut and damaged.

use super::reader::record_at;
use super::*;
use std::io::Write;
use std::path::Path;
use stride_core::protocol::{Decoder, HubMessage, Received, PROTOCOL_VERSION};

/// Frames as text: NaN (no estimate yet) compares equal to NaN.
fn same(
    a: &[stride_core::protocol::SegmentFrame],
    b: &[stride_core::protocol::SegmentFrame],
) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

fn stream(seconds: f64) -> Vec<u8> {
    stride_sim::Scenario::walk_after(0.5, seconds, 3).run_in_process()
}

fn record(bytes: &[u8], chunk: usize) -> Vec<u8> {
    let mut w = Writer::new(Vec::new()).expect("vec");
    for (k, c) in bytes.chunks(chunk).enumerate() {
        w.received(c, k as u64 * 100, |_| {}).expect("vec");
    }
    w.finish(1).expect("vec")
}

#[test]
fn a_recording_holds_the_stream_byte_for_byte_and_decodes_like_it() {
    let s = stream(1.2);
    // Chunks that split frames anywhere, as reads from a port do.
    let file = record(&s, 97);
    assert_eq!(Recording::stream(&file), s);
    let rec = Recording::from_bytes(&file, Path::new("t.rec")).expect("reads");
    let (d, stats, _) = crate::stream::decode_all(&s);
    assert!(same(&rec.decoded.frames, &d.frames));
    assert_eq!(rec.stats, stats);
    assert!(rec.decoded.device.is_some());
    assert!(rec.ended_cleanly && rec.truncated_tail.is_none());
    assert_eq!(rec.frame_host_us.len(), d.frames.len());
    // The index names every frame's record, in order, with its time.
    assert_eq!(rec.index.len(), d.frames.len());
    for (e, f) in rec.index.iter().zip(&d.frames) {
        assert_eq!(e.t_us, f.t.micros);
        let r = record_at(&file, e.offset as usize).expect("a record at the index offset");
        assert_eq!(r.tag, Tag::Wire);
    }
}

#[test]
fn a_cut_anywhere_in_the_last_frame_loses_only_that_frame() {
    let s = stream(0.8);
    let mut w = Writer::new(Vec::new()).expect("vec");
    w.received(&s, 0, |_| {}).expect("vec");
    let file = w.get_ref().clone(); // no END: the recorder was killed after the last frame
    let full = Recording::from_bytes(&file, Path::new("t.rec")).expect("reads");
    let n = full.decoded.frames.len();
    assert!(n > 100);
    // The last record holding a segment frame (the hub's final Status comes after it).
    let last_rec = scan(&file)
        .records
        .into_iter()
        .filter(|r| r.tag == Tag::Wire)
        .rfind(|r| {
            let mut d = Decoder::<HubMessage>::new();
            let mut frame = false;
            d.feed_slice(&r.body[8..], |m| {
                frame |= matches!(
                    m,
                    Ok(Received {
                        msg: HubMessage::Frame(_),
                        ..
                    })
                )
            });
            frame
        })
        .expect("a frame record");
    let last = last_rec.offset as usize;
    let last_end = last + 9 + last_rec.body.len();
    for cut in last..last_end {
        let rec = Recording::from_bytes(&file[..cut], Path::new("t.rec")).expect("reads");
        assert_eq!(rec.decoded.frames.len(), n - 1, "cut at byte {cut}");
        assert!(same(&rec.decoded.frames, &full.decoded.frames[..n - 1]));
        assert_eq!(rec.stats.corrupt, 0, "cut at byte {cut}");
        match rec.truncated_tail {
            None => assert_eq!(cut, last, "only a cut on the boundary leaves no tail"),
            Some(t) => {
                assert_eq!(t.offset as usize, last);
                assert_eq!(t.bytes as usize, cut - last);
            }
        }
    }
}

#[test]
fn a_damaged_record_in_the_middle_is_skipped_and_reported() {
    let s = stream(0.6);
    let mut file = record(&s, 4096);
    let full = Recording::from_bytes(&file, Path::new("t.rec")).expect("reads");
    let e = full.index[50];
    file[e.offset as usize + 40] ^= 0x55;
    let rec = Recording::from_bytes(&file, Path::new("t.rec")).expect("reads");
    assert_eq!(rec.damaged.len(), 1);
    assert_eq!(rec.damaged[0].offset, e.offset);
    assert_eq!(rec.decoded.frames.len(), full.decoded.frames.len() - 1);
    assert_eq!(rec.stats.lost, 1, "the skipped frame counts as lost");
    assert!(rec.describe_integrity().contains("damaged bytes skipped"));
}

#[test]
fn a_newer_format_or_protocol_is_refused_naming_the_version_needed() {
    let mut h = Header::current();
    h.format = FORMAT_VERSION + 1;
    let e = Header::parse(&h.to_bytes(), Path::new("new.rec")).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("new.rec") && msg.contains(&format!("format v{}", FORMAT_VERSION + 1)),
        "{msg}"
    );
    let mut h = Header::current();
    h.protocol = PROTOCOL_VERSION + 1;
    let msg = Header::parse(&h.to_bytes(), Path::new("p.rec"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains(&format!("protocol v{}", PROTOCOL_VERSION + 1)),
        "{msg}"
    );
    let msg = Header::parse(b"STRIDREC\x01\x00", Path::new("short.rec"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("damaged"), "{msg}");
    let msg = Header::parse(b"hello world, this is no recording", Path::new("x"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("not a stride recording"), "{msg}");
}

#[test]
fn appending_after_a_cut_drops_the_partial_record_and_goes_on() {
    let dir = std::env::temp_dir().join(format!("stride-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("append.rec");
    let _ = std::fs::remove_file(&path);
    let s = stream(0.6);
    // Split at a frame boundary: the first recorder wrote every byte it received.
    let half = s[s.len() / 2..]
        .iter()
        .position(|&b| b == 0)
        .expect("a delimiter")
        + s.len() / 2
        + 1;
    let mut w = Writer::create(&path).expect("create");
    w.received(&s[..half], 0, |_| {}).expect("write");
    drop(w);
    // A kill mid-record: a few bytes of a record that never completed.
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .expect("open");
    f.write_all(&[1, 200, 0]).expect("write");
    drop(f);
    let mut w = Writer::append(&path).expect("append");
    w.received(&s[half..], 1, |_| {}).expect("write");
    w.finish(2).expect("finish");
    let rec = Recording::open(&path).expect("reads");
    let (d, _, _) = crate::stream::decode_all(&s);
    assert!(rec.truncated_tail.is_none() && rec.damaged.is_empty());
    assert!(same(&rec.decoded.frames, &d.frames));
    assert!(rec.ended_cleanly);
}

#[test]
fn damage_crafted_to_look_like_records_is_searched_within_a_bound_and_said() {
    let s = stream(0.6);
    let good = record(&s, 4096);
    let full = Recording::from_bytes(&good, Path::new("t.rec")).expect("reads");
    // A note tag with a 65,520-byte length every 5 bytes: every fifth offset is a candidate
    // whose check is a 64 KiB CRC (quadratic: 31 s per MB before the bound).
    let mut crafted = good.clone();
    for _ in 0..(2 << 20) / 5 {
        crafted.extend_from_slice(&[4, 0xf0, 0xff, 0, 0]);
    }
    let rec = Recording::from_bytes(&crafted, Path::new("c.rec")).expect("reads");
    assert!(same(&rec.decoded.frames, &full.decoded.frames));
    let u = rec.unsearched.expect("left unsearched");
    assert_eq!(u.offset as usize, good.len());
    assert_eq!(u.bytes as usize, crafted.len() - good.len());
    assert!(rec.truncated_tail.is_none());
    assert!(
        rec.describe_integrity().contains("not searched"),
        "{}",
        rec.describe_integrity()
    );
    // Appending would cut what was not searched: refused.
    let path = std::env::temp_dir().join(format!("stride-unsearched-{}.rec", std::process::id()));
    std::fs::write(&path, &crafted).expect("write");
    let e = Writer::append(&path).err().expect("refused");
    assert!(e.to_string().contains("not be searched"), "{e}");
    assert_eq!(std::fs::read(&path).expect("read").len(), crafted.len());
    let _ = std::fs::remove_file(&path);

    // Real damage (random bytes) of the same size is searched to its end: one cut tail.
    let mut random = good.clone();
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    for _ in 0..(2 << 20) {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        random.push((x >> 24) as u8);
    }
    let rec = Recording::from_bytes(&random, Path::new("r.rec")).expect("reads");
    assert!(rec.unsearched.is_none());
    assert_eq!(
        rec.truncated_tail.map(|t| t.bytes as usize),
        Some(random.len() - good.len())
    );
}

#[test]
fn a_flood_of_delimiters_and_garbage_costs_its_bytes_not_a_record_each() {
    let s = stream(0.3);
    // 1 MB of idle delimiters and two-byte garbage frames, then the real stream.
    let mut flood = Vec::new();
    for k in 0..(1 << 19) {
        flood.extend_from_slice(if k % 2 == 0 { b"\x00\x00" } else { b"\x07\x00" });
    }
    let bytes = [flood.clone(), s.clone()].concat();
    let file = record(&bytes, 4096);
    assert_eq!(Recording::stream(&file), bytes, "byte for byte");
    let overhead = file.len() as f64 / bytes.len() as f64;
    assert!(
        overhead < 1.05,
        "{} bytes for {} ({overhead:.2}×)",
        file.len(),
        bytes.len()
    );
    let rec = Recording::from_bytes(&file, Path::new("flood.rec")).expect("reads");
    let (d, stats, _) = crate::stream::decode_all(&s);
    assert_eq!(rec.decoded.frames.len(), d.frames.len());
    assert_eq!(
        rec.stats.corrupt,
        stats.corrupt + (1 << 18),
        "each garbage frame counted"
    );
}
