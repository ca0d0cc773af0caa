//! A counting global allocator, per thread: proves that a control cycle allocates nothing.
//!
//! ```no_run
//! #[global_allocator]
//! static A: testkit::alloc::Counting = testkit::alloc::Counting;
//!
//! let (sum, allocations) = testkit::alloc::count(|| (0..10).sum::<u32>());
//! assert_eq!((sum, allocations), (45, 0));
//! ```
//!
//! [`count`] is per thread: the test harness's own threads (bookkeeping while a test body runs)
//! are not counted — on a loaded CI machine they were, when the count was global.
//! [`count_process`] counts every thread of the process, for code that spawns its own workers
//! (run it in a test binary with a single test, or on a quiet process).
// The one place of the crate that needs `unsafe`: a `GlobalAlloc` forwards raw pointers.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The counting allocator: forwards to [`System`] and counts `alloc`/`realloc` calls of the
/// calling thread and of the process. Install it with `#[global_allocator]` in the test binary that counts.
#[derive(Debug, Clone, Copy, Default)]
pub struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// Allocations of every thread of the process.
static PROCESS: AtomicUsize = AtomicUsize::new(0);

/// Counts one allocation on this thread and in the process.
fn counted() {
    // `try_with`: an allocation during thread teardown is still forwarded
    let _ = ALLOCATIONS.try_with(|a| a.set(a.get() + 1));
    PROCESS.fetch_add(1, Ordering::Relaxed);
}

/// Allocations made so far by the calling thread (0 unless [`Counting`] is installed).
#[must_use]
pub fn allocations_here() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// Runs `f` and returns its result with the number of allocations it made on this thread.
pub fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = allocations_here();
    let r = f();
    (r, allocations_here() - before)
}

/// Allocations made so far by every thread of the process (0 unless [`Counting`] is installed).
#[must_use]
pub fn allocations_in_process() -> usize {
    PROCESS.load(Ordering::SeqCst)
}

/// Runs `f` and returns its result with the number of allocations every thread of the process
/// made meanwhile (worker threads that `f` spawns included).
pub fn count_process<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = allocations_in_process();
    let r = f();
    (r, allocations_in_process() - before)
}

// SAFETY: forwards every call to the system allocator with the caller's arguments; the only
// additions are counter updates (a thread-local and an atomic), which do not allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        counted();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        counted();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
