extern crate std;
use std::vec::Vec;

use super::*;
use crate::body::BodyDimensions;
use crate::math::{Quat, Rotation, Vec3, Vector};
use crate::time::Instant;
use proptest::prelude::*;

fn frame_from(seed: &[f32]) -> SegmentFrame {
    // Deterministic frame whose every field depends on `seed` values.
    let s = |i: usize| seed[i % seed.len()];
    let mut f = SegmentFrame {
        t: Instant::from_micros(123_456_789),
        flags: FrameFlags(1),
        ..Default::default()
    };
    for (i, seg) in f.segments.iter_mut().enumerate() {
        let axis = Vec3::new(s(i) + 0.1, s(i + 1) - 0.2, s(i + 2) + 0.3)
            .normalized()
            .unwrap_or(Vec3::new(0.0, 1.0, 0.0));
        seg.orientation = Rotation::from_quat(Quat::from_axis_angle(axis, s(i + 3) * 3.0));
        seg.angular_velocity = Vector::new(s(i + 4) * 30.0, s(i + 5) * -20.0, s(i + 6) * 10.0);
        seg.acceleration = Vector::new(s(i + 7) * 150.0, s(i + 8) * -100.0, s(i + 9) * 50.0);
    }
    f.pelvis_position = Vector::new(s(1) * 1000.0, s(2) + 1.0, s(3) * -500.0);
    for (k, foot) in f.feet.iter_mut().enumerate() {
        foot.force = Vector::new(s(k) * 300.0, s(k + 1) * 1500.0, s(k + 2) * -200.0);
        foot.cop = [s(k + 3) * 0.5, s(k + 4) * -0.3];
        foot.free_moment = s(k + 5) * 20.0;
        foot.contact = if k == 0 {
            Contact::Stance
        } else {
            Contact::Swing
        };
    }
    for (i, st) in f.sensors.iter_mut().enumerate() {
        *st = SensorStatus((i as u8 * 7 + 3) & 0x0f);
    }
    f
}

fn encode_vec<M: Channel>(m: &M, seq: u32) -> Vec<u8> {
    let mut out = [0u8; MAX_WIRE];
    let n = encode(m, seq, &mut out).expect("encodes");
    out[..n].to_vec()
}

fn decode_all<M: Channel>(bytes: &[u8]) -> (Vec<Received<M>>, Vec<DecodeError>, DecoderStats) {
    let mut d = Decoder::<M>::new();
    let (mut ok, mut err) = (Vec::new(), Vec::new());
    d.feed_slice(bytes, |r| match r {
        Ok(m) => ok.push(m),
        Err(e) => err.push(e),
    });
    (ok, err, d.stats())
}

#[test]
fn segment_frame_payload_length_is_the_stated_constant() {
    let f = frame_from(&[0.3, -0.7, 0.9, 0.1]);
    let mut buf = [0u8; MAX_PAYLOAD];
    let body = HubMessage::Frame(f).encode_body(&mut buf).expect("fits");
    assert_eq!(HEADER + body, SEGMENT_FRAME_PAYLOAD);
}

#[test]
fn worst_case_segment_frame_is_at_most_384_bytes() {
    // Worst case for COBS: no zero bytes anywhere. Saturated, non-zero values everywhere.
    let mut f = frame_from(&[0.99, -0.99, 0.98]);
    f.t = Instant::from_micros(u64::MAX);
    f.flags = FrameFlags(0xff);
    for s in f.segments.iter_mut() {
        s.angular_velocity = Vector::new(1e6, -1e6, 1e6);
        s.acceleration = Vector::new(-1e6, 1e6, -1e6);
    }
    f.pelvis_position = Vector::new(1e9, -1e9, 1e9);
    for foot in f.feet.iter_mut() {
        foot.force = Vector::new(1e9, 1e9, -1e9);
        foot.cop = [1e9, -1e9];
        foot.free_moment = 1e9;
    }
    for st in f.sensors.iter_mut() {
        *st = SensorStatus(0x0f);
    }
    let mut worst = 0;
    for seq in [u32::MAX, 0xfefe_fefe, 1, 0] {
        let wire = encode_vec(&HubMessage::Frame(f), seq);
        worst = worst.max(wire.len());
    }
    assert!(worst <= 384, "worst frame {worst} bytes");
}

#[test]
fn host_messages_round_trip() {
    let msgs = [
        HostMessage::Start,
        HostMessage::Stop,
        HostMessage::Calibrate {
            start_us: 1_500_000,
            window_us: 500_000,
        },
        HostMessage::SetBodyDimensions(BodyDimensions {
            height_m: 1.8,
            mass_kg: 72.6,
        }),
        HostMessage::Ping { token: 0xdead_beef },
    ];
    let mut stream = Vec::new();
    for (i, m) in msgs.iter().enumerate() {
        stream.extend(encode_vec(m, i as u32));
    }
    let (ok, err, stats) = decode_all::<HostMessage>(&stream);
    assert!(err.is_empty());
    assert_eq!(ok.iter().map(|r| r.msg).collect::<Vec<_>>(), msgs.to_vec());
    assert_eq!(stats.lost, 0);
}

#[test]
fn another_channel_is_a_schema_mismatch_not_a_message() {
    let wire = encode_vec(&HostMessage::Ping { token: 7 }, 0);
    let (ok, err, stats) = decode_all::<HubMessage>(&wire);
    assert!(ok.is_empty());
    assert_eq!(err.len(), 1);
    assert!(
        matches!(err[0].kind, FrameError::SchemaMismatch { found, expected }
        if found == HostMessage::KEY && expected == HubMessage::KEY)
    );
    assert_eq!(stats.schema_mismatch, 1);
    assert_eq!(stats.corrupt, 0);
}

#[test]
fn a_version_bump_is_reported_with_both_keys() {
    // Same bytes but a different key, CRC recomputed: what a newer hub would send.
    let mut payload = Vec::new();
    payload.extend_from_slice(&(HubMessage::KEY ^ 0x0101).to_le_bytes());
    payload.extend_from_slice(&0u32.to_le_bytes());
    payload.extend_from_slice(&[2, 5, 0, 0, 0]);
    let crc = CRC32.checksum(&payload);
    payload.extend_from_slice(&crc.to_le_bytes());
    let mut wire = [0u8; 64];
    let n = cobs::encode(&payload, &mut wire);
    let (ok, err, _) = decode_all::<HubMessage>(&[&wire[..n], &[0]].concat());
    assert!(ok.is_empty());
    assert!(matches!(err[0].kind, FrameError::SchemaMismatch { .. }));
}

#[test]
fn losses_and_corruption_are_counted_exactly() {
    let f = frame_from(&[0.1, 0.2]);
    let mut stream = Vec::new();
    let mut expected_ok = Vec::new();
    // 100 frames: drop seq 10..13 (3 frames), corrupt 40 and 41 (CRC), garbage bursts
    // terminated by a delimiter before 60 and 80 (each one corrupt chunk, no frame lost).
    for seq in 0..100u32 {
        if (10..13).contains(&seq) {
            continue;
        }
        let mut w = encode_vec(&HubMessage::Frame(f), seq);
        if seq == 40 || seq == 41 {
            w[20] ^= 0x10;
        }
        if seq == 60 || seq == 80 {
            stream.extend_from_slice(&[0x13, 0x37, 0xff, 0x42, 0x99, 0x00]);
        }
        if seq != 40 && seq != 41 {
            expected_ok.push(seq);
        }
        stream.extend(w);
    }
    let (ok, err, stats) = decode_all::<HubMessage>(&stream);
    assert_eq!(ok.iter().map(|r| r.seq).collect::<Vec<_>>(), expected_ok);
    assert_eq!(
        stats.lost, 3,
        "the 3 dropped; the 2 damaged arrived and are counted once, as corrupt"
    );
    assert_eq!(stats.corrupt, 4, "2 CRC failures + 2 garbage chunks");
    assert_eq!(err.len(), 4);
    let arrival = |seq: u32| ok.iter().find(|r| r.seq == seq).map(|r| r.arrival);
    assert_eq!(arrival(13), Some(Arrival::AfterGap { lost: 3 }));
    assert_eq!(arrival(42), Some(Arrival::AfterGap { lost: 0 }));
    assert_eq!(arrival(60), Some(Arrival::InOrder));
    assert_eq!(stats.bytes, stream.len() as u64);
}

#[test]
fn every_single_bit_flip_is_detected() {
    let f = frame_from(&[0.42, -0.17, 0.83]);
    let frames: Vec<Vec<u8>> = (0..3)
        .map(|s| encode_vec(&HubMessage::Frame(f), s))
        .collect();
    let bits = frames[0].len() * 8;
    for bit in 0..bits {
        let mut first = frames[0].clone();
        first[bit / 8] ^= 1 << (bit % 8);
        let stream = [first, frames[1].clone(), frames[2].clone()].concat();
        let (ok, _err, stats) = decode_all::<HubMessage>(&stream);
        assert!(
            ok.iter().all(|r| r.seq != 0),
            "flip of bit {bit} not detected"
        );
        assert_eq!(
            ok.last().map(|r| r.seq),
            Some(2),
            "flip of bit {bit} lost the frame after next"
        );
        assert!(stats.corrupt >= 1, "flip of bit {bit} not counted");
    }
}

#[test]
fn a_frame_with_a_full_cobs_block_takes_the_general_path() {
    // Every quantised value with two non-zero bytes: the segments alone are 306 bytes in a row
    // without a zero, so COBS needs a full block and its extra code byte.
    use super::quantize::PackedQuat;
    let mut f = frame_from(&[0.3, -0.7, 0.9]);
    let q = PackedQuat([0x11, 0x22, 0x33, 0x44, 0x55, 0x26]).unpack();
    for seg in f.segments.iter_mut() {
        seg.orientation = Rotation::from_quat_unchecked(q);
        seg.angular_velocity = Vector::new(0x0123 as f32, 0x0456 as f32, 0x0789 as f32)
            .scale(resolution::ANGULAR_VELOCITY);
        seg.acceleration = Vector::new(0x0abc as f32, 0x0def as f32, 0x0321 as f32)
            .scale(resolution::ACCELERATION);
    }
    let mut enc = Encoder::new();
    let fast = enc.encode_frame(&f, 0x0102_0304).expect("encodes").to_vec();
    assert_eq!(fast, encode_vec(&HubMessage::Frame(f), 0x0102_0304));
    // One code byte more than the in-place form has room for.
    assert_eq!(fast.len(), SEGMENT_FRAME_PAYLOAD + 4 + 3);
}

fn arb_frame() -> impl Strategy<Value = SegmentFrame> {
    (
        proptest::collection::vec(-1.0f32..1.0, 8..40),
        0u64..u64::MAX / 2,
    )
        .prop_map(|(v, t)| {
            let mut f = frame_from(&v);
            f.t = Instant::from_micros(t);
            f
        })
}

proptest! {
    // A fixed seed: the same cases on every run and machine (no flaky CI), none written back
    // into the source tree.
    #![proptest_config(ProptestConfig {
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5742_1de5),
        failure_persistence: None,
        cases: 512,
        ..ProptestConfig::default()
    })]

    #[test]
    fn cobs_encoding_gives_the_cobs_crates_bytes(
        data in proptest::collection::vec(prop_oneof![Just(0u8), 1u8..=255, 1u8..=255], 0..1100),
        run in 250usize..260,
    ) {
        // Random bytes, and long zero-free runs around the 254-byte block limit.
        for input in [data.clone(), std::vec![7u8; run], [std::vec![7u8; run], data].concat()] {
            let mut ours = std::vec![0u8; cobs::max_encoding_length(input.len())];
            let mut theirs = ours.clone();
            let n = super::cobs_encode(&input, &mut ours);
            let m = cobs::encode(&input, &mut theirs);
            prop_assert_eq!(&ours[..n], &theirs[..m]);
        }
    }

    #[test]
    fn cobs_in_place_gives_the_cobs_crates_bytes(
        data in proptest::collection::vec(prop_oneof![Just(0u8), 1u8..=255, 1u8..=255], 0..1100),
        run in 250usize..260,
        cut in 0usize..1100,
    ) {
        // As above, and full blocks after some zeros (so that the undo has codes to follow).
        let head = &data[..cut.min(data.len())];
        for input in [
            data.clone(),
            std::vec![7u8; run],
            [head, &std::vec![7u8; run][..]].concat(),
            [head, &std::vec![7u8; run][..], &data[..]].concat(),
        ] {
            let mut buf = std::vec![0xAAu8; cobs::max_encoding_length(input.len()) + 1];
            buf[1..=input.len()].copy_from_slice(&input);
            let mut scratch = std::vec![0u8; input.len()];
            let n = super::cobs_in_place(&mut buf, input.len(), &mut scratch);
            let mut theirs = std::vec![0u8; cobs::max_encoding_length(input.len())];
            let m = cobs::encode(&input, &mut theirs);
            prop_assert_eq!(&buf[..n], &theirs[..m]);
        }
    }

    #[test]
    fn the_encoders_frame_is_the_general_encoding(f in arb_frame(), seq in any::<u32>()) {
        let mut enc = Encoder::new();
        let fast = enc.encode_frame(&f, seq).map_err(|e| TestCaseError::fail(std::format!("{e}")))?.to_vec();
        prop_assert_eq!(fast, encode_vec(&HubMessage::Frame(f), seq));
    }

    #[test]
    fn the_borrowed_wire_form_encodes_as_the_owned_one(f in arb_frame(), token in any::<u32>()) {
        let status = crate::protocol::Status { t_us: 12_345, frames: token, ..Default::default() };
        let identity = crate::hub::HubIdentity { firmware_version: "0.1.0", board: "test" };
        let info = crate::hub::Hub::new(identity, crate::pipeline::PipelineConfig::default())
            .device_info();
        for m in [
            HubMessage::Frame(f),
            HubMessage::Status(status.clone()),
            HubMessage::DeviceInfo(info.clone()),
            HubMessage::Pong { token },
        ] {
            let mut fast = [0u8; MAX_PAYLOAD];
            let n = m.encode_wire(&mut fast).map_err(|e| TestCaseError::fail(std::format!("{e}")))?;
            let mut owned = [0u8; MAX_PAYLOAD];
            let owned = postcard::to_slice(&m.to_wire(), &mut owned).map_err(|e| TestCaseError::fail(std::format!("{e}")))?;
            prop_assert_eq!(&fast[..n], &owned[..]);
        }
    }

    #[test]
    fn frames_round_trip_within_resolution(f in arb_frame(), seq in any::<u32>()) {
        let wire = encode_vec(&HubMessage::Frame(f), seq);
        let (ok, err, _) = decode_all::<HubMessage>(&wire);
        prop_assert!(err.is_empty());
        prop_assert_eq!(ok.len(), 1);
        prop_assert_eq!(ok[0].seq, seq);
        let HubMessage::Frame(g) = &ok[0].msg else { panic!("not a frame") };
        prop_assert_eq!(g.t, f.t);
        prop_assert_eq!(g.flags, f.flags);
        prop_assert_eq!(g.sensors, f.sensors);
        let w_tol = 0.1f32.to_radians();
        for (a, b) in f.segments.iter().zip(g.segments.iter()) {
            let err_deg = a.orientation.angle_to(b.orientation).to_degrees();
            prop_assert!(err_deg <= 0.01, "orientation error {}°", err_deg);
            prop_assert!((a.angular_velocity - b.angular_velocity).norm() <= w_tol);
            prop_assert!((a.acceleration - b.acceleration).norm() <= 0.01);
        }
        for (a, b) in f.feet.iter().zip(g.feet.iter()) {
            prop_assert!((a.force - b.force).norm() <= 1.0);
            // Half a step, plus f32 rounding of the division and product.
            prop_assert!((a.cop[0] - b.cop[0]).abs() <= 0.0005 + 1e-6 && (a.cop[1] - b.cop[1]).abs() <= 0.0005 + 1e-6);
            prop_assert!((a.free_moment - b.free_moment).abs() <= 0.005 + 1e-5);
            prop_assert_eq!(a.contact, b.contact);
        }
        prop_assert!((f.pelvis_position - g.pelvis_position).norm() <= 1e-3);
    }

    #[test]
    fn garbage_never_panics_and_every_byte_is_counted(bytes in proptest::collection::vec(any::<u8>(), 0..4000)) {
        let (ok, err, stats) = decode_all::<HubMessage>(&bytes);
        prop_assert_eq!(stats.bytes, bytes.len() as u64);
        prop_assert_eq!(ok.len() as u64, stats.ok);
        prop_assert_eq!(err.len() as u64, stats.corrupt + stats.schema_mismatch + stats.malformed);
    }

    #[test]
    fn a_good_frame_after_garbage_and_a_delimiter_is_recovered(
        garbage in proptest::collection::vec(any::<u8>(), 0..3000), seq in any::<u32>()
    ) {
        let f = frame_from(&[0.5, 0.25]);
        let stream = [garbage, std::vec![0u8], encode_vec(&HubMessage::Frame(f), seq)].concat();
        let (ok, _, _) = decode_all::<HubMessage>(&stream);
        prop_assert_eq!(ok.last().map(|r| r.seq), Some(seq));
    }
}

#[test]
fn a_duplicate_is_behind_and_a_zero_after_others_a_restart() {
    let f = frame_from(&[0.1]);
    let seqs = [0u32, 1, 2, 2, 1, 3, 0, 1];
    let stream: Vec<u8> = seqs
        .iter()
        .flat_map(|&s| encode_vec(&HubMessage::Frame(f), s))
        .collect();
    let (ok, _, stats) = decode_all::<HubMessage>(&stream);
    let arrivals: Vec<Arrival> = ok.iter().map(|r| r.arrival).collect();
    use Arrival::*;
    assert_eq!(
        arrivals,
        std::vec![InOrder, InOrder, InOrder, Behind, Behind, InOrder, Restart, InOrder]
    );
    assert_eq!((stats.out_of_order, stats.restarts, stats.lost), (2, 1, 0));
}
