//! The fault-injected MCAP sink: a file that fails every write once its switch is set.

use std::io::{Seek, SeekFrom, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A file that fails every write once its switch is set (disk full or an I/O error): the
/// fault-injected MCAP sink.
#[derive(Debug)]
pub struct FailingFile {
    file: std::fs::File,
    fail: Arc<AtomicBool>,
    disk_full: bool,
}

impl FailingFile {
    /// Wraps `file`; writes fail once `fail` is true, as "no space left on device"
    /// (`disk_full`) or a generic I/O error.
    #[must_use]
    pub const fn new(file: std::fs::File, fail: Arc<AtomicBool>, disk_full: bool) -> Self {
        Self {
            file,
            fail,
            disk_full,
        }
    }
}

impl Write for FailingFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.fail.load(Ordering::Relaxed) {
            return Err(if self.disk_full {
                std::io::Error::new(
                    std::io::ErrorKind::StorageFull,
                    "No space left on device (injected)",
                )
            } else {
                std::io::Error::other("Input/output error (injected)")
            });
        }
        self.file.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        if self.fail.load(Ordering::Relaxed) {
            return Err(std::io::Error::other("flush failed (injected)"));
        }
        self.file.flush()
    }
}

impl Seek for FailingFile {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.file.seek(pos)
    }
}
