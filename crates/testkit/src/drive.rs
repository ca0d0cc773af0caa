//! How the scripted reference run ([`crate::reference`]) meets the world: the ideal
//! [`Plant`] on the emulated XT bus ([`PlantDriver`], optionally logging every bus access of
//! every firmware entry as a bus-trace segment), or a recorded bus trace
//! ([`TraceDriver`]: no plant, no devices — each read is served from the trace through
//! [`hal_isreg::trace::ReplayBus`] and each write is checked against it).
//!
//! A trace is the concatenation of segments in the documented byte layout of
//! `docs/bus-trace.md` (`hal_isreg::trace::SegmentHeader::encode` + `encode_access`), one per
//! firmware entry: a start-up, then the experiment cycles, then the next start-up …
//! Nothing here allocates: buffers come from the caller, so the `no_std` build
//! (`tools/nostd-replay`) uses the very same code.

use firmware::{Firmware, StateRecord};
use hal_isreg::trace::{
    BusAccess, Divergence, RecordingBus, ReplayBus, SegmentHeader, SegmentKind, TraceError,
    decode_segment,
};

use crate::plant::{Plant, SAMPLE_NS, period_ns};

/// Why a driven firmware entry failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveError {
    /// `Firmware::startup` refused.
    Startup,
    /// The recording buffer ran out in segment `segment` (the caller's buffer is too small).
    Overflow {
        /// Segment number (0-based, in trace order).
        segment: u32,
    },
    /// The trace has a malformed segment at byte `offset`.
    Trace {
        /// Byte offset of the segment in the trace.
        offset: usize,
        /// What is wrong.
        error: TraceError,
    },
    /// The trace ended before the script did.
    TraceEnded {
        /// Segments consumed.
        segments: u32,
    },
    /// The next segment is of another kind than the firmware entry the script makes.
    WrongKind {
        /// Segment number.
        segment: u32,
        /// The kind recorded.
        found: SegmentKind,
    },
    /// A segment has more accesses than the caller's decode buffer holds.
    TooLong {
        /// Segment number.
        segment: u32,
        /// Its access count.
        count: u32,
    },
    /// The firmware left the trace: a read of another port, a different write, or a
    /// different number of accesses.
    Diverged {
        /// Segment number.
        segment: u32,
        /// Where and how.
        divergence: Divergence,
    },
    /// Bytes are left after the script's last segment.
    TrailingBytes {
        /// Byte offset where they start.
        offset: usize,
    },
}

impl core::fmt::Display for DriveError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Startup => write!(f, "start-up refused"),
            Self::Overflow { segment } => write!(f, "segment {segment}: recording buffer full"),
            Self::Trace { offset, error } => write!(f, "segment at byte {offset}: {error}"),
            Self::TraceEnded { segments } => {
                write!(f, "the trace ended after {segments} segments")
            }
            Self::WrongKind { segment, found } => {
                write!(f, "segment {segment}: recorded a {}", found.name())
            }
            Self::TooLong { segment, count } => {
                write!(
                    f,
                    "segment {segment}: {count} accesses, more than the buffer"
                )
            }
            Self::Diverged {
                segment,
                divergence,
            } => write!(f, "segment {segment}: {divergence}"),
            Self::TrailingBytes { offset } => {
                write!(f, "bytes after the last segment, from byte {offset}")
            }
        }
    }
}

impl core::error::Error for DriveError {}

/// What the script needs of the world around the firmware.
pub trait Driver {
    /// Starts a new firmware instance (a fresh plant, or the next start-up segment).
    ///
    /// # Errors
    /// [`DriveError`].
    fn startup(&mut self, fw: &mut Firmware) -> Result<(), DriveError>;
    /// One firmware cycle (and, with a plant, one period of the plant).
    ///
    /// # Errors
    /// [`DriveError`].
    fn cycle(&mut self, fw: &mut Firmware) -> Result<StateRecord, DriveError>;
    /// The plant, for the script's changes of the world (a table, an external load); `None`
    /// on a trace, where those changes are already in the recorded reads.
    fn plant(&mut self) -> Option<&mut Plant>;
    /// Called when the script has ended.
    ///
    /// # Errors
    /// [`DriveError::TrailingBytes`] for a trace with segments left.
    fn finish(&mut self) -> Result<(), DriveError> {
        Ok(())
    }
}

/// Where a [`PlantDriver`] sends the segments it records.
pub type SegmentSink<'a> = &'a mut dyn FnMut(&SegmentHeader, &[BusAccess]);

/// The ideal plant on the emulated bus; with [`PlantDriver::recording`], every firmware
/// entry's bus traffic goes to a sink as one segment.
pub struct PlantDriver<'a> {
    plant: Plant,
    log: Option<(&'a mut [BusAccess], SegmentSink<'a>)>,
    segments: u32,
    cycles: u32,
}

impl core::fmt::Debug for PlantDriver<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PlantDriver")
            .field("recording", &self.log.is_some())
            .field("segments", &self.segments)
            .finish_non_exhaustive()
    }
}

impl Default for PlantDriver<'_> {
    fn default() -> Self {
        Self::new()
    }
}

impl<'a> PlantDriver<'a> {
    /// The plant, recording nothing.
    #[must_use]
    pub fn new() -> Self {
        Self {
            plant: Plant::new(),
            log: None,
            segments: 0,
            cycles: 0,
        }
    }

    /// The plant, logging each firmware entry into `log` and passing it to `sink`.
    #[must_use]
    pub fn recording(log: &'a mut [BusAccess], sink: SegmentSink<'a>) -> Self {
        Self {
            log: Some((log, sink)),
            ..Self::new()
        }
    }

    /// Runs `entry` on the bus, logged if recording, as a segment of `kind`.
    fn entry<T>(
        &mut self,
        kind: SegmentKind,
        entry: impl FnOnce(&mut dyn hal_isreg::IoBus) -> T,
    ) -> Result<T, DriveError> {
        let segment = self.segments;
        self.segments += 1;
        let Some((log, sink)) = self.log.as_mut() else {
            return Ok(entry(&mut self.plant.bus));
        };
        let mut rb = RecordingBus::new(&mut self.plant.bus, log);
        let t_ns = rb.start_ns();
        let out = entry(&mut rb);
        let n = rb.finish().map_err(|_| DriveError::Overflow { segment })?;
        let index = if kind == SegmentKind::Startup {
            0
        } else {
            self.cycles
        };
        let header = SegmentHeader {
            kind,
            overflowed: false,
            index,
            t_ns,
            count: n as u32,
        };
        sink(&header, &log[..n]);
        Ok(out)
    }
}

impl Driver for PlantDriver<'_> {
    fn startup(&mut self, fw: &mut Firmware) -> Result<(), DriveError> {
        self.plant = Plant::new();
        self.cycles = 0;
        self.entry(SegmentKind::Startup, |bus| fw.startup(bus))?
            .map_err(|_| DriveError::Startup)?;
        self.plant.advance(SAMPLE_NS);
        Ok(())
    }

    fn cycle(&mut self, fw: &mut Firmware) -> Result<StateRecord, DriveError> {
        self.plant.write_force();
        let rec = self.entry(SegmentKind::Cycle, |bus| *fw.cycle(bus))?;
        self.cycles += 1;
        self.plant.advance(period_ns(fw));
        Ok(rec)
    }

    fn plant(&mut self) -> Option<&mut Plant> {
        Some(&mut self.plant)
    }
}

/// A recorded trace in place of the plant: each firmware entry is served the next segment.
#[derive(Debug)]
pub struct TraceDriver<'a> {
    trace: &'a [u8],
    offset: usize,
    segment: u32,
    buf: &'a mut [BusAccess],
}

impl<'a> TraceDriver<'a> {
    /// Serves `trace` (concatenated segments), decoding each segment into `buf` (which must
    /// hold the longest segment's accesses).
    #[must_use]
    pub const fn new(trace: &'a [u8], buf: &'a mut [BusAccess]) -> Self {
        Self {
            trace,
            offset: 0,
            segment: 0,
            buf,
        }
    }

    /// Decodes the next segment into the buffer, checks its kind, returns its access count.
    fn next(&mut self, kind: SegmentKind) -> Result<usize, DriveError> {
        let segment = self.segment;
        let rest = &self.trace[self.offset..];
        if rest.is_empty() {
            return Err(DriveError::TraceEnded { segments: segment });
        }
        let (header, accesses) = decode_segment(rest).map_err(|error| DriveError::Trace {
            offset: self.offset,
            error,
        })?;
        if header.kind != kind {
            return Err(DriveError::WrongKind {
                segment,
                found: header.kind,
            });
        }
        let n = header.count as usize;
        let slots = self.buf.get_mut(..n).ok_or(DriveError::TooLong {
            segment,
            count: header.count,
        })?;
        for (slot, a) in slots.iter_mut().zip(accesses) {
            *slot = a;
        }
        self.offset += hal_isreg::trace::HEADER_BYTES + n * hal_isreg::trace::ACCESS_BYTES;
        self.segment += 1;
        Ok(n)
    }

    /// Runs `entry` against the next segment, which must be of `kind`, and checks that the
    /// firmware made exactly the recorded accesses.
    fn entry<T>(
        &mut self,
        kind: SegmentKind,
        entry: impl FnOnce(&mut dyn hal_isreg::IoBus) -> T,
    ) -> Result<T, DriveError> {
        let segment = self.segment;
        let n = self.next(kind)?;
        let mut bus = ReplayBus::new(&self.buf[..n]);
        let out = entry(&mut bus);
        bus.finish().map_err(|divergence| DriveError::Diverged {
            segment,
            divergence,
        })?;
        Ok(out)
    }
}

impl Driver for TraceDriver<'_> {
    fn startup(&mut self, fw: &mut Firmware) -> Result<(), DriveError> {
        self.entry(SegmentKind::Startup, |bus| fw.startup(bus))?
            .map_err(|_| DriveError::Startup)
    }

    fn cycle(&mut self, fw: &mut Firmware) -> Result<StateRecord, DriveError> {
        self.entry(SegmentKind::Cycle, |bus| *fw.cycle(bus))
    }

    fn plant(&mut self) -> Option<&mut Plant> {
        None
    }

    fn finish(&mut self) -> Result<(), DriveError> {
        if self.offset == self.trace.len() {
            Ok(())
        } else {
            Err(DriveError::TrailingBytes {
                offset: self.offset,
            })
        }
    }
}
