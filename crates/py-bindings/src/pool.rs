//! A persistent worker pool over a fixed set of items (the environments of
//! `irb6.sim.ContactVectorEnv`): the threads are started once, when the pool is built, and
//! wait on a channel between jobs. The calling thread runs the first slice itself while the
//! workers run theirs (a job wakes one thread fewer, and the wake-ups overlap the caller's
//! own work: on a VM, waking an idle core costs about as much as a step), and a thread polls
//! briefly for its next message before it sleeps ([`SPIN`]). Each thread (the
//! caller included) owns a fixed, contiguous slice of the items for
//! the pool's whole life, so which thread runs an item never depends on timing, and a job's
//! results come back in item order whatever the thread count. A panic while running an item
//! becomes that item's [`PoolError`]; a worker that is gone gives [`PoolError`] for its items
//! instead of blocking. Dropping the pool closes the channels and joins the threads.
//!
//! Pure Rust (no Python): the binding layer calls [`Pool::run`] with the GIL released.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a thread polls for the next message before it sleeps: a loop that steps the
/// environments back to back (the Python work between two steps takes tens of µs) finds
/// its next job or result without the wake-up of a sleeping thread, which on a VM costs
/// about as much as a step. Bounded: an idle pool sleeps after this.
const SPIN: Duration = Duration::from_micros(200);

/// The next message of `rx`: polled for up to [`SPIN`], then waited for.
fn recv_spinning<M>(rx: &Receiver<M>) -> Option<M> {
    let t0 = Instant::now();
    loop {
        match rx.try_recv() {
            Ok(m) => return Some(m),
            Err(TryRecvError::Disconnected) => return None,
            Err(TryRecvError::Empty) if t0.elapsed() < SPIN => std::hint::spin_loop(),
            Err(TryRecvError::Empty) => return rx.recv().ok(),
        }
    }
}

/// A job: run on every item with the item's index in the pool.
pub type Job<T, R> = Arc<dyn Fn(usize, &mut T) -> R + Send + Sync>;

/// Why an item gave no result.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PoolError {
    /// The item's index.
    pub index: usize,
    /// What happened (the panic's message, or that the worker stopped).
    pub message: String,
}

impl std::fmt::Display for PoolError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "environment {}: {}", self.index, self.message)
    }
}

/// One item's result.
pub type Slot<R> = Result<R, PoolError>;

struct Worker<T, R> {
    /// Index of the worker's first item.
    start: usize,
    /// Its number of items.
    len: usize,
    jobs: Option<Sender<Job<T, R>>>,
    results: Mutex<Receiver<Vec<Slot<R>>>>,
    handle: Option<JoinHandle<()>>,
}

/// Items split over the calling thread and persistent threads (only the calling thread when
/// one is enough).
pub struct Pool<T, R> {
    /// The first slice of the items: run on the calling thread.
    local: Vec<T>,
    workers: Vec<Worker<T, R>>,
    len: usize,
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    let what = p
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into());
    format!("panicked: {what}")
}

/// Runs `job` on `items` (the first with index `start`), catching panics per item.
fn run_slice<T, R>(job: &Job<T, R>, start: usize, items: &mut [T]) -> Vec<Slot<R>> {
    items
        .iter_mut()
        .enumerate()
        .map(|(j, it)| {
            catch_unwind(AssertUnwindSafe(|| job(start + j, it))).map_err(|p| PoolError {
                index: start + j,
                message: panic_message(p.as_ref()),
            })
        })
        .collect()
}

fn stopped<R>(start: usize, len: usize) -> Vec<Slot<R>> {
    (start..start + len)
        .map(|index| {
            Err(PoolError {
                index,
                message: "its stepping thread has stopped".into(),
            })
        })
        .collect()
}

impl<T: Send + 'static, R: Send + 'static> Pool<T, R> {
    /// A pool over `items` on `min(threads, items.len())` threads (at least one): the calling
    /// thread keeps the first slice, and a worker thread is started for each other slice. With
    /// one thread every item stays on the calling thread.
    ///
    /// # Errors
    /// The OS refused to start a thread.
    pub fn new(items: Vec<T>, threads: usize) -> std::io::Result<Self> {
        let len = items.len();
        let threads = threads.clamp(1, len.max(1));
        if threads == 1 {
            return Ok(Self {
                local: items,
                workers: Vec::new(),
                len,
            });
        }
        let chunk = len.div_ceil(threads);
        let mut workers = Vec::with_capacity(threads - 1);
        let mut rest = items.into_iter();
        let local: Vec<T> = rest.by_ref().take(chunk).collect();
        let mut start = local.len();
        while start < len {
            let mut part: Vec<T> = rest.by_ref().take(chunk).collect();
            let n = part.len();
            let (job_tx, job_rx) = channel::<Job<T, R>>();
            let (res_tx, res_rx) = channel();
            let handle = std::thread::Builder::new()
                .name(format!("irb6-env-{start}"))
                .spawn(move || {
                    while let Some(job) = recv_spinning(&job_rx) {
                        if res_tx.send(run_slice(&job, start, &mut part)).is_err() {
                            break;
                        }
                    }
                })?;
            workers.push(Worker {
                start,
                len: n,
                jobs: Some(job_tx),
                results: Mutex::new(res_rx),
                handle: Some(handle),
            });
            start += n;
        }
        Ok(Self {
            local,
            workers,
            len,
        })
    }

    /// Number of items.
    #[must_use]
    pub const fn len(&self) -> usize {
        self.len
    }

    /// Whether the pool has no items.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of threads that run the items: the calling thread and the workers.
    #[must_use]
    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// Runs `job` on every item (the workers' slices while the calling thread runs its own)
    /// and waits for all of them: one result per item, in item order.
    pub fn run(&mut self, job: Job<T, R>) -> Vec<Slot<R>> {
        if self.workers.is_empty() {
            return run_slice(&job, 0, &mut self.local);
        }
        let sent: Vec<bool> = self
            .workers
            .iter()
            .map(|w| {
                w.jobs
                    .as_ref()
                    .is_some_and(|tx| tx.send(job.clone()).is_ok())
            })
            .collect();
        let mut out = Vec::with_capacity(self.len);
        out.extend(run_slice(&job, 0, &mut self.local));
        drop(job);
        for (w, ok) in self.workers.iter_mut().zip(sent) {
            let rx = w
                .results
                .get_mut()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            match ok.then(|| recv_spinning(rx)).flatten() {
                Some(r) if r.len() == w.len => out.extend(r),
                _ => out.extend(stopped(w.start, w.len)),
            }
        }
        out
    }
}

impl<T, R> Drop for Pool<T, R> {
    fn drop(&mut self) {
        for w in &mut self.workers {
            w.jobs = None; // closes the channel: the worker's loop ends
        }
        for w in &mut self.workers {
            if let Some(h) = w.handle.take() {
                let _ = h.join();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job<F: Fn(usize, &mut u64) -> u64 + Send + Sync + 'static>(f: F) -> Job<u64, u64> {
        Arc::new(f)
    }

    #[test]
    fn results_are_in_item_order_for_every_thread_count() {
        for threads in [1, 2, 3, 7, 20] {
            let mut p = Pool::new((0..7u64).collect(), threads).unwrap();
            assert_eq!(p.threads(), threads.min(7));
            // each item keeps its own state between jobs, on its own thread
            for round in 1..=3u64 {
                let r = p.run(job(move |i, x| {
                    *x += round;
                    *x * 100 + i as u64
                }));
                let want: Vec<_> = (0..7u64)
                    .map(|i| Ok((i + round * (round + 1) / 2) * 100 + i))
                    .collect();
                assert_eq!(r, want, "threads = {threads}, round {round}");
            }
        }
    }

    #[test]
    fn a_panic_is_that_item_s_error_and_the_pool_goes_on() {
        for threads in [1, 3] {
            let mut p = Pool::new(vec![0u64; 5], threads).unwrap();
            let r = p.run(job(|i, _| {
                assert!(i != 3, "item three is broken");
                i as u64
            }));
            assert_eq!(r[2], Ok(2));
            let e = r[3].clone().unwrap_err();
            assert_eq!(e.index, 3);
            assert!(e.message.contains("item three is broken"), "{e}");
            assert_eq!(r[4], Ok(4));
            // the next job runs on every item again
            let r = p.run(job(|i, _| i as u64 + 1));
            assert_eq!(r, (1..=5u64).map(Ok).collect::<Vec<_>>());
        }
    }

    #[test]
    fn the_calling_thread_steps_the_first_slice_and_workers_the_rest() {
        let caller = std::thread::current().id();
        let on_caller: Job<u64, bool> = Arc::new(move |_, _| std::thread::current().id() == caller);
        let mut p = Pool::new(vec![0u64; 5], 2).unwrap();
        assert_eq!(p.threads(), 2);
        let r: Vec<bool> = p
            .run(on_caller.clone())
            .into_iter()
            .map(Result::unwrap)
            .collect();
        assert_eq!(r, [true, true, true, false, false]);
        let mut inline = Pool::new(vec![0u64; 3], 1).unwrap();
        assert!(inline.run(on_caller).into_iter().all(|x| x == Ok(true)));
    }

    #[test]
    fn drop_joins_the_threads() {
        let alive = Arc::new(());
        let mut p: Pool<Arc<()>, u64> = Pool::new(vec![alive.clone(); 4], 2).unwrap();
        p.run(Arc::new(|i, _| i as u64));
        assert_eq!(Arc::strong_count(&alive), 5);
        drop(p);
        // the workers have ended and dropped their items
        assert_eq!(Arc::strong_count(&alive), 1);
    }
}
