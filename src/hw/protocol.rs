//! The emns UDP protocol, version 1 (`docs/protocol.md` is the normative text; this module
//! is its one implementation in emns, the Python bridge under `tests/` is the other).
//!
//! Every packet: a 32-byte header (magic `EMNS`, version, kind, total length, sequence
//! number, event time and send time in ns), a kind-specific payload, and a CRC-32C
//! (Castagnoli) of everything before it. All integers and floats little-endian.
//!
//! Invariants: encoding writes into a caller's fixed buffer and decoding reads from a
//! borrowed slice into fixed-size structs, so neither allocates (both run on the tick);
//! a decoder never trusts a count or a length before checking it against the bytes it has.

/// `EMNS` — the first four bytes of every packet.
pub const MAGIC: [u8; 4] = *b"EMNS";
/// Protocol version this build speaks.
pub const VERSION: u8 = 1;
/// Header length (bytes).
pub const HEADER_LEN: usize = 32;
/// CRC trailer length (bytes).
pub const CRC_LEN: usize = 4;
/// Most coils a command or status carries.
pub const MAX_COILS: usize = 16;
/// Most rigid bodies a motion-capture frame carries.
pub const MAX_BODIES: usize = 16;
/// Bytes per rigid body in a frame.
pub const BODY_LEN: usize = 60;
/// Largest packet of this version (a frame with `MAX_BODIES` bodies).
pub const MAX_PACKET: usize = HEADER_LEN + 4 + MAX_BODIES * BODY_LEN + CRC_LEN;

/// Packet kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// emns → driver: coil currents for the next period.
    Command = 1,
    /// driver → emns: what the driver applied and measured.
    Status = 2,
    /// motion capture → emns: one frame of rigid-body poses.
    Frame = 3,
    /// emns → driver: the operator released a pendulum (informational; bridges may ignore it,
    /// the rig emulator lets its simulated hand go).
    Release = 4,
}

/// Command flag bits (byte 33 of a command).
pub mod flag {
    /// Outputs enabled: clear → the driver sets zero whatever the currents say. emns sets it
    /// exactly when some set-point of the command is nonzero.
    pub const ENABLE: u8 = 1 << 0;
    /// The session's last commands (always with ENABLE clear and zero currents): no further
    /// command follows, the driver disarms its command timeout and forgets emns.
    pub const END: u8 = 1 << 1;
}

/// Driver status fault bits.
pub mod fault {
    /// Amplifier or hardware fault: the driver has zeroed its outputs.
    pub const DRIVER: u32 = 1 << 0;
    /// A coil is over its temperature limit.
    pub const OVER_TEMPERATURE: u32 = 1 << 1;
    /// A command beyond the driver's own limit was clamped (informational).
    pub const CLAMPED: u32 = 1 << 2;
    /// No valid command for `driver_timeout_ms`: the outputs are zero.
    pub const TIMEOUT: u32 = 1 << 3;
    /// Interlock or emergency stop open.
    pub const INTERLOCK: u32 = 1 << 4;
    /// Bits that stop a run (the rest are reported).
    pub const STOPPING: u32 = DRIVER | OVER_TEMPERATURE | INTERLOCK;

    /// Names of the set bits, for messages.
    pub fn describe(bits: u32) -> String {
        let names = [
            (DRIVER, "driver fault"),
            (OVER_TEMPERATURE, "over-temperature"),
            (CLAMPED, "command clamped"),
            (TIMEOUT, "command timeout"),
            (INTERLOCK, "interlock open"),
        ];
        let v: Vec<&str> = names
            .iter()
            .filter(|(b, _)| bits & b != 0)
            .map(|(_, n)| *n)
            .collect();
        if v.is_empty() {
            "none".into()
        } else {
            v.join(", ")
        }
    }
}

/// Why a datagram was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// Shorter than a header and CRC.
    #[error("truncated: {0} bytes")]
    Truncated(usize),
    /// Not `EMNS`.
    #[error("bad magic")]
    BadMagic,
    /// Another protocol version.
    #[error("protocol version {0} (this emns speaks {VERSION})")]
    BadVersion(u8),
    /// The header's length is not the datagram's.
    #[error("length field {declared} but {actual} bytes received")]
    BadLength {
        /// From the header.
        declared: usize,
        /// Received.
        actual: usize,
    },
    /// The CRC-32C does not match.
    #[error("CRC-32C mismatch")]
    BadCrc,
    /// An unknown kind.
    #[error("unknown packet kind {0}")]
    UnknownKind(u8),
    /// A count beyond this version's maximum or the payload's size.
    #[error("bad payload: {0}")]
    BadPayload(&'static str),
}

/// The common header.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Header {
    /// Kind byte.
    pub kind: u8,
    /// Sequence number (commands, statuses) or frame number (frames).
    pub seq: u64,
    /// Event time (ns, sender's CLOCK_REALTIME): command issued, status measured, frame captured.
    pub stamp_ns: u64,
    /// Send time (ns, sender's CLOCK_REALTIME).
    pub sent_ns: u64,
}

/// A coil command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Header.
    pub header: Header,
    /// Outputs enabled (false: the driver sets zero whatever the currents say).
    pub enable: bool,
    /// The session ends with this command ([`flag::END`]).
    pub end: bool,
    /// The driver's command timeout emns expects (ms): the driver zeroes its outputs when no
    /// valid command arrived for min(this, its own setting).
    pub timeout_ms: u16,
    /// Coils in use.
    pub n_coils: usize,
    /// Currents (A).
    pub currents_a: [f32; MAX_COILS],
}

impl Command {
    /// The flag byte as sent ([`flag`]).
    pub fn flags(&self) -> u8 {
        (if self.enable { flag::ENABLE } else { 0 }) | (if self.end { flag::END } else { 0 })
    }
}

/// A driver status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Status {
    /// Header.
    pub header: Header,
    /// Sequence number of the last command applied (0: none yet).
    pub applied_seq: u64,
    /// Increments with every status the driver sends.
    pub heartbeat: u32,
    /// Fault bits ([`fault`]).
    pub faults: u32,
    /// Outputs enabled.
    pub enabled: bool,
    /// Coils in use.
    pub n_coils: usize,
    /// Measured currents (A).
    pub currents_a: [f32; MAX_COILS],
    /// Coil temperatures (°C), when the driver reports them.
    pub temperatures_c: Option<[f32; MAX_COILS]>,
}

/// One rigid body in a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Body {
    /// Body id (the setup maps ids to agents).
    pub id: u16,
    /// Tracked in this frame.
    pub valid: bool,
    /// Position (m, motion-capture frame).
    pub position_m: [f64; 3],
    /// Orientation, unit quaternion `[w, x, y, z]` (body → motion-capture frame).
    pub quat_wxyz: [f64; 4],
}

/// One motion-capture frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Header (`seq` is the frame number, `stamp_ns` the capture time).
    pub header: Header,
    /// Bodies in use.
    pub n_bodies: usize,
    /// The bodies.
    pub bodies: [Body; MAX_BODIES],
}

impl Frame {
    /// An empty frame.
    pub fn empty() -> Frame {
        Frame {
            header: Header::default(),
            n_bodies: 0,
            bodies: [Body::default(); MAX_BODIES],
        }
    }

    /// The body with this id, if present.
    pub fn body(&self, id: u16) -> Option<&Body> {
        self.bodies[..self.n_bodies].iter().find(|b| b.id == id)
    }
}

/// A release notice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Release {
    /// Header.
    pub header: Header,
    /// Agent index in the setup.
    pub agent: u8,
}

/// A decoded packet. Frames are large (≈ 1 KB) and kept inline on purpose: decoding runs
/// on the tick, where nothing is boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Packet {
    /// A coil command.
    Command(Command),
    /// A driver status.
    Status(Status),
    /// A motion-capture frame.
    Frame(Frame),
    /// A release notice.
    Release(Release),
}

/// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78, init and final xor 0xFFFFFFFF).
pub fn crc32c(bytes: &[u8]) -> u32 {
    crc32c::crc32c(bytes)
}

struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn bytes(&mut self, b: &[u8]) {
        self.buf[self.at..self.at + b.len()].copy_from_slice(b);
        self.at += b.len();
    }
    fn u8(&mut self, v: u8) {
        self.bytes(&[v]);
    }
    fn u16(&mut self, v: u16) {
        self.bytes(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.bytes(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.bytes(&v.to_le_bytes());
    }
}

fn start<'a>(buf: &'a mut [u8], kind: Kind, h: &Header) -> Writer<'a> {
    let mut w = Writer { buf, at: 0 };
    w.bytes(&MAGIC);
    w.u8(VERSION);
    w.u8(kind as u8);
    w.u16(0); // length, patched by `finish`
    w.u64(h.seq);
    w.u64(h.stamp_ns);
    w.u64(h.sent_ns);
    w
}

fn finish(w: Writer<'_>) -> usize {
    let len = w.at + CRC_LEN;
    let buf = w.buf;
    buf[6..8].copy_from_slice(&(len as u16).to_le_bytes());
    let crc = crc32c(&buf[..len - CRC_LEN]);
    buf[len - CRC_LEN..len].copy_from_slice(&crc.to_le_bytes());
    len
}

/// Encode a coil command into `buf` (at least [`MAX_PACKET`] bytes); returns its length.
/// `currents_a` beyond [`MAX_COILS`] are not sent.
pub fn encode_command(
    buf: &mut [u8],
    h: &Header,
    flags: u8,
    timeout_ms: u16,
    currents_a: &[f64],
) -> usize {
    let n = currents_a.len().min(MAX_COILS);
    let mut w = start(buf, Kind::Command, h);
    w.u8(n as u8);
    w.u8(flags & (flag::ENABLE | flag::END));
    w.u16(timeout_ms);
    for &i in &currents_a[..n] {
        w.f32(i as f32);
    }
    finish(w)
}

/// Encode a driver status.
pub fn encode_status(buf: &mut [u8], s: &Status) -> usize {
    let n = s.n_coils.min(MAX_COILS);
    let mut w = start(buf, Kind::Status, &s.header);
    w.u64(s.applied_seq);
    w.u32(s.heartbeat);
    w.u32(s.faults);
    w.u8(n as u8);
    w.u8(u8::from(s.enabled) | (u8::from(s.temperatures_c.is_some()) << 1));
    w.u16(0);
    for &i in &s.currents_a[..n] {
        w.f32(i);
    }
    if let Some(t) = &s.temperatures_c {
        for &v in &t[..n] {
            w.f32(v);
        }
    }
    finish(w)
}

/// Encode a motion-capture frame.
pub fn encode_frame(buf: &mut [u8], f: &Frame) -> usize {
    let n = f.n_bodies.min(MAX_BODIES);
    let mut w = start(buf, Kind::Frame, &f.header);
    w.u8(n as u8);
    w.bytes(&[0, 0, 0]);
    for b in &f.bodies[..n] {
        w.u16(b.id);
        w.u8(u8::from(b.valid));
        w.u8(0);
        for v in b.position_m {
            w.f64(v);
        }
        for v in b.quat_wxyz {
            w.f64(v);
        }
    }
    finish(w)
}

/// Encode a release notice.
pub fn encode_release(buf: &mut [u8], h: &Header, agent: u8) -> usize {
    let mut w = start(buf, Kind::Release, h);
    w.u8(agent);
    w.bytes(&[0, 0, 0]);
    finish(w)
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let s = self
            .b
            .get(self.at..self.at + N)
            .ok_or(DecodeError::BadPayload("shorter than its counts say"))?;
        self.at += N;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }
    fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take::<1>()?[0])
    }
    fn u16(&mut self) -> Result<u16, DecodeError> {
        Ok(u16::from_le_bytes(self.take()?))
    }
    fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    fn u64(&mut self) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    fn f32(&mut self) -> Result<f32, DecodeError> {
        Ok(f32::from_le_bytes(self.take()?))
    }
    fn f64(&mut self) -> Result<f64, DecodeError> {
        Ok(f64::from_le_bytes(self.take()?))
    }
}

/// Decode one datagram: header checks (magic, version, length, CRC) first, then the payload
/// of its kind with every count bounded.
pub fn decode(d: &[u8]) -> Result<Packet, DecodeError> {
    if d.len() < HEADER_LEN + CRC_LEN {
        return Err(DecodeError::Truncated(d.len()));
    }
    if d[0..4] != MAGIC {
        return Err(DecodeError::BadMagic);
    }
    if d[4] != VERSION {
        return Err(DecodeError::BadVersion(d[4]));
    }
    let declared = u16::from_le_bytes([d[6], d[7]]) as usize;
    if declared != d.len() {
        return Err(DecodeError::BadLength {
            declared,
            actual: d.len(),
        });
    }
    let body = &d[..d.len() - CRC_LEN];
    let crc = u32::from_le_bytes([
        d[d.len() - 4],
        d[d.len() - 3],
        d[d.len() - 2],
        d[d.len() - 1],
    ]);
    if crc32c(body) != crc {
        return Err(DecodeError::BadCrc);
    }
    let mut r = Reader { b: body, at: 8 };
    let header = Header {
        kind: d[5],
        seq: r.u64()?,
        stamp_ns: r.u64()?,
        sent_ns: r.u64()?,
    };
    let p = match d[5] {
        1 => {
            let n = r.u8()? as usize;
            let flags = r.u8()?;
            let timeout_ms = r.u16()?;
            if n > MAX_COILS {
                return Err(DecodeError::BadPayload(
                    "more coils than the protocol allows",
                ));
            }
            let mut currents_a = [0f32; MAX_COILS];
            for c in currents_a.iter_mut().take(n) {
                *c = r.f32()?;
            }
            Packet::Command(Command {
                header,
                enable: flags & flag::ENABLE != 0,
                end: flags & flag::END != 0,
                timeout_ms,
                n_coils: n,
                currents_a,
            })
        }
        2 => {
            let applied_seq = r.u64()?;
            let heartbeat = r.u32()?;
            let faults = r.u32()?;
            let n = r.u8()? as usize;
            let flags = r.u8()?;
            let _ = r.u16()?;
            if n > MAX_COILS {
                return Err(DecodeError::BadPayload(
                    "more coils than the protocol allows",
                ));
            }
            let mut currents_a = [0f32; MAX_COILS];
            for c in currents_a.iter_mut().take(n) {
                *c = r.f32()?;
            }
            let temperatures_c = if flags & 2 != 0 {
                let mut t = [0f32; MAX_COILS];
                for v in t.iter_mut().take(n) {
                    *v = r.f32()?;
                }
                Some(t)
            } else {
                None
            };
            Packet::Status(Status {
                header,
                applied_seq,
                heartbeat,
                faults,
                enabled: flags & 1 != 0,
                n_coils: n,
                currents_a,
                temperatures_c,
            })
        }
        3 => {
            let n = r.u8()? as usize;
            let _ = r.take::<3>()?;
            if n > MAX_BODIES {
                return Err(DecodeError::BadPayload(
                    "more bodies than the protocol allows",
                ));
            }
            let mut f = Frame::empty();
            f.header = header;
            f.n_bodies = n;
            for b in f.bodies.iter_mut().take(n) {
                b.id = r.u16()?;
                b.valid = r.u8()? & 1 != 0;
                let _ = r.u8()?;
                for v in b.position_m.iter_mut() {
                    *v = r.f64()?;
                }
                for v in b.quat_wxyz.iter_mut() {
                    *v = r.f64()?;
                }
            }
            Packet::Frame(f)
        }
        4 => {
            let agent = r.u8()?;
            let _ = r.take::<3>()?;
            Packet::Release(Release { header, agent })
        }
        k => return Err(DecodeError::UnknownKind(k)),
    };
    if r.at != body.len() {
        return Err(DecodeError::BadPayload(
            "longer than its counts say (trailing bytes)",
        ));
    }
    Ok(p)
}

/// Nanoseconds since the Unix epoch (CLOCK_REALTIME): the protocol's time base.
pub fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hdr(seq: u64) -> Header {
        Header {
            kind: 0,
            seq,
            stamp_ns: 1_700_000_000_000_000_000,
            sent_ns: 1_700_000_000_000_100_000,
        }
    }

    #[test]
    fn crc32c_check_value() {
        // the standard check value of CRC-32C
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
    }

    #[test]
    fn command_round_trip_and_layout() {
        let mut b = [0u8; MAX_PACKET];
        let n = encode_command(&mut b, &hdr(7), flag::ENABLE, 50, &[1.5, -2.25, 0.0]);
        assert_eq!(n, HEADER_LEN + 4 + 3 * 4 + CRC_LEN);
        assert_eq!(&b[0..4], b"EMNS");
        assert_eq!(b[4], 1);
        assert_eq!(b[5], 1);
        assert_eq!(u16::from_le_bytes([b[6], b[7]]) as usize, n);
        match decode(&b[..n]).expect("decodes") {
            Packet::Command(c) => {
                assert_eq!(c.header.seq, 7);
                assert!(c.enable && !c.end);
                assert_eq!(c.timeout_ms, 50);
                assert_eq!(&c.currents_a[..3], &[1.5, -2.25, 0.0]);
            }
            p => panic!("{p:?}"),
        }
    }

    #[test]
    fn status_and_frame_round_trip() {
        let mut b = [0u8; MAX_PACKET];
        let mut s = Status {
            header: hdr(3),
            applied_seq: 41,
            heartbeat: 9,
            faults: fault::OVER_TEMPERATURE,
            enabled: true,
            n_coils: 8,
            currents_a: [0.25; MAX_COILS],
            temperatures_c: Some([31.5; MAX_COILS]),
        };
        let n = encode_status(&mut b, &s);
        let Packet::Status(d) = decode(&b[..n]).expect("decodes") else {
            panic!()
        };
        // beyond n_coils the decoder leaves zeros
        s.currents_a[8..].fill(0.0);
        if let Some(t) = &mut s.temperatures_c {
            t[8..].fill(0.0);
        }
        s.header.kind = 2;
        assert_eq!(d, s);
        let mut f = Frame::empty();
        f.header = hdr(1000);
        f.n_bodies = 2;
        f.bodies[1] = Body {
            id: 4,
            valid: true,
            position_m: [0.1, -0.2, 0.3],
            quat_wxyz: [0.0, 1.0, 0.0, 0.0],
        };
        let n = encode_frame(&mut b, &f);
        assert_eq!(n, HEADER_LEN + 4 + 2 * BODY_LEN + CRC_LEN);
        let Packet::Frame(d) = decode(&b[..n]).expect("decodes") else {
            panic!()
        };
        assert_eq!(d.body(4), Some(&f.bodies[1]));
        assert_eq!(d.header.seq, 1000);
        let n = encode_release(&mut b, &hdr(5), 1);
        assert_eq!(n, HEADER_LEN + 4 + CRC_LEN);
        let Packet::Release(d) = decode(&b[..n]).expect("decodes") else {
            panic!()
        };
        assert_eq!((d.agent, d.header.seq), (1, 5));
    }

    #[test]
    fn every_corruption_is_rejected_not_misread() {
        let mut b = [0u8; MAX_PACKET];
        let n = encode_command(&mut b, &hdr(7), flag::ENABLE, 50, &[1.0; 8]);
        let good = b[..n].to_vec();
        // every single-bit flip is caught (CRC-32C detects all of them; header checks first)
        for i in 0..n {
            for bit in 0..8 {
                let mut d = good.clone();
                d[i] ^= 1 << bit;
                assert!(decode(&d).is_err(), "byte {i} bit {bit}");
            }
        }
        // every truncation
        for len in 0..n {
            assert!(decode(&good[..len]).is_err(), "length {len}");
        }
        // wrong version with a valid CRC
        let mut d = good.clone();
        d[4] = 2;
        let crc = crc32c(&d[..n - 4]).to_le_bytes();
        d[n - 4..].copy_from_slice(&crc);
        assert_eq!(decode(&d), Err(DecodeError::BadVersion(2)));
        // a count beyond the maximum with a valid CRC
        let mut d = good.clone();
        d[HEADER_LEN] = 200;
        let crc = crc32c(&d[..n - 4]).to_le_bytes();
        d[n - 4..].copy_from_slice(&crc);
        assert!(matches!(decode(&d), Err(DecodeError::BadPayload(_))));
    }
}
