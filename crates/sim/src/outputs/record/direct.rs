//! The file `run.mcap` is written into: whole 4 KiB blocks go to the disk with `O_DIRECT`
//! (Linux), past the page cache, so the kernel copies none of the recording's bytes.
//!
//! Buffered writes cost the run's CPU per byte: the kernel copies every byte into a fresh
//! page-cache page and does its block bookkeeping page by page. A recorded `fig4_5` writes
//! 16.6 MB; through the page cache that was ≈ 1.5 % of the whole run's CPU time in the writer
//! thread's kernel copy alone. Here the bytes gather in one 4 KiB-aligned buffer, and each time
//! it holds [`DIRECT_WRITE_BYTES`], its whole blocks are written straight from it to the file
//! (one `pwrite` with `O_DIRECT`) and the last partial block moves to the front. Whole blocks
//! that already sit 4 KiB-aligned in memory (the recorder's `mcap-io` segments) are written
//! straight from there while the buffer is empty ([`DirectFile::write_from`]): no copy at all.
//!
//! - **[`std::io::Write::flush`]** (the recorder's: a newly latched fault, `Recorder::sync`, the
//!   file's end) writes the partial tail too, through a second, ordinary descriptor, so every
//!   byte reaches the OS. The next direct write rewrites that tail's block whole; the kernel
//!   keeps the two paths coherent.
//! - **Where `O_DIRECT` is refused** (a file system without it, such as an older tmpfs, or an
//!   alignment the device does not take: `EINVAL`), the file is written through the ordinary
//!   descriptor instead, from the same buffer: the same bytes, at the cost of the page cache.
//! - **A killed run** loses what the buffer held: less than [`DIRECT_WRITE_BYTES`] + 4 KiB
//!   (before: the 64 KiB write buffer), besides the open chunk and the queued cycles.
//! - The file's bytes do not depend on the path taken: tests compare them with an ordinary
//!   file's.

use std::fs::File;
use std::io::{self, Seek, SeekFrom, Write};
use std::os::unix::fs::FileExt;
use std::path::Path;

/// The block size direct writes are aligned to (address, length and file offset), bytes.
const BLOCK: usize = 4096;

/// Bytes gathered before the whole blocks among them are written: fewer, larger writes cost
/// less per byte (64 KiB writes saved nothing in `fig4_5`; 256 KiB and 1 MiB saved about the
/// same). It is also the recorder's segment (`io_thread.rs`): the `mcap-io` thread wakes once
/// per direct write.
pub const DIRECT_WRITE_BYTES: usize = 256 * 1024;

/// Room of the buffer: a write of up to this much beyond [`DIRECT_WRITE_BYTES`] is taken
/// whole (a chunk of the default 64 KiB and its indexes).
const ROOM: usize = 2 * DIRECT_WRITE_BYTES;

/// A new file written in whole blocks with `O_DIRECT` where the OS allows it (module docs).
pub struct DirectFile {
    /// the `O_DIRECT` descriptor (`None`: refused, everything goes through `plain`)
    direct: Option<File>,
    /// the ordinary descriptor (the tail at a flush; everything without `direct`)
    plain: File,
    /// `ROOM + BLOCK` bytes; the buffer proper starts at `at`, 4 KiB-aligned
    raw: Vec<u8>,
    at: usize,
    /// bytes held in the buffer (file bytes `base..base + len`)
    len: usize,
    /// file offset of the buffer's first byte (a multiple of [`BLOCK`])
    base: u64,
    /// bytes were written since the last flush
    unflushed: bool,
}

impl DirectFile {
    /// Creates (or truncates) the file at `path`.
    ///
    /// # Errors
    /// The OS's error if the file cannot be created; a refused `O_DIRECT` is not one.
    pub fn create(path: &Path) -> io::Result<Self> {
        let plain = File::create(path)?;
        let direct = open_direct(path);
        let raw = vec![0u8; ROOM + BLOCK];
        // (an offset the allocator cannot give, `usize::MAX`, leaves the buffer unaligned:
        // the first direct write is then refused and the file goes through the page cache)
        let at = raw.as_ptr().align_offset(BLOCK).min(BLOCK);
        Ok(Self {
            direct,
            plain,
            raw,
            at,
            len: 0,
            base: 0,
            unflushed: false,
        })
    }

    /// Whether whole blocks go past the page cache (`false`: `O_DIRECT` was refused).
    #[must_use]
    pub const fn is_direct(&self) -> bool {
        self.direct.is_some()
    }

    /// Writes the buffer's whole blocks at `base` and keeps the partial last one.
    fn write_blocks(&mut self) -> io::Result<()> {
        let whole = self.len / BLOCK * BLOCK;
        if whole == 0 {
            return Ok(());
        }
        let bytes = &self.raw[self.at..self.at + whole];
        put_at(&mut self.direct, &self.plain, bytes, self.base)?;
        self.raw
            .copy_within(self.at + whole..self.at + self.len, self.at);
        self.len -= whole;
        self.base += whole as u64;
        Ok(())
    }

    /// Writes `b` next, straight from where it is when it can go so (nothing held, `b` whole
    /// blocks at a 4 KiB-aligned address: the `mcap-io` thread's segments), else through the
    /// buffer as [`Write::write_all`]. The file's bytes are the same either way.
    ///
    /// # Errors
    /// The OS's error of the write.
    pub fn write_from(&mut self, b: &[u8]) -> io::Result<()> {
        let whole = self.len == 0 && b.len().is_multiple_of(BLOCK);
        if !(whole && (b.as_ptr() as usize).is_multiple_of(BLOCK)) {
            return self.write_all(b);
        }
        put_at(&mut self.direct, &self.plain, b, self.base)?;
        self.base += b.len() as u64;
        self.unflushed |= !b.is_empty();
        Ok(())
    }
}

/// Writes `bytes` at file offset `at`: with `O_DIRECT` through `direct` while the device takes
/// it (a refusal, `EINVAL`, turns `direct` off for good), else through `plain`.
fn put_at(direct: &mut Option<File>, plain: &File, bytes: &[u8], at: u64) -> io::Result<()> {
    if let Some(d) = direct {
        match d.write_all_at(bytes, at) {
            Ok(()) => return Ok(()),
            // the device takes no direct write here: this and every later write go through
            // the page cache
            Err(e) if e.raw_os_error() == Some(libc::EINVAL) => *direct = None,
            Err(e) => return Err(e),
        }
    }
    plain.write_all_at(bytes, at)
}

/// The file opened again with `O_DIRECT` (Linux), or `None` where it is refused.
#[cfg(target_os = "linux")]
fn open_direct(path: &Path) -> Option<File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .write(true)
        .custom_flags(libc::O_DIRECT)
        .open(path)
        .ok()
}

/// No `O_DIRECT` outside Linux: the file goes through the page cache.
#[cfg(not(target_os = "linux"))]
fn open_direct(_path: &Path) -> Option<File> {
    None
}

impl Write for DirectFile {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        let n = b.len().min(ROOM - self.len);
        self.raw[self.at + self.len..self.at + self.len + n].copy_from_slice(&b[..n]);
        self.len += n;
        self.unflushed |= n > 0;
        if self.len >= DIRECT_WRITE_BYTES {
            self.write_blocks()?;
        }
        Ok(n)
    }

    /// Every byte to the OS: the whole blocks, then the partial tail (kept in the buffer, so
    /// the next direct write rewrites its block whole).
    fn flush(&mut self) -> io::Result<()> {
        if !self.unflushed {
            return Ok(());
        }
        self.write_blocks()?;
        self.plain
            .write_all_at(&self.raw[self.at..self.at + self.len], self.base)?;
        self.unflushed = false;
        Ok(())
    }
}

/// Only the position can be asked (`SeekFrom::Current(0)`): the file is written in order.
impl Seek for DirectFile {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        position_only(self.base + self.len as u64, to)
    }
}

/// The seek of a sink written in order, at position `pos`: `SeekFrom::Current(0)` gives `pos`,
/// any other is refused with the reason.
pub(super) fn position_only(pos: u64, to: SeekFrom) -> io::Result<u64> {
    match to {
        SeekFrom::Current(0) => Ok(pos),
        _ => Err(io::Error::new(
            io::ErrorKind::Unsupported,
            "run.mcap is written in order: only its position can be asked",
        )),
    }
}

impl Drop for DirectFile {
    /// What is still held reaches the OS (as an ordinary file's write buffer would on drop).
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// A new file `name` in a folder of this test process, and that folder (removed after).
    fn new_file(name: &str) -> (std::path::PathBuf, DirectFile) {
        let d = std::env::temp_dir().join(format!("irb6-direct-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(name);
        let f = DirectFile::create(&p).unwrap();
        (p, f)
    }

    fn remove(p: &Path) {
        let _ = std::fs::remove_dir_all(p.parent().unwrap());
    }

    /// `n` bytes of a pattern that differs with `seed` (test data of the file's writers).
    pub(in super::super) fn bytes(n: usize, seed: u8) -> Vec<u8> {
        (0..n)
            .map(|i| (i as u8).wrapping_mul(31).wrapping_add(seed))
            .collect()
    }

    /// Writes of every size (tiny, a chunk, more than the room at once), flushes in between
    /// and at odd lengths: the file holds exactly the bytes written, in order, after each
    /// flush and at the end.
    #[test]
    fn the_file_is_the_bytes_written_whatever_the_writes_and_flushes() {
        let (p, mut f) = new_file("a.bin");
        let mut want = Vec::new();
        let sizes = [1, 31, 4096, 65_536 + 17, 3 * DIRECT_WRITE_BYTES, 5, 200_000];
        for (k, &n) in sizes.iter().enumerate() {
            let b = bytes(n, k as u8);
            f.write_all(&b).unwrap();
            want.extend_from_slice(&b);
            assert_eq!(f.stream_position().unwrap(), want.len() as u64);
            if k % 2 == 1 {
                f.flush().unwrap();
                assert_eq!(std::fs::read(&p).unwrap(), want, "after write {k}");
            }
        }
        drop(f);
        assert_eq!(std::fs::read(&p).unwrap(), want);
        remove(&p);
    }

    /// Between flushes the file grows by whole blocks only, and a seek other than asking the
    /// position is refused with its reason.
    #[test]
    fn whole_blocks_reach_the_file_and_only_the_position_can_be_asked() {
        let (p, mut f) = new_file("b.bin");
        f.write_all(&bytes(DIRECT_WRITE_BYTES + 1000, 3)).unwrap();
        let on_disk = std::fs::metadata(&p).unwrap().len();
        assert_eq!(on_disk % BLOCK as u64, 0);
        assert_eq!(on_disk, (DIRECT_WRITE_BYTES + 1000) as u64 / 4096 * 4096);
        let e = f.seek(SeekFrom::Start(0)).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::Unsupported);
        assert!(e.to_string().contains("only its position"));
        remove(&p);
    }

    /// Without `O_DIRECT` (as where it is refused) the same bytes reach the file.
    #[test]
    fn without_direct_writes_the_file_is_the_same() {
        let (p, mut f) = new_file("c.bin");
        f.direct = None;
        let b = bytes(2 * DIRECT_WRITE_BYTES + 12_345, 9);
        for part in b.chunks(70_000) {
            f.write_all(part).unwrap();
        }
        f.flush().unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b);
        remove(&p);
    }

    /// Whole aligned blocks written from where they are, mixed with ordinary writes and
    /// flushes (after which nothing aligned is taken directly until the buffer is empty):
    /// the file is the bytes written, in order.
    #[test]
    fn writes_from_aligned_memory_give_the_same_file() {
        let (p, mut f) = new_file("d.bin");
        let mut raw = vec![0u8; 4 * BLOCK + BLOCK];
        let at = raw.as_ptr().align_offset(BLOCK);
        let mut want = Vec::new();
        for k in 0..6u8 {
            let block = &mut raw[at..at + 4 * BLOCK];
            block.copy_from_slice(&bytes(4 * BLOCK, k));
            f.write_from(&raw[at..at + 4 * BLOCK]).unwrap();
            want.extend_from_slice(&raw[at..at + 4 * BLOCK]);
            if k == 2 {
                let odd = bytes(777, 40);
                f.write_from(&odd).unwrap(); // not whole blocks: through the buffer
                want.extend_from_slice(&odd);
                f.flush().unwrap();
                assert_eq!(std::fs::read(&p).unwrap(), want);
            }
            assert_eq!(f.stream_position().unwrap(), want.len() as u64);
        }
        drop(f);
        assert_eq!(std::fs::read(&p).unwrap(), want);
        remove(&p);
    }
}
