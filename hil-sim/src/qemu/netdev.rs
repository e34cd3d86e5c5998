//! The simulator's end of the bus tunnel's Ethernet link: QEMU's `socket` netdev connected to a
//! TCP port, which carries each Ethernet frame as a 4-byte big-endian length and the frame
//! (`net/socket.c`). The tunnel's frames are addressed to [`bus::SIM_MAC`] with EtherType
//! [`bus::ETHERTYPE`]; a 2-byte big-endian length after the EtherType says how many of the
//! payload bytes are the tunnel's (the rest is padding to the minimum frame).

use stride_core::protocol::bus;

/// Ethernet header plus the payload length field.
pub const HEADER: usize = 16;
/// Largest frame without FCS.
pub const MAX_FRAME: usize = 1514;
/// Tunnel bytes one frame carries.
pub const PAYLOAD: usize = MAX_FRAME - HEADER;

/// What arrived on the netdev stream that was not a tunnel frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ignored {
    /// Frames for another address or EtherType (QEMU's own traffic, if any).
    pub foreign: u64,
    /// Tunnel frames whose length field runs past the frame.
    pub malformed: u64,
}

/// Splits the netdev byte stream into frames and hands out the tunnel payloads.
#[derive(Debug, Default)]
pub struct FrameReader {
    buf: Vec<u8>,
    start: usize,
    pub ignored: Ignored,
}

impl FrameReader {
    /// Appends bytes read from the socket.
    pub fn extend(&mut self, bytes: &[u8]) {
        // What was handed out goes; a partial frame moves to the front.
        self.buf.drain(..self.start);
        self.start = 0;
        self.buf.extend_from_slice(bytes);
    }

    /// The next complete tunnel payload, if one has arrived.
    pub fn next_payload(&mut self) -> Option<&[u8]> {
        loop {
            let rest = &self.buf[self.start..];
            let len = u32::from_be_bytes(rest.get(..4)?.try_into().ok()?) as usize;
            let frame_at = self.start + 4;
            if self.buf.len() < frame_at + len {
                return None;
            }
            self.start = frame_at + len;
            let frame = &self.buf[frame_at..frame_at + len];
            if frame.len() < HEADER
                || frame[..6] != bus::SIM_MAC
                || frame[12..14] != bus::ETHERTYPE.to_be_bytes()
            {
                self.ignored.foreign += 1;
                continue;
            }
            let n = usize::from(u16::from_be_bytes([frame[14], frame[15]]));
            if HEADER + n > frame.len() {
                self.ignored.malformed += 1;
                continue;
            }
            return Some(&self.buf[frame_at + HEADER..frame_at + HEADER + n]);
        }
    }
}

/// `payload` as netdev-stream frames to the hub, [`PAYLOAD`] bytes each at most, appended to
/// `out`.
pub fn frames_to_hub(payload: &[u8], out: &mut Vec<u8>) {
    for chunk in payload.chunks(PAYLOAD) {
        out.extend_from_slice(&((HEADER + chunk.len()) as u32).to_be_bytes());
        out.extend_from_slice(&bus::HUB_MAC);
        out.extend_from_slice(&bus::SIM_MAC);
        out.extend_from_slice(&bus::ETHERTYPE.to_be_bytes());
        out.extend_from_slice(&(chunk.len() as u16).to_be_bytes());
        out.extend_from_slice(chunk);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame as the hub sends it: to the simulator, padded to the minimum length.
    fn from_hub(payload: &[u8], dst: [u8; 6], ethertype: u16) -> Vec<u8> {
        let mut f = Vec::new();
        f.extend_from_slice(&dst);
        f.extend_from_slice(&bus::HUB_MAC);
        f.extend_from_slice(&ethertype.to_be_bytes());
        f.extend_from_slice(&(payload.len() as u16).to_be_bytes());
        f.extend_from_slice(payload);
        f.resize(f.len().max(60), 0);
        let mut s = (f.len() as u32).to_be_bytes().to_vec();
        s.extend_from_slice(&f);
        s
    }

    #[test]
    fn payloads_come_out_whole_whatever_the_reads_split() {
        let mut stream = from_hub(b"one", bus::SIM_MAC, bus::ETHERTYPE);
        stream.extend(from_hub(b"not ours", [0xFF; 6], bus::ETHERTYPE));
        stream.extend(from_hub(b"other type", bus::SIM_MAC, 0x0800));
        stream.extend(from_hub(&[7u8; 200], bus::SIM_MAC, bus::ETHERTYPE));
        for split in [1, 3, 4, 5, 64, stream.len()] {
            let mut r = FrameReader::default();
            let mut got: Vec<Vec<u8>> = Vec::new();
            for chunk in stream.chunks(split) {
                r.extend(chunk);
                while let Some(p) = r.next_payload() {
                    got.push(p.to_vec());
                }
            }
            assert_eq!(
                got,
                vec![b"one".to_vec(), vec![7u8; 200]],
                "reads of {split}"
            );
            assert_eq!(r.ignored.foreign, 2);
        }
    }

    #[test]
    fn a_length_past_the_frame_is_counted_not_read() {
        let mut stream = from_hub(b"ok", bus::SIM_MAC, bus::ETHERTYPE);
        // Claim 100 payload bytes in a 60-byte frame.
        stream[4 + 14..4 + 16].copy_from_slice(&100u16.to_be_bytes());
        stream.extend(from_hub(b"next", bus::SIM_MAC, bus::ETHERTYPE));
        let mut r = FrameReader::default();
        r.extend(&stream);
        assert_eq!(r.next_payload(), Some(&b"next"[..]));
        assert_eq!(r.ignored.malformed, 1);
    }

    #[test]
    fn long_answers_are_split_into_frames_the_hub_takes() {
        let payload: Vec<u8> = (0..4000u32).map(|i| i as u8).collect();
        let mut out = Vec::new();
        frames_to_hub(&payload, &mut out);
        let mut at = 0;
        let mut back = Vec::new();
        while at < out.len() {
            let len = u32::from_be_bytes(out[at..at + 4].try_into().unwrap()) as usize;
            let f = &out[at + 4..at + 4 + len];
            assert!(f.len() <= MAX_FRAME);
            assert_eq!(f[..6], bus::HUB_MAC);
            assert_eq!(f[12..14], bus::ETHERTYPE.to_be_bytes());
            let n = usize::from(u16::from_be_bytes([f[14], f[15]]));
            back.extend_from_slice(&f[HEADER..HEADER + n]);
            at += 4 + len;
        }
        assert_eq!(back, payload);
    }
}
