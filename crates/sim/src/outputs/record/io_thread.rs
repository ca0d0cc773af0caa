//! The file's I/O on a thread of its own ([`IoThread`]): the recorder encodes every message on
//! the loop's thread; the bytes gather in [`SEGMENT_BYTES`] segments, and a thread named
//! `mcap-io` writes each full segment into the file (`run.mcap`: [`super::DirectFile`]), so the
//! loop never waits for the disk, only for a full queue of segments
//! ([`IoThread::waits`]).
//!
//! - **Bounded:** `queue_segments` segments wait at most; the segments travel as `Vec`s and
//!   come back emptied for reuse, last in first out, so the loop refills the segment the
//!   thread has just written, still in the cache: while the disk keeps up a run touches two
//!   or three segments. All `queue_segments` + 2 there can be (the queued ones, the one being
//!   written, the loop's) are reserved at the start (not zeroed: a segment's memory is first
//!   touched when it is filled), so handing one over never allocates.
//! - **[`Write::flush`]** hands the open segment over and waits until the thread has flushed
//!   the file: every byte written so far has reached the OS.
//! - **No copy on the way to the disk:** a segment's bytes sit at a 4 KiB-aligned address, so
//!   the thread writes each full segment of `run.mcap` straight from the loop's memory
//!   ([`DirectFile::write_from`]; before, it copied each into the file's block buffer: its
//!   share of a recorded chapter-4 run fell from ≈ 0.026 to ≈ 0.020 on two cores, 20 pairs).
//!   After a flush (a latched fault, `Recorder::sync`) the segments no longer fall on block
//!   boundaries of the file and go through the buffer, as before.
//! - **An I/O error** (a full disk) stops the thread; the loop gets the error at its next
//!   hand-over or flush, with the OS's message, and every later write fails the same way.

use std::io::{self, Seek, SeekFrom, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;

use super::chan::Sink;
use super::direct::DirectFile;

/// The alignment of a segment's bytes in memory (the file's direct-write block), bytes.
const ALIGN: usize = 4096;

/// Bytes handed to the I/O thread at once: one direct write of the file
/// ([`super::DIRECT_WRITE_BYTES`]), so the thread wakes once per write (≈ 65 times in a
/// recorded `fig4_5`; segments of 64 KiB woke it 4 times as often and cost 0.2–0.6 % more of
/// the run's CPU time, 24 pairs). A killed run loses at most one open segment: ≈ 0.1 s of an
/// 8 kHz chapter-4 recording, ≈ 1.3 s of a firmware one.
pub const SEGMENT_BYTES: usize = super::DIRECT_WRITE_BYTES;

/// A segment: up to [`SEGMENT_BYTES`] of the file's bytes at a 4 KiB-aligned address, so a
/// full one goes to the disk straight from where the loop wrote it ([`DirectFile::write_from`]).
struct Segment {
    /// `at` bytes of padding, then the segment's bytes; its capacity (`at` + [`SEGMENT_BYTES`]
    /// at most) is never exceeded, so the bytes never move
    raw: Vec<u8>,
    /// where the aligned bytes start in `raw`
    at: usize,
}

impl std::fmt::Debug for Segment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Segment({} bytes)", self.len())
    }
}

impl Segment {
    /// An empty segment (its memory reserved, not touched: it is first written when filled).
    fn new() -> Self {
        let mut raw: Vec<u8> = Vec::with_capacity(SEGMENT_BYTES + ALIGN);
        // (an offset the allocator cannot give leaves it unaligned: then copied, not lost)
        let at = raw.as_ptr().align_offset(ALIGN).min(ALIGN);
        raw.resize(at, 0);
        Self { raw, at }
    }

    fn len(&self) -> usize {
        self.raw.len() - self.at
    }

    fn bytes(&self) -> &[u8] {
        &self.raw[self.at..]
    }

    /// Appends as much of `b` as fits; returns how much.
    fn push(&mut self, b: &[u8]) -> usize {
        let n = b.len().min(SEGMENT_BYTES - self.len());
        self.raw.extend_from_slice(&b[..n]);
        n
    }

    /// Empties it (the memory kept).
    fn clear(&mut self) {
        self.raw.truncate(self.at);
    }
}

/// Where the I/O thread writes: `run.mcap` itself (full segments straight from their memory),
/// or any other sink (fault injection, tests).
enum Target {
    File(DirectFile),
    Other(Box<dyn Sink>),
}

impl Target {
    fn write(&mut self, b: &[u8]) -> io::Result<()> {
        match self {
            Self::File(f) => f.write_from(b),
            Self::Other(s) => s.write_all(b),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self {
            Self::File(f) => f.flush(),
            Self::Other(s) => s.flush(),
        }
    }
}

/// What the loop asks of the I/O thread.
enum Job {
    /// write these bytes (then give the segment back)
    Write(Segment),
    /// flush the file and answer with the result
    Flush(SyncSender<io::Result<()>>),
}

/// What the I/O thread did, and the segments not in use, shared with the loop's side.
#[derive(Debug, Default)]
struct Shared {
    /// emptied segments, the last given back on top
    free: Mutex<Vec<Segment>>,
    /// times the loop found the queue full and waited
    waits: AtomicU64,
    /// the thread's CPU time at its end, ns (`u64::MAX`: unknown or not ended)
    cpu_ns: AtomicU64,
}

/// The loop's side: a [`Sink`] whose bytes reach the inner sink on the `mcap-io` thread
/// (module docs).
pub struct IoThread {
    /// the open segment (`None` only after a failed hand-over)
    buf: Option<Segment>,
    /// bytes written so far (the file's position)
    pos: u64,
    tx: Option<SyncSender<Job>>,
    handle: Option<JoinHandle<io::Result<()>>>,
    shared: Arc<Shared>,
    /// the error that stopped the thread (kind, message), for every later call
    failed: Option<(io::ErrorKind, String)>,
}

impl IoThread {
    /// Starts the `mcap-io` thread writing into `sink`, with room for `queue_segments` (≥ 1)
    /// segments in its queue.
    ///
    /// # Errors
    /// The OS's error if the thread cannot be started.
    pub fn spawn(sink: Box<dyn Sink>, queue_segments: usize) -> io::Result<Self> {
        Self::spawn_on(Target::Other(sink), queue_segments)
    }

    /// As [`IoThread::spawn`], writing `run.mcap` itself: each full segment goes to the disk
    /// straight from its memory (no copy).
    ///
    /// # Errors
    /// The OS's error if the thread cannot be started.
    pub fn spawn_file(file: DirectFile, queue_segments: usize) -> io::Result<Self> {
        Self::spawn_on(Target::File(file), queue_segments)
    }

    fn spawn_on(target: Target, queue_segments: usize) -> io::Result<Self> {
        let n = queue_segments.max(1);
        let (tx, rx) = sync_channel::<Job>(n);
        let free = (0..=n).map(|_| Segment::new()).collect();
        let shared = Arc::new(Shared {
            free: Mutex::new(free),
            cpu_ns: AtomicU64::new(u64::MAX),
            ..Shared::default()
        });
        let sh = Arc::clone(&shared);
        let handle = std::thread::Builder::new()
            .name("mcap-io".to_owned())
            .spawn(move || io_loop(target, &rx, &sh))?;
        Ok(Self {
            buf: Some(Segment::new()),
            pos: 0,
            tx: Some(tx),
            handle: Some(handle),
            shared,
            failed: None,
        })
    }

    /// A handle on the thread's counts, readable after this sink is gone.
    pub(super) fn stats(&self) -> IoStats {
        IoStats(Arc::clone(&self.shared))
    }

    /// Hands the open segment (if it holds anything) to the thread and takes an empty one.
    fn hand_over(&mut self) -> io::Result<()> {
        let Some(full) = self.buf.take_if(|b| b.len() > 0) else {
            return Ok(());
        };
        // sent first, then the next one taken: the one the thread gave back last
        self.send(Job::Write(full))?;
        self.buf = Some(self.shared.take());
        Ok(())
    }

    fn send(&mut self, job: Job) -> io::Result<()> {
        let Some(tx) = &self.tx else {
            return Err(self.stopped());
        };
        let r = match tx.try_send(job) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(job)) => {
                self.shared.waits.fetch_add(1, Ordering::Relaxed);
                tx.send(job).map_err(|_| ())
            }
            Err(TrySendError::Disconnected(_)) => Err(()),
        };
        r.map_err(|()| self.stopped())
    }

    /// The error that stopped the thread (joined once to learn it).
    fn stopped(&mut self) -> io::Error {
        self.tx = None;
        if self.failed.is_none() {
            let e = match self.handle.take().map(JoinHandle::join) {
                Some(Ok(Err(e))) => (e.kind(), e.to_string()),
                Some(Err(_)) => (io::ErrorKind::Other, "the MCAP I/O thread panicked".into()),
                _ => (
                    io::ErrorKind::Other,
                    "the MCAP I/O thread has stopped".into(),
                ),
            };
            self.failed = Some(e);
        }
        let (kind, m) = self
            .failed
            .clone()
            .unwrap_or((io::ErrorKind::Other, String::new()));
        io::Error::new(kind, m)
    }
}

impl Shared {
    /// The segment given back last, or a new one if none is free (which cannot happen: the
    /// pool holds every segment there can be).
    fn take(&self) -> Segment {
        let mut free = self.free.lock().unwrap_or_else(PoisonError::into_inner);
        free.pop().unwrap_or_else(Segment::new)
    }

    /// Gives `b` back, emptied.
    fn give(&self, mut b: Segment) {
        b.clear();
        let mut free = self.free.lock().unwrap_or_else(PoisonError::into_inner);
        free.push(b);
    }
}

/// The I/O thread's counts ([`IoThread::stats`]).
#[derive(Debug, Clone)]
pub(super) struct IoStats(Arc<Shared>);

impl IoStats {
    /// Times the loop waited for a full queue.
    pub(super) fn waits(&self) -> u64 {
        self.0.waits.load(Ordering::Relaxed)
    }

    /// The thread's CPU time, ns, once it has ended (`None` before, or where unknown).
    pub(super) fn cpu_ns(&self) -> Option<u64> {
        Some(self.0.cpu_ns.load(Ordering::Acquire)).filter(|&n| n != u64::MAX)
    }
}

/// The thread: writes each segment, gives it back, answers flushes; stops at the first error
/// (returned), or when the loop's side is gone.
fn io_loop(mut sink: Target, rx: &Receiver<Job>, shared: &Shared) -> io::Result<()> {
    let r = (|| {
        for job in rx {
            match job {
                Job::Write(b) => {
                    sink.write(b.bytes())?;
                    shared.give(b);
                }
                Job::Flush(ack) => {
                    let r = sink.flush();
                    let copy = match &r {
                        Ok(()) => Ok(()),
                        Err(e) => Err(io::Error::new(e.kind(), e.to_string())),
                    };
                    let _ = ack.send(r);
                    copy?;
                }
            }
        }
        sink.flush()
    })();
    drop(sink);
    let ns = super::stats::thread_cpu_ns().unwrap_or(u64::MAX);
    shared.cpu_ns.store(ns, Ordering::Release);
    r
}

impl Write for IoThread {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        let (true, Some(seg)) = (self.tx.is_some(), self.buf.as_mut()) else {
            return Err(self.stopped());
        };
        let n = seg.push(b);
        self.pos += n as u64;
        if seg.len() == SEGMENT_BYTES {
            self.hand_over()?;
        }
        Ok(n)
    }

    /// Hands the open segment over and waits until the file is flushed to the OS.
    fn flush(&mut self) -> io::Result<()> {
        self.hand_over()?;
        let (ack, done) = sync_channel(1);
        self.send(Job::Flush(ack))?;
        match done.recv() {
            Ok(r) => r,
            Err(_) => Err(self.stopped()),
        }
    }
}

/// Only the position can be asked (`SeekFrom::Current(0)`): the file is written in order.
impl Seek for IoThread {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        super::direct::position_only(self.pos, to)
    }
}

impl Drop for IoThread {
    /// What is still held goes to the thread, which writes it, flushes and ends.
    fn drop(&mut self) {
        let _ = self.hand_over();
        self.tx = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::direct::tests::bytes;
    use super::*;
    use std::io::Cursor;
    use std::sync::Mutex as StdMutex;

    /// A sink the test can read back: the bytes written, and whether a flush reached it;
    /// it fails every write once `fail_after` bytes have been written.
    #[derive(Clone, Default)]
    struct Probe {
        bytes: Arc<StdMutex<Vec<u8>>>,
        flushes: Arc<AtomicU64>,
        fail_after: Option<usize>,
    }

    impl Write for Probe {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            let mut v = self.bytes.lock().unwrap();
            if self.fail_after.is_some_and(|n| v.len() + b.len() > n) {
                return Err(io::Error::new(
                    io::ErrorKind::StorageFull,
                    "No space left on device",
                ));
            }
            v.extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            self.flushes.fetch_add(1, Ordering::Relaxed);
            Ok(())
        }
    }

    impl Seek for Probe {
        fn seek(&mut self, _: SeekFrom) -> io::Result<u64> {
            Ok(self.bytes.lock().unwrap().len() as u64)
        }
    }

    /// Writes of every size (tiny, a segment, several at once) with flushes between: after
    /// each flush the sink holds exactly the bytes written, in order, and has been flushed;
    /// after the drop, everything; the position is the bytes written.
    #[test]
    fn the_sink_gets_the_bytes_in_order_and_a_flush_waits_for_them() {
        let probe = Probe::default();
        let mut io = IoThread::spawn(Box::new(probe.clone()), 2).unwrap();
        let mut want = Vec::new();
        let sizes = [1, 100, SEGMENT_BYTES - 101, 7, 3 * SEGMENT_BYTES + 5, 4096];
        for (k, &n) in sizes.iter().enumerate() {
            let b = bytes(n, k as u8);
            io.write_all(&b).unwrap();
            want.extend_from_slice(&b);
            assert_eq!(io.stream_position().unwrap(), want.len() as u64);
            if k % 2 == 1 {
                io.flush().unwrap();
                assert_eq!(*probe.bytes.lock().unwrap(), want, "after write {k}");
                assert!(probe.flushes.load(Ordering::Relaxed) >= 1);
            }
        }
        let stats = io.stats();
        drop(io);
        assert_eq!(*probe.bytes.lock().unwrap(), want);
        if cfg!(target_os = "linux") {
            assert!(
                stats.cpu_ns().is_some(),
                "the thread's CPU time is known once it ended"
            );
        }
    }

    /// A sink that fails (a full disk) stops the thread: the loop gets the OS's error at its
    /// next hand-over or flush, and every later write and flush fails with the same message.
    #[test]
    fn a_failing_sink_s_error_reaches_the_loop_and_every_later_call() {
        let probe = Probe {
            fail_after: Some(SEGMENT_BYTES + 10),
            ..Probe::default()
        };
        let mut io = IoThread::spawn(Box::new(probe), 1).unwrap();
        io.write_all(&bytes(SEGMENT_BYTES, 1)).unwrap(); // handed over, written
        io.write_all(&bytes(SEGMENT_BYTES, 2)).unwrap(); // handed over, refused
        let e = io.flush().unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::StorageFull, "{e}");
        assert!(e.to_string().contains("No space left"), "{e}");
        for _ in 0..2 {
            let w = io.write_all(&[0; 10]).unwrap_err();
            assert!(w.to_string().contains("No space left"), "{w}");
            assert!(
                io.flush()
                    .unwrap_err()
                    .to_string()
                    .contains("No space left")
            );
        }
    }

    /// A segment's bytes start 4 KiB-aligned and stay where they are as it fills (so a full
    /// one can go to the disk straight from its memory); emptied, it is reused in place.
    #[test]
    fn a_segment_is_aligned_and_its_bytes_never_move() {
        let mut seg = Segment::new();
        let p = seg.bytes().as_ptr();
        assert_eq!(p as usize % ALIGN, 0);
        assert_eq!(seg.push(&bytes(1000, 1)), 1000);
        assert_eq!(seg.push(&bytes(SEGMENT_BYTES, 2)), SEGMENT_BYTES - 1000);
        assert_eq!((seg.len(), seg.bytes().as_ptr()), (SEGMENT_BYTES, p));
        assert_eq!(seg.push(&[7]), 0, "a full segment takes nothing more");
        seg.clear();
        assert_eq!((seg.len(), seg.bytes().as_ptr()), (0, p));
    }

    /// Only the position can be asked.
    #[test]
    fn only_the_position_can_be_asked() {
        let mut io = IoThread::spawn(Box::new(Cursor::new(Vec::new())), 1).unwrap();
        io.write_all(b"abc").unwrap();
        assert_eq!(io.stream_position().unwrap(), 3);
        let e = io.seek(SeekFrom::Start(0)).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::Unsupported);
    }
}
