//! Record and replay at the bus: every port access the firmware makes, logged
//! ([`RecordingBus`]) and served back ([`ReplayBus`]; open loop to a changed firmware:
//! [`OpenLoopBus`]), and the compact binary encoding of a
//! trace segment ([`SegmentHeader`], [`encode_access`], [`decode_segment`]). no_std, no
//! allocation: the recording goes into a caller-provided fixed-capacity buffer, and running
//! out of it is a flag ([`TraceOverflow`]), never a silent loss.
//!
//! The firmware sees the world only through [`IoBus`], so the reads of a trace are a complete
//! input log of the controller and its writes are everything it did. The byte layout is
//! documented in `docs/bus-trace.md` (so a small driver shim on a real ISA-bus PC could write
//! the same format); in brief, little-endian:
//!
//! | bytes | field |
//! |---|---|
//! | 0 | segment kind ([`SegmentKind`]: 0 start-up, 1 set-up cycle, 2 experiment cycle) |
//! | 1 | flags (bit 0: [`FLAG_OVERFLOW`], the buffer ran out; such a segment cannot be replayed) |
//! | 2–3 | version ([`TRACE_VERSION`]) |
//! | 4–7 | `u32` index of the cycle within its kind (0 for the start-up) |
//! | 8–15 | `u64` bus time at the start of the segment, ns |
//! | 16–19 | `u32` number of accesses `n` |
//! | 20 + 8 k … | access `k`: `u16` port, `u8` direction (0 read, 1 write), `u8` value, `u32` time since the segment start, ns |

use core::fmt;

use crate::bus::IoBus;

/// Version of the trace encoding (bytes 2–3 of every segment header).
pub const TRACE_VERSION: u16 = 1;
/// Bytes of a segment header.
pub const HEADER_BYTES: usize = 20;
/// Bytes of one encoded access.
pub const ACCESS_BYTES: usize = 8;
/// Header flag: the recording buffer ran out in this segment (accesses were not logged).
pub const FLAG_OVERFLOW: u8 = 1;

/// The time of the bus, for the access times of a recording (the emulated XT bus's clock; on
/// a real PC a free-running counter).
pub trait BusClock {
    /// The bus time now, ns.
    fn bus_time_ns(&self) -> u64;
}

#[cfg(feature = "emulator")]
impl BusClock for crate::XtBus {
    fn bus_time_ns(&self) -> u64 {
        self.now_ns()
    }
}

/// Direction of an access.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    /// An `inb`: the value came from the bus.
    Read = 0,
    /// An `outb`: the value went to the bus.
    Write = 1,
}

impl fmt::Display for Dir {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Read => "read",
            Self::Write => "write",
        })
    }
}

/// One port access of the firmware.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BusAccess {
    /// The port address.
    pub port: u16,
    /// Read or write.
    pub dir: Dir,
    /// The byte read or written.
    pub value: u8,
    /// Bus time of the access since the start of its segment, ns (saturates at `u32::MAX`).
    pub dt_ns: u32,
}

impl Default for BusAccess {
    fn default() -> Self {
        Self {
            port: 0,
            dir: Dir::Read,
            value: 0,
            dt_ns: 0,
        }
    }
}

impl fmt::Display for BusAccess {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} port {:#06x} = {:#04x}",
            self.dir, self.port, self.value
        )
    }
}

/// What part of a run a segment holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentKind {
    /// The firmware's start-up (`Firmware::startup`).
    Startup = 0,
    /// A cycle of the set-up move before the experiment.
    SetupCycle = 1,
    /// A cycle of the experiment.
    Cycle = 2,
}

impl SegmentKind {
    /// The kind of a header's byte 0.
    #[must_use]
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Self::Startup),
            1 => Some(Self::SetupCycle),
            2 => Some(Self::Cycle),
            _ => None,
        }
    }

    /// Its name in reports (`startup`, `setup`, `cycle`; also the CSV trace's).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Startup => "startup",
            Self::SetupCycle => "setup",
            Self::Cycle => "cycle",
        }
    }
}

/// The header of one trace segment (one firmware entry: the start-up or one cycle).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SegmentHeader {
    /// What the segment holds.
    pub kind: SegmentKind,
    /// Whether the recording buffer ran out (the segment is incomplete).
    pub overflowed: bool,
    /// Index of the cycle within its kind (0 for the start-up).
    pub index: u32,
    /// Bus time at the start of the segment, ns.
    pub t_ns: u64,
    /// Number of accesses that follow.
    pub count: u32,
}

impl SegmentHeader {
    /// The 20 header bytes (layout in the module docs).
    #[must_use]
    pub fn encode(&self) -> [u8; HEADER_BYTES] {
        let mut b = [0u8; HEADER_BYTES];
        b[0] = self.kind as u8;
        b[1] = if self.overflowed { FLAG_OVERFLOW } else { 0 };
        b[2..4].copy_from_slice(&TRACE_VERSION.to_le_bytes());
        b[4..8].copy_from_slice(&self.index.to_le_bytes());
        b[8..16].copy_from_slice(&self.t_ns.to_le_bytes());
        b[16..20].copy_from_slice(&self.count.to_le_bytes());
        b
    }
}

/// The 8 bytes of one access (layout in the module docs).
#[must_use]
pub fn encode_access(a: &BusAccess) -> [u8; ACCESS_BYTES] {
    let mut b = [0u8; ACCESS_BYTES];
    b[0..2].copy_from_slice(&a.port.to_le_bytes());
    b[2] = a.dir as u8;
    b[3] = a.value;
    b[4..8].copy_from_slice(&a.dt_ns.to_le_bytes());
    b
}

/// A malformed trace segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TraceError {
    /// Fewer bytes than the header or the accesses it announces.
    Truncated {
        /// Bytes needed.
        needed: usize,
        /// Bytes present.
        got: usize,
    },
    /// An unknown segment kind (byte 0).
    Kind(u8),
    /// An encoding version this build cannot read (bytes 2–3).
    Version(u16),
    /// An access's direction byte is neither 0 nor 1 (`index` of the access).
    Direction {
        /// The access.
        index: usize,
        /// The byte.
        value: u8,
    },
}

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Truncated { needed, got } => {
                write!(f, "trace segment truncated: {got} bytes, needs {needed}")
            }
            Self::Kind(k) => write!(f, "unknown trace segment kind {k} (0, 1 or 2)"),
            Self::Version(v) => {
                write!(f, "trace version {v}, this build reads {TRACE_VERSION}")
            }
            Self::Direction { index, value } => write!(
                f,
                "access {index}: direction byte {value} (0 read, 1 write)"
            ),
        }
    }
}

impl core::error::Error for TraceError {}

/// Decodes one segment: its header and an iterator over its accesses (every access checked).
///
/// # Errors
/// [`TraceError`] for a short buffer, an unknown kind or version, a bad direction byte.
pub fn decode_segment(bytes: &[u8]) -> Result<(SegmentHeader, Accesses<'_>), TraceError> {
    let short = |needed| TraceError::Truncated {
        needed,
        got: bytes.len(),
    };
    let h = bytes.get(..HEADER_BYTES).ok_or(short(HEADER_BYTES))?;
    let kind = SegmentKind::from_code(h[0]).ok_or(TraceError::Kind(h[0]))?;
    let version = u16::from_le_bytes([h[2], h[3]]);
    if version != TRACE_VERSION {
        return Err(TraceError::Version(version));
    }
    let u32_at = |i: usize| u32::from_le_bytes([h[i], h[i + 1], h[i + 2], h[i + 3]]);
    let mut t = [0u8; 8];
    t.copy_from_slice(&h[8..16]);
    let header = SegmentHeader {
        kind,
        overflowed: h[1] & FLAG_OVERFLOW != 0,
        index: u32_at(4),
        t_ns: u64::from_le_bytes(t),
        count: u32_at(16),
    };
    let needed = HEADER_BYTES + header.count as usize * ACCESS_BYTES;
    let body = bytes.get(HEADER_BYTES..needed).ok_or(short(needed))?;
    for (index, a) in body.chunks_exact(ACCESS_BYTES).enumerate() {
        if a[2] > 1 {
            return Err(TraceError::Direction { index, value: a[2] });
        }
    }
    Ok((header, Accesses { body }))
}

/// The accesses of a decoded segment (checked by [`decode_segment`]).
#[derive(Debug, Clone)]
pub struct Accesses<'a> {
    body: &'a [u8],
}

impl Iterator for Accesses<'_> {
    type Item = BusAccess;
    fn next(&mut self) -> Option<BusAccess> {
        let (a, rest) = self.body.split_at_checked(ACCESS_BYTES)?;
        self.body = rest;
        Some(BusAccess {
            port: u16::from_le_bytes([a[0], a[1]]),
            dir: if a[2] == 0 { Dir::Read } else { Dir::Write },
            value: a[3],
            dt_ns: u32::from_le_bytes([a[4], a[5], a[6], a[7]]),
        })
    }
}

/// The recording buffer ran out: `lost` accesses of the segment were not logged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraceOverflow {
    /// Capacity of the buffer, accesses.
    pub capacity: usize,
    /// Accesses that did not fit.
    pub lost: u64,
}

impl fmt::Display for TraceOverflow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "bus trace buffer of {} accesses ran out: {} accesses not recorded",
            self.capacity, self.lost
        )
    }
}

impl core::error::Error for TraceOverflow {}

/// An [`IoBus`] adapter that passes every access to `inner` and logs it (port, direction,
/// value, bus time) into a caller-provided buffer. Allocates nothing; when the buffer is full
/// further accesses still reach the bus but are counted as lost ([`RecordingBus::finish`]).
#[derive(Debug)]
pub struct RecordingBus<'a, B: ?Sized> {
    inner: &'a mut B,
    log: &'a mut [BusAccess],
    len: usize,
    lost: u64,
    t0_ns: u64,
}

impl<'a, B: IoBus + BusClock + ?Sized> RecordingBus<'a, B> {
    /// Starts a segment on `inner` at its current bus time, logging into `log`.
    pub fn new(inner: &'a mut B, log: &'a mut [BusAccess]) -> Self {
        let t0_ns = inner.bus_time_ns();
        Self {
            inner,
            log,
            len: 0,
            lost: 0,
            t0_ns,
        }
    }

    /// Bus time at the start of the segment, ns.
    #[must_use]
    pub const fn start_ns(&self) -> u64 {
        self.t0_ns
    }

    fn push(&mut self, port: u16, dir: Dir, value: u8, t_ns: u64) {
        let dt_ns = u32::try_from(t_ns.saturating_sub(self.t0_ns)).unwrap_or(u32::MAX);
        if let Some(slot) = self.log.get_mut(self.len) {
            *slot = BusAccess {
                port,
                dir,
                value,
                dt_ns,
            };
            self.len += 1;
        } else {
            self.lost += 1;
        }
    }

    /// Ends the segment: the number of accesses logged (the first `n` of the buffer).
    ///
    /// # Errors
    /// [`TraceOverflow`] if the buffer ran out (the logged part is still in the buffer).
    pub const fn finish(self) -> Result<usize, TraceOverflow> {
        if self.lost > 0 {
            Err(TraceOverflow {
                capacity: self.log.len(),
                lost: self.lost,
            })
        } else {
            Ok(self.len)
        }
    }
}

impl<B: IoBus + BusClock + ?Sized> IoBus for RecordingBus<'_, B> {
    fn read_u8(&mut self, port: u16) -> u8 {
        let t = self.inner.bus_time_ns();
        let v = self.inner.read_u8(port);
        self.push(port, Dir::Read, v, t);
        v
    }
    fn write_u8(&mut self, port: u16, value: u8) {
        let t = self.inner.bus_time_ns();
        self.inner.write_u8(port, value);
        self.push(port, Dir::Write, value, t);
    }
}

/// Where a replay first left its recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Divergence {
    /// Index of the access in its segment.
    pub index: usize,
    /// The recorded access (`None`: the firmware made more accesses than recorded).
    pub expected: Option<BusAccess>,
    /// What the firmware did: direction, port and (for a write) the value; `None`: it made
    /// fewer accesses than recorded.
    pub actual: Option<(Dir, u16, u8)>,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "access {}: expected ", self.index)?;
        match self.expected {
            Some(e) => write!(f, "{e}")?,
            None => f.write_str("no further access")?,
        }
        f.write_str(", actual ")?;
        match self.actual {
            Some((Dir::Write, p, v)) => write!(f, "write port {p:#06x} = {v:#04x}"),
            Some((Dir::Read, p, _)) => write!(f, "read port {p:#06x}"),
            None => f.write_str("no further access (the firmware stopped early)"),
        }
    }
}

/// An [`IoBus`] that serves a recorded segment: each read returns the recorded value if the
/// firmware reads the recorded port; each write must match the recorded port and value. The
/// first mismatch is latched ([`ReplayBus::finish`]); after it reads return `0xFF` (open bus)
/// and nothing more is checked. No plant, no devices, no allocation.
#[derive(Debug, Clone)]
pub struct ReplayBus<'a> {
    accesses: &'a [BusAccess],
    pos: usize,
    divergence: Option<Divergence>,
}

impl<'a> ReplayBus<'a> {
    /// Serves `accesses` (one segment) from the first.
    #[must_use]
    pub const fn new(accesses: &'a [BusAccess]) -> Self {
        Self {
            accesses,
            pos: 0,
            divergence: None,
        }
    }

    /// Accesses served so far.
    #[must_use]
    pub const fn position(&self) -> usize {
        self.pos
    }

    fn check(&mut self, dir: Dir, port: u16, value: u8) -> Option<u8> {
        if self.divergence.is_some() {
            return None;
        }
        let expected = self.accesses.get(self.pos).copied();
        let ok = expected
            .filter(|e| e.dir == dir && e.port == port && (dir == Dir::Read || e.value == value));
        if let Some(e) = ok {
            self.pos += 1;
            return Some(e.value);
        }
        self.divergence = Some(Divergence {
            index: self.pos,
            expected,
            actual: Some((dir, port, value)),
        });
        None
    }

    /// Ends the segment.
    ///
    /// # Errors
    /// The first [`Divergence`], or one with `actual: None` if recorded accesses were left.
    pub fn finish(&self) -> Result<(), Divergence> {
        if let Some(d) = self.divergence {
            return Err(d);
        }
        match self.accesses.get(self.pos) {
            Some(&e) => Err(Divergence {
                index: self.pos,
                expected: Some(e),
                actual: None,
            }),
            None => Ok(()),
        }
    }
}

impl IoBus for ReplayBus<'_> {
    fn read_u8(&mut self, port: u16) -> u8 {
        self.check(Dir::Read, port, 0).unwrap_or(0xFF)
    }
    fn write_u8(&mut self, port: u16, value: u8) {
        let _ = self.check(Dir::Write, port, value);
    }
}

/// An [`IoBus`] for a what-if replay (open loop: the plant does not react): serves the
/// recorded reads in order to a changed firmware and logs its writes into a caller-provided
/// buffer instead of checking them. A read of another port than the next recorded read means
/// the changed firmware no longer reads what the recording has: it is latched
/// ([`OpenLoopBus::misaligned`]) and reads return `0xFF` from there on.
#[derive(Debug)]
pub struct OpenLoopBus<'a> {
    accesses: &'a [BusAccess],
    pos: usize,
    writes: &'a mut [BusAccess],
    n_writes: usize,
    lost_writes: u64,
    misaligned: Option<Divergence>,
}

impl<'a> OpenLoopBus<'a> {
    /// Serves the reads of `accesses` (one segment), logging writes into `writes`.
    pub const fn new(accesses: &'a [BusAccess], writes: &'a mut [BusAccess]) -> Self {
        Self {
            accesses,
            pos: 0,
            writes,
            n_writes: 0,
            lost_writes: 0,
            misaligned: None,
        }
    }

    /// The first read that did not match the recording, if any.
    #[must_use]
    pub const fn misaligned(&self) -> Option<Divergence> {
        self.misaligned
    }

    /// The writes logged so far.
    ///
    /// # Errors
    /// [`TraceOverflow`] if the write buffer ran out.
    pub fn writes(&self) -> Result<&[BusAccess], TraceOverflow> {
        if self.lost_writes > 0 {
            return Err(TraceOverflow {
                capacity: self.writes.len(),
                lost: self.lost_writes,
            });
        }
        Ok(&self.writes[..self.n_writes])
    }
}

impl IoBus for OpenLoopBus<'_> {
    fn read_u8(&mut self, port: u16) -> u8 {
        if self.misaligned.is_some() {
            return 0xFF;
        }
        while self
            .accesses
            .get(self.pos)
            .is_some_and(|a| a.dir == Dir::Write)
        {
            self.pos += 1;
        }
        match self.accesses.get(self.pos) {
            Some(a) if a.port == port => {
                self.pos += 1;
                a.value
            }
            expected => {
                self.misaligned = Some(Divergence {
                    index: self.pos,
                    expected: expected.copied(),
                    actual: Some((Dir::Read, port, 0)),
                });
                0xFF
            }
        }
    }
    fn write_u8(&mut self, port: u16, value: u8) {
        let dt_ns = self.accesses.get(self.pos).map_or(0, |a| a.dt_ns);
        if let Some(slot) = self.writes.get_mut(self.n_writes) {
            *slot = BusAccess {
                port,
                dir: Dir::Write,
                value,
                dt_ns,
            };
            self.n_writes += 1;
        } else {
            self.lost_writes += 1;
        }
    }
}

#[cfg(all(test, feature = "emulator"))]
mod tests {
    use super::*;
    use crate::XtBus;

    #[test]
    fn a_recording_replays_and_a_changed_write_is_found() {
        let mut bus = XtBus::with_defaults();
        let mut log = [BusAccess::default(); 16];
        let mut rec = RecordingBus::new(&mut bus, &mut log);
        rec.write_u8(0x43, 0x34); // PIT control word
        let v = rec.read_u8(0x40);
        let t0 = rec.start_ns();
        let n = rec.finish().unwrap();
        assert_eq!(n, 2);
        assert_eq!(log[0].dir, Dir::Write);
        assert_eq!(log[1].dt_ns, 1_000, "one I/O cycle after the first access");
        let mut rp = ReplayBus::new(&log[..n]);
        rp.write_u8(0x43, 0x34);
        assert_eq!(rp.read_u8(0x40), v);
        assert_eq!(rp.finish(), Ok(()));
        let mut rp = ReplayBus::new(&log[..n]);
        rp.write_u8(0x43, 0x35);
        let d = rp.finish().unwrap_err();
        assert_eq!((d.index, d.actual), (0, Some((Dir::Write, 0x43, 0x35))));
        let mut rp = ReplayBus::new(&log[..n]);
        rp.write_u8(0x43, 0x34);
        assert_eq!(rp.finish().unwrap_err().actual, None, "one access left");
        // encode → decode
        let h = SegmentHeader {
            kind: SegmentKind::Cycle,
            overflowed: false,
            index: 7,
            t_ns: t0,
            count: n as u32,
        };
        let mut bytes = h.encode().to_vec();
        for a in &log[..n] {
            bytes.extend_from_slice(&encode_access(a));
        }
        let (h2, it) = decode_segment(&bytes).unwrap();
        assert_eq!(h2, h);
        assert!(it.eq(log[..n].iter().copied()));
        assert!(matches!(
            decode_segment(&bytes[..bytes.len() - 1]),
            Err(TraceError::Truncated { .. })
        ));
        bytes[HEADER_BYTES + 2] = 7;
        assert_eq!(
            decode_segment(&bytes).unwrap_err(),
            TraceError::Direction { index: 0, value: 7 }
        );
    }

    #[test]
    fn open_loop_serves_reads_logs_writes_and_finds_a_changed_read_pattern() {
        let rec = [
            BusAccess {
                port: 0x43,
                dir: Dir::Write,
                value: 1,
                dt_ns: 0,
            },
            BusAccess {
                port: 0x40,
                dir: Dir::Read,
                value: 9,
                dt_ns: 1_000,
            },
        ];
        let mut w = [BusAccess::default(); 1];
        let mut ol = OpenLoopBus::new(&rec, &mut w);
        ol.write_u8(0x43, 7); // a changed write: logged, not checked
        assert_eq!(ol.read_u8(0x40), 9);
        assert_eq!(ol.misaligned(), None);
        assert_eq!(ol.read_u8(0x40), 0xFF, "no more recorded reads");
        assert_eq!(ol.misaligned().unwrap().expected, None);
        assert_eq!(ol.writes().unwrap()[0].value, 7);
        ol.write_u8(0x43, 8);
        assert_eq!(ol.writes().unwrap_err().lost, 1);
    }

    #[test]
    fn a_full_buffer_is_an_overflow_not_a_silent_loss() {
        let mut bus = XtBus::with_defaults();
        let mut log = [BusAccess::default(); 1];
        let mut rec = RecordingBus::new(&mut bus, &mut log);
        let _ = rec.read_u8(0x40);
        let _ = rec.read_u8(0x40);
        let _ = rec.read_u8(0x40);
        assert_eq!(
            rec.finish(),
            Err(TraceOverflow {
                capacity: 1,
                lost: 2
            })
        );
    }
}
