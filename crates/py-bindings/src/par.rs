//! Row-parallel batch execution over flat `f64` buffers, with `std::thread::scope`.
//!
//! Pure Rust (no Python): the binding layer hands it borrowed numpy buffers after releasing
//! the GIL. Each input is `(data, width, stride)`: `stride = width` for an `(N, width)` array,
//! `stride = 0` for one row broadcast to all `N`. Each output is `(data, width)` of `N * width`
//! values. The row function sees one row of every input and output.

/// Batches smaller than this many rows per extra thread run on the calling thread.
pub const MIN_ROWS_PER_THREAD: usize = 2048;

/// A failure of row `row` (0-based) of a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowError<E> {
    /// Index of the first failing row.
    pub row: usize,
    /// The error of that row.
    pub error: E,
}

/// One borrowed input: `(values, width, stride)`.
pub type Input<'a> = (&'a [f64], usize, usize);
/// One borrowed output: `(values, width)`.
pub type Output<'a> = (&'a mut [f64], usize);

/// Number of worker threads for `n` rows: all cores for large batches, 1 for small ones.
#[must_use]
pub fn threads_for(n: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    (n / MIN_ROWS_PER_THREAD).clamp(1, cores)
}

/// Runs `f` on each of the `n` rows, split over [`threads_for`]`(n)` threads. Returns the
/// error of the lowest failing row (the outputs of other rows are then unspecified).
///
/// # Errors
/// The first (lowest-index) row error.
pub fn par_rows<const NI: usize, const NO: usize, E, F>(
    n: usize,
    ins: [Input<'_>; NI],
    outs: [Output<'_>; NO],
    f: F,
) -> Result<(), RowError<E>>
where
    E: Send,
    F: Fn([&[f64]; NI], [&mut [f64]; NO]) -> Result<(), E> + Sync,
{
    par_rows_with(threads_for(n), n, ins, outs, f)
}

/// [`par_rows`] with an explicit thread count (tests pin that every split gives the same
/// result).
///
/// # Errors
/// The first (lowest-index) row error.
pub fn par_rows_with<const NI: usize, const NO: usize, E, F>(
    threads: usize,
    n: usize,
    ins: [Input<'_>; NI],
    outs: [Output<'_>; NO],
    f: F,
) -> Result<(), RowError<E>>
where
    E: Send,
    F: Fn([&[f64]; NI], [&mut [f64]; NO]) -> Result<(), E> + Sync,
{
    let threads = threads.clamp(1, n.max(1));
    if threads == 1 {
        return serial(0, n, ins, outs, &f);
    }
    let per = n.div_ceil(threads);
    let mut rest_in = ins;
    let mut rest_out = outs;
    let mut chunks = Vec::with_capacity(threads);
    let mut start = 0;
    while start < n {
        let len = per.min(n - start);
        let cin: [Input<'_>; NI] = core::array::from_fn(|k| {
            let (d, w, s) = rest_in[k];
            let (head, tail) = if s == 0 { (d, d) } else { d.split_at(len * s) };
            rest_in[k] = (tail, w, s);
            (head, w, s)
        });
        let cout: [Output<'_>; NO] = rest_out.each_mut().map(|(d, w)| {
            let (head, tail) = core::mem::take(d).split_at_mut(len * *w);
            *d = tail;
            (head, *w)
        });
        chunks.push((start, len, cin, cout));
        start += len;
    }
    let f = &f;
    let results: Vec<Result<(), RowError<E>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|(start, len, cin, cout)| scope.spawn(move || serial(start, len, cin, cout, f)))
            .collect();
        handles
            .into_iter()
            .map(|h| match h.join() {
                Ok(r) => r,
                // A row function never panics on data (the kernels are panic-free); should one
                // ever do so, re-raise it on the caller's thread rather than lose it.
                Err(p) => std::panic::resume_unwind(p),
            })
            .collect()
    });
    // Chunks are in row order, so the first error is the lowest row.
    results.into_iter().find(Result::is_err).unwrap_or(Ok(()))
}

fn serial<const NI: usize, const NO: usize, E, F>(
    start: usize,
    len: usize,
    ins: [Input<'_>; NI],
    mut outs: [Output<'_>; NO],
    f: &F,
) -> Result<(), RowError<E>>
where
    F: Fn([&[f64]; NI], [&mut [f64]; NO]) -> Result<(), E>,
{
    for r in 0..len {
        let row_in: [&[f64]; NI] = core::array::from_fn(|k| {
            let (d, w, s) = ins[k];
            &d[r * s..r * s + w]
        });
        let row_out: [&mut [f64]; NO] = outs.each_mut().map(|(d, w)| &mut d[r * *w..(r + 1) * *w]);
        f(row_in, row_out).map_err(|error| RowError {
            row: start + r,
            error,
        })?;
    }
    Ok(())
}

/// Copies a row into a fixed-size array (the row has exactly `N` values by construction).
#[inline(always)]
#[must_use]
pub fn arr<const N: usize>(row: &[f64]) -> [f64; N] {
    core::array::from_fn(|i| row[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(threads: usize, n: usize) -> (Vec<f64>, Vec<f64>, Result<(), RowError<usize>>) {
        let a: Vec<f64> = (0..n * 3).map(|i| i as f64).collect();
        let b = [10.0, 20.0];
        let mut o1 = vec![0.0; n * 2];
        let mut o2 = vec![0.0; n];
        let r = par_rows_with(
            threads,
            n,
            [(&a, 3, 3), (&b, 2, 0)],
            [(&mut o1, 2), (&mut o2, 1)],
            |[x, y], [p, q]| {
                if x[0] < 0.0 {
                    return Err(0);
                }
                p[0] = x[0] + x[1] + y[0];
                p[1] = x[2] * y[1];
                q[0] = -x[0];
                Ok(())
            },
        );
        (o1, o2, r)
    }

    #[test]
    fn every_thread_split_gives_the_serial_result() {
        let n = 1001;
        let (s1, s2, sr) = run(1, n);
        assert!(sr.is_ok());
        for row in [0, 1, 500, 1000] {
            let x0 = (row * 3) as f64;
            assert_eq!(s1[row * 2], x0 + x0 + 1.0 + 10.0);
            assert_eq!(s1[row * 2 + 1], (x0 + 2.0) * 20.0);
            assert_eq!(s2[row], -x0);
        }
        for t in [2, 3, 7, 64, 5000] {
            let (p1, p2, pr) = run(t, n);
            assert!(pr.is_ok());
            assert_eq!(p1, s1, "threads {t}");
            assert_eq!(p2, s2, "threads {t}");
        }
    }

    #[test]
    fn the_lowest_failing_row_is_reported() {
        let n = 100;
        let mut a: Vec<f64> = vec![1.0; n];
        a[77] = -1.0;
        a[33] = -1.0;
        for t in [1, 2, 4, 9] {
            let mut o = vec![0.0; n];
            let r = par_rows_with(t, n, [(&a, 1, 1)], [(&mut o, 1)], |[x], [y]| {
                if x[0] < 0.0 {
                    Err("neg")
                } else {
                    y[0] = x[0];
                    Ok(())
                }
            });
            assert_eq!(
                r,
                Err(RowError {
                    row: 33,
                    error: "neg"
                })
            );
        }
    }

    #[test]
    fn empty_batches_succeed() {
        let a: Vec<f64> = vec![];
        let mut o: Vec<f64> = vec![];
        let r: Result<(), RowError<()>> =
            par_rows_with(4, 0, [(&a, 5, 5)], [(&mut o, 6)], |_, _| Ok(()));
        assert!(r.is_ok());
        assert_eq!(threads_for(0), 1);
        assert_eq!(threads_for(10), 1);
    }
}
