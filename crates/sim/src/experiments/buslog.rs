//! The firmware's bus traffic in a firmware experiment, recorded segment by segment (the
//! start-up, each set-up cycle, each experiment cycle) through [`hal_isreg::trace::RecordingBus`]
//! and encoded in the trace layout of `docs/bus-trace.md` (the `/irb6/v<i>/bus` channel of
//! `run.mcap`, `crate::outputs::record`; replayed by `crate::replay`).
//!
//! The per-segment buffer is allocated once ([`SEGMENT_CAPACITY`] accesses); the encoded bytes
//! wait in [`BusLog::pending`] until the run loop hands them to its observer after the cycle
//! (the vector keeps its capacity, so the steady state allocates nothing). A segment that does
//! not fit is an error of the run ([`BusLog::take_error`]), never a silently short trace.

use hal_isreg::XtBus;
use hal_isreg::trace::{BusAccess, RecordingBus, SegmentHeader, SegmentKind, encode_access};

use crate::error::SimError;

/// Capacity of the per-segment buffer, accesses (the start-up with its busy waits is the
/// longest segment, ≈ 3 000; an experiment cycle ≈ 300–900).
pub const SEGMENT_CAPACITY: usize = 1 << 16;

/// The bus recording of one variant (module docs).
#[derive(Debug, Clone)]
pub struct BusLog {
    buf: Box<[BusAccess]>,
    pending: Vec<u8>,
    error: Option<String>,
}

impl Default for BusLog {
    fn default() -> Self {
        Self::new()
    }
}

impl BusLog {
    /// An empty log with its buffer of [`SEGMENT_CAPACITY`] accesses.
    #[must_use]
    pub fn new() -> Self {
        Self {
            buf: vec![BusAccess::default(); SEGMENT_CAPACITY].into_boxed_slice(),
            pending: Vec::with_capacity(64 * 1024),
            error: None,
        }
    }

    /// Runs `f` on `bus` through a [`RecordingBus`] and appends the segment (`kind`, `index`)
    /// to [`Self::pending`]. An overflow is kept for [`Self::take_error`] (the segment is
    /// written with its overflow flag and the accesses that fit).
    pub fn segment<R>(
        &mut self,
        kind: SegmentKind,
        index: u32,
        bus: &mut XtBus,
        f: impl FnOnce(&mut RecordingBus<'_, XtBus>) -> R,
    ) -> R {
        let mut rb = RecordingBus::new(bus, &mut self.buf);
        let r = f(&mut rb);
        let t_ns = rb.start_ns();
        let (n, overflowed) = match rb.finish() {
            Ok(n) => (n, false),
            Err(e) => {
                if self.error.is_none() {
                    self.error = Some(format!("{} {index}: {e}", kind.name()));
                }
                (self.buf.len(), true)
            }
        };
        let header = SegmentHeader {
            kind,
            overflowed,
            index,
            t_ns,
            count: n as u32,
        };
        self.pending.extend_from_slice(&header.encode());
        for a in &self.buf[..n] {
            self.pending.extend_from_slice(&encode_access(a));
        }
        r
    }

    /// The encoded segments not yet handed on.
    #[must_use]
    pub fn pending(&self) -> &[u8] {
        &self.pending
    }

    /// Forgets the pending segments (after they were handed on), keeping the capacity.
    pub fn clear(&mut self) {
        self.pending.clear();
    }

    /// The first overflow of the recording, as the run's error.
    ///
    /// # Errors
    /// [`SimError::Diverged`] naming the segment and the lost accesses.
    pub fn take_error(&mut self, t_s: f64) -> Result<(), SimError> {
        match self.error.take() {
            Some(message) => Err(SimError::Diverged {
                t_s,
                message: format!("bus recording: {message}"),
            }),
            None => Ok(()),
        }
    }
}
