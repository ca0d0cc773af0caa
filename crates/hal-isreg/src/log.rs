//! Fixed-capacity ring buffer (no allocation) used for the emulators' command logs.

/// A ring buffer of at most `N` `Copy` items; pushing into a full ring drops the oldest item.
#[derive(Debug, Clone)]
pub struct Ring<T: Copy, const N: usize> {
    buf: [Option<T>; N],
    head: usize,
    len: usize,
    total: u64,
}

impl<T: Copy, const N: usize> Default for Ring<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Copy, const N: usize> Ring<T, N> {
    /// An empty ring.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            buf: [None; N],
            head: 0,
            len: 0,
            total: 0,
        }
    }

    /// Capacity `N`.
    #[must_use]
    pub const fn capacity(&self) -> usize {
        N
    }

    /// Number of items currently held (≤ `N`).
    #[must_use]
    pub const fn len(&self) -> usize {
        self.len
    }

    /// `true` when no item is held.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of items ever pushed (saturating), including the dropped ones.
    #[must_use]
    pub const fn total_pushed(&self) -> u64 {
        self.total
    }

    /// Appends `item`, dropping the oldest one when full.
    pub fn push(&mut self, item: T) {
        if N == 0 {
            self.total = self.total.saturating_add(1);
            return;
        }
        let idx = (self.head + self.len) % N;
        self.buf[idx] = Some(item);
        if self.len < N {
            self.len += 1;
        } else {
            self.head = (self.head + 1) % N;
        }
        self.total = self.total.saturating_add(1);
    }

    /// Removes every item (the total count is kept).
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// The `i`-th held item, oldest first.
    #[must_use]
    pub fn get(&self, i: usize) -> Option<T> {
        if i >= self.len || N == 0 {
            return None;
        }
        self.buf[(self.head + i) % N]
    }

    /// The newest item.
    #[must_use]
    pub fn last(&self) -> Option<T> {
        if self.len == 0 {
            None
        } else {
            self.get(self.len - 1)
        }
    }

    /// Iterates over the held items, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = T> + '_ {
        (0..self.len).filter_map(move |i| self.get(i))
    }
}

#[cfg(test)]
mod tests {
    use super::Ring;

    #[test]
    fn ring_drops_oldest_and_counts_total() {
        let mut r: Ring<u32, 3> = Ring::new();
        for i in 0..5 {
            r.push(i);
        }
        assert_eq!(r.len(), 3);
        assert_eq!(r.total_pushed(), 5);
        let v: [u32; 3] = [r.get(0).unwrap(), r.get(1).unwrap(), r.get(2).unwrap()];
        assert_eq!(v, [2, 3, 4]);
        assert_eq!(r.last(), Some(4));
        assert_eq!(r.get(3), None);
        r.clear();
        assert!(r.is_empty());
        assert_eq!(r.total_pushed(), 5);
    }
}
