//! `stride record`, `stride live` and `stride simulate` against hubs on local TCP ports.

mod common;

use common::{exited, scratch, stride, succeeded};
use std::io::{Read, Write};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use stride_core::protocol::{Decoder, HostMessage};
use stride_host::recording::Recording;
use stride_host::stream::decode_all;

fn tmp(name: &str) -> PathBuf {
    scratch("session", name)
}

/// A hub that sends `bytes` (after `hold` more, keeps the connection open until the client
/// leaves) and returns the commands it received.
fn fake_hub(bytes: Vec<u8>, hold: bool) -> (String, std::thread::JoinHandle<Vec<HostMessage>>) {
    let l = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = l.local_addr().expect("addr").to_string();
    let h = std::thread::spawn(move || {
        let (mut s, _) = l.accept().expect("accept");
        s.set_read_timeout(Some(Duration::from_millis(20)))
            .expect("timeout");
        let mut cmds = Vec::new();
        let mut d = Decoder::<HostMessage>::new();
        let mut buf = [0u8; 256];
        // Wait for the client's Start before streaming, as a hub does.
        let deadline = Instant::now() + Duration::from_secs(20);
        while !cmds.contains(&HostMessage::Start) && Instant::now() < deadline {
            if let Ok(n) = s.read(&mut buf) {
                d.feed_slice(&buf[..n], |r| cmds.extend(r.ok().map(|m| m.msg)));
            }
        }
        for c in bytes.chunks(1000) {
            if s.write_all(c).is_err() {
                return cmds;
            }
        }
        if hold {
            loop {
                match s.read(&mut buf) {
                    Ok(0) => break,
                    Ok(n) => d.feed_slice(&buf[..n], |r| cmds.extend(r.ok().map(|m| m.msg))),
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
                    Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                    Err(_) => break,
                }
            }
        }
        cmds
    });
    (addr, h)
}

fn frames_in(path: &Path) -> usize {
    Recording::open(path)
        .map(|r| r.decoded.frames.len())
        .unwrap_or(0)
}

#[test]
fn record_keeps_every_frame_the_hub_sent_and_the_commands() {
    let bytes = stride_sim::Scenario::walk(3.0, 2).run_in_process();
    let (expected, _, _) = decode_all(&bytes);
    let (addr, hub) = fake_hub(bytes.clone(), false);
    let file = tmp("whole.rec");
    let out = stride()
        .args([
            "record",
            "--tcp",
            &addr,
            "--height",
            "1.8",
            "--mass",
            "75",
            "--calibrate",
            "0.5",
            "--json",
        ])
        .arg(&file)
        .output()
        .expect("runs");
    succeeded(&out);
    let cmds = hub.join().expect("hub");
    assert!(
        matches!(cmds[0], HostMessage::SetBodyDimensions(_)),
        "{cmds:?}"
    );
    assert!(matches!(
        cmds[1],
        HostMessage::Calibrate {
            window_us: 500_000,
            ..
        }
    ));
    assert_eq!(cmds[2], HostMessage::Start);
    let rec = Recording::open(&file).expect("reads");
    assert_eq!(
        Recording::stream(&std::fs::read(&file).expect("read")),
        bytes
    );
    assert_eq!(rec.decoded.frames.len(), expected.frames.len());
    assert!(rec.ended_cleanly && rec.truncated_tail.is_none());
    assert_eq!(rec.sent.len(), 3, "the commands are in the recording");
    let summary = String::from_utf8_lossy(&out.stdout);
    let last = summary.lines().last().expect("a summary line");
    let v: serde_json::Value = serde_json::from_str(last).expect("json");
    assert_eq!(v["frames"], expected.frames.len() as u64);
    assert_eq!(v["lost"], 0);
    assert_eq!(v["ended"], "the hub closed the stream");
    // An existing recording is never overwritten.
    let again = stride()
        .args(["record", "--tcp", &addr])
        .arg(&file)
        .output()
        .expect("runs");
    exited(&again, 1);
}

#[cfg(unix)]
#[test]
fn ctrl_c_ends_a_recording_cleanly_with_everything_received_and_stops_the_hub() {
    let bytes = stride_sim::Scenario::walk(3.0, 4).run_in_process();
    let (expected, _, _) = decode_all(&bytes);
    let (addr, hub) = fake_hub(bytes, true);
    let file = tmp("interrupted.rec");
    let child = stride()
        .args(["record", "--tcp", &addr])
        .arg(&file)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("starts");
    // The file is readable while it grows: wait until every frame is in it.
    let deadline = Instant::now() + Duration::from_secs(30);
    while frames_in(&file) < expected.frames.len() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(
        frames_in(&file),
        expected.frames.len(),
        "read while recording"
    );
    // SAFETY: sends SIGINT to the child we started.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
    let out = child.wait_with_output().expect("ends");
    succeeded(&out);
    let cmds = hub.join().expect("hub");
    assert_eq!(cmds.last(), Some(&HostMessage::Stop), "{cmds:?}");
    let rec = Recording::open(&file).expect("reads");
    assert!(rec.ended_cleanly);
    assert_eq!(rec.decoded.frames.len(), expected.frames.len());
    assert!(
        rec.notes.iter().any(|(_, n)| n.contains("interrupted")),
        "{:?}",
        rec.notes
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("interrupted"));
}

#[test]
fn live_refuses_a_peer_of_another_protocol_with_exit_3() {
    // The simulator's sensor link is framed like the protocol but has another schema key.
    let mut bytes = Vec::new();
    let mut wire = [0u8; stride_core::protocol::MAX_WIRE];
    for (i, set) in stride_sim::Scenario::walk(3.0, 1)
        .sample_sets()
        .take(50)
        .enumerate()
    {
        let m = stride_core::protocol::link::LinkMessage::Samples(set);
        let n = stride_core::protocol::encode(&m, i as u32, &mut wire).expect("fits");
        bytes.extend_from_slice(&wire[..n]);
    }
    let (addr, hub) = fake_hub(bytes, false);
    let out = stride()
        .args(["live", "--tcp", &addr])
        .output()
        .expect("runs");
    hub.join().expect("hub");
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("another protocol version"), "{err}");
}

#[test]
fn live_against_the_simulated_hub_sees_calibrated_frames_without_loss() {
    let mut sim = stride()
        .args([
            "simulate",
            "--serve",
            "127.0.0.1:0",
            "--seconds",
            "4",
            "--fast",
        ])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("starts");
    let mut first = String::new();
    let mut so = sim.stdout.take().expect("stdout");
    let mut b = [0u8; 1];
    while !first.ends_with('\n') && so.read(&mut b).expect("reads") == 1 {
        first.push(b[0] as char);
    }
    let addr = first
        .trim()
        .strip_prefix("serving on ")
        .expect("address")
        .to_string();
    let out = stride()
        .args(["live", "--tcp", &addr, "--json"])
        .output()
        .expect("runs");
    succeeded(&out);
    let _ = sim.wait();
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value =
        serde_json::from_str(text.lines().last().expect("summary")).expect("json");
    // 4 s at 240 Hz, all of it streamed (the client sends Start at once).
    assert_eq!(v["frames"], 960, "{v}");
    assert_eq!(v["lost"], 0);
    assert_eq!(v["corrupt"], 0);
    assert_eq!(v["hub"]["calibrated"], true, "{v}");
}
