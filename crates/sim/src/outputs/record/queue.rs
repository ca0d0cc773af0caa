//! The protocol between the loop ([`super::Recorder`]) and the writer thread: the queue's
//! messages ([`Msg`]), the batches of cycles that travel in it and come back for reuse, and
//! the one writer-thread loop both profiles share ([`writer_thread`] over a [`RecordWriter`]).

use std::sync::mpsc::{Receiver, SyncSender};
use std::sync::{Arc, Mutex, PoisonError};

use firmware::StateRecord;

use super::events::Level;
use super::stats::RecordStats;
use crate::command::CommandEvent;
use crate::error::SimError;

/// Records per queue entry at most: batching spares the writer a wake-up per cycle (at
/// 8 kHz, a recorded fig4_5 switches threads ≈ 3 600 times with batches of 32, ≈ 1 100 with
/// 128 and ≈ 350 with 512; each switch costs the loop its caches).
pub const BATCH: usize = 512;

/// Controller time a batch spans at most, s ([`batch_cycles`]): at 8 kHz the count decides
/// (512 cycles = 64 ms); at the 4.9 ms firmware cycle a batch is 102 cycles, so a killed run
/// loses at most 0.5 s of cycles the writer had not seen (besides the open chunk's, ≈ 0.3 s
/// there). Shorter spans cost thread switches and buy little: 0.1 s (20 cycles) switched a
/// recorded fig5_4 ≈ 1 570 times instead of ≈ 270.
pub const BATCH_SPAN_S: f64 = 0.5;

/// Cycles per batch for a controller period of `dt_s`: [`BATCH_SPAN_S`] of cycles, at least
/// 1 and at most [`BATCH`] (a period that is not a positive number: [`BATCH`]).
#[must_use]
pub fn batch_cycles(dt_s: f64) -> usize {
    let n = (BATCH_SPAN_S / dt_s).floor();
    if dt_s.is_nan() || dt_s <= 0.0 || n >= BATCH as f64 {
        BATCH
    } else if n >= 1.0 {
        n as usize
    } else {
        1
    }
}

/// Cycles (record, contact force) in order; created with room for a recorder's
/// [`batch_cycles`] and never grown.
pub(super) type Batch = Vec<(StateRecord, f64)>;

/// The batches not in use, shared by the loop (takes one to fill) and the writer (gives each
/// written batch back). Last in, first out: the loop refills the batch the writer has just
/// emptied, still in the cache, so a run touches a few batches (≈ 92 KB each) instead of
/// cycling through the whole pool (a first-in-first-out pool of 34 batches streamed 3 MB
/// through the cache and page-faulted every batch in).
#[derive(Debug, Clone)]
pub(super) struct Pool {
    free: Arc<Mutex<Vec<Batch>>>,
    /// the room of each batch, cycles
    cycles: usize,
}

impl Pool {
    /// A pool of `n` empty batches with room for `cycles` each (reserved, not touched: a
    /// batch's memory is first touched when a cycle is pushed into it).
    pub(super) fn new(n: usize, cycles: usize) -> Self {
        let free = (0..n).map(|_| Batch::with_capacity(cycles)).collect();
        Self {
            free: Arc::new(Mutex::new(free)),
            cycles,
        }
    }

    /// The batch given back last (a new one if none were free, which cannot happen: the pool
    /// starts with one batch more than the queue, the writer and the loop can hold).
    pub(super) fn take(&self) -> Batch {
        let mut free = self.free.lock().unwrap_or_else(PoisonError::into_inner);
        free.pop()
            .unwrap_or_else(|| Batch::with_capacity(self.cycles))
    }

    /// Gives `batch` back, emptied.
    pub(super) fn give(&self, mut batch: Batch) {
        batch.clear();
        let mut free = self.free.lock().unwrap_or_else(PoisonError::into_inner);
        free.push(batch);
    }
}

/// The loop's messages to the writer. A batch of cycles travels as a `Vec` (a pointer, not
/// 23 KB copied through the queue) and comes back to the loop, emptied, for reuse: the loop
/// allocates no batch once the pool is full.
pub(super) enum Msg {
    Begin {
        index: usize,
        label: String,
    },
    /// cycles (record, contact force) in order
    Cycles {
        batch: Batch,
    },
    End {
        error: Option<String>,
    },
    Command(CommandEvent),
    /// encoded bus trace segments (`super::bus`)
    Bus(Vec<u8>),
    /// an event of the simulator (fault injection, rejected command) for the log channel
    Event {
        time_s: f64,
        level: Level,
        message: String,
    },
    Finish {
        queue_full_waits: u64,
    },
    /// close the open chunk, flush the file, then acknowledge
    Sync(SyncSender<bool>),
}

/// What a profile's writer does with each message of the queue (the foxglove profile:
/// [`super::writer::Writer`], the ROS 2 profile: `super::ros2::writer::Ros2Writer`).
pub(super) trait RecordWriter {
    /// Variant `index` (labelled `label`) begins.
    fn begin_variant(&mut self, index: usize, label: &str) -> Result<(), SimError>;
    /// One cycle of the current variant.
    fn record_cycle(&mut self, rec: &StateRecord, contact_n: f64) -> Result<(), SimError>;
    /// The current variant ended (`error`: what stopped it).
    fn end_variant(&mut self, error: Option<&str>) -> Result<(), SimError>;
    /// A handled remote command.
    fn record_command(&mut self, ev: &CommandEvent) -> Result<(), SimError>;
    /// Bus trace segments.
    fn record_bus(&mut self, bytes: &[u8]) -> Result<(), SimError>;
    /// An event of the simulator at firmware time `time_s` (ignored before a variant began).
    fn record_event(&mut self, time_s: f64, level: Level, message: &str) -> Result<(), SimError>;
    /// Closes the open chunk and flushes the file to the OS.
    fn flush(&mut self) -> Result<(), SimError>;
    /// Writes the summary and closes the file.
    fn close(&mut self, queue_full_waits: u64) -> Result<RecordStats, SimError>;
}

/// The writer thread: handles the loop's messages in order until `Finish`; each written batch
/// goes back to the loop through `pool`, emptied.
pub(super) fn writer_thread<W: RecordWriter>(
    rx: &Receiver<Msg>,
    pool: &Pool,
    mut w: W,
) -> Result<RecordStats, SimError> {
    loop {
        match rx.recv() {
            Ok(Msg::Begin { index, label }) => w.begin_variant(index, &label)?,
            Ok(Msg::Cycles { batch }) => {
                for (rec, contact_n) in &batch {
                    w.record_cycle(rec, *contact_n)?;
                }
                pool.give(batch);
            }
            Ok(Msg::End { error }) => w.end_variant(error.as_deref())?,
            Ok(Msg::Command(ev)) => w.record_command(&ev)?,
            Ok(Msg::Bus(bytes)) => w.record_bus(&bytes)?,
            Ok(Msg::Event {
                time_s,
                level,
                message,
            }) => w.record_event(time_s, level, &message)?,
            Ok(Msg::Sync(ack)) => {
                let r = w.flush();
                let _ = ack.send(r.is_ok());
                r?;
            }
            Ok(Msg::Finish { queue_full_waits }) => return closed(w, queue_full_waits),
            // cannot happen (`finish` and `Drop` send `Finish` first); close the file anyway
            Err(_) => return closed(w, 0),
        }
    }
}

/// Closes the file and adds the writer thread's CPU time to its stats.
fn closed<W: RecordWriter>(mut w: W, queue_full_waits: u64) -> Result<RecordStats, SimError> {
    let mut stats = w.close(queue_full_waits)?;
    stats.writer_cpu_ns = super::stats::thread_cpu_ns();
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The loop refills the batch given back last (the one still in the cache), emptied; a
    /// pool with none free makes a new batch instead of waiting.
    /// A batch is [`BATCH`] cycles at 8 kHz, [`BATCH_SPAN_S`] of cycles at the firmware
    /// periods, one cycle at a period longer than the span, and [`BATCH`] for a period that
    /// is not a positive number.
    #[test]
    fn a_batch_spans_at_most_its_count_and_its_time() {
        assert_eq!(batch_cycles(1.0 / 8000.0), BATCH);
        assert_eq!(batch_cycles(0.0049), 102);
        assert_eq!(batch_cycles(0.0083), 60);
        assert_eq!(batch_cycles(0.5), 1);
        assert_eq!(batch_cycles(2.0), 1);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(batch_cycles(bad), if bad.is_infinite() { 1 } else { BATCH });
        }
    }

    #[test]
    fn the_pool_gives_back_the_last_batch_first_and_emptied() {
        let pool = Pool::new(0, 7);
        let (mut a, mut b) = (pool.take(), pool.take());
        assert!(a.capacity() >= 7 && b.capacity() >= 7);
        a.push((StateRecord::default(), 1.0));
        b.push((StateRecord::default(), 2.0));
        b.push((StateRecord::default(), 3.0));
        let (pa, pb) = (a.as_ptr(), b.as_ptr());
        pool.give(a);
        pool.give(b);
        let first = pool.take();
        assert_eq!((first.as_ptr(), first.len()), (pb, 0));
        let second = pool.take();
        assert_eq!(second.as_ptr(), pa);
    }
}
