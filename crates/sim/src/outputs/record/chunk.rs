//! The open chunk of `run.mcap` (the MCAP spec's Chunk record, op 0x06) and the record
//! serialisation shared with [`super::mcap_file`].
//!
//! A message costs one 31-byte header write and its payload, encoded straight into a reused
//! buffer (or copied there once), plus one entry in its channel's reused message index. When
//! the file closes the chunk, the whole chunk is compressed in **one** call (lz4 frame or zstd
//! level 1, or stored as it is), written as one Chunk record followed by one MessageIndex
//! record (op 0x07) per channel with messages in it, and its Chunk Index record (op 0x08) is
//! appended to the summary's bytes. Every buffer is reused from chunk to chunk, so closing a
//! chunk allocates nothing (but when the summary's bytes outgrow their room). The bytes are
//! those the `mcap` crate 0.26 writes for the same calls when uncompressed (`tests` in
//! [`super::mcap_file`] compares them).

use std::io::{self, Write};

/// How the chunks of `run.mcap` are compressed (`RecordConfig::compression`). Any MCAP
/// reader (Foxglove, PyPI `mcap`, the `mcap` crate) reads all three; the messages are the
/// same. Chunks close by their uncompressed size only, never by time, so the file's bytes
/// depend only on the run. Each chunk is compressed in one call when it closes
/// ([`super::chunk`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ChunkCompression {
    /// Uncompressed chunks (the default): the cheapest to write, the largest files.
    #[default]
    None,
    /// An lz4 frame per chunk (level 0, no block checksums).
    Lz4,
    /// A zstd frame per chunk (level 1).
    Zstd,
}

impl ChunkCompression {
    /// The name MCAP gives it in a chunk record (`""` = uncompressed).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::None => "",
            Self::Lz4 => "lz4",
            Self::Zstd => "zstd",
        }
    }
}

/// Opcodes of the MCAP records written (<https://mcap.dev/spec>).
pub(super) mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const ATTACHMENT: u8 = 0x09;
    pub const ATTACHMENT_INDEX: u8 = 0x0A;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// Appends a little-endian `u16`, `u32` or `u64` (the spec's integers).
pub(super) fn put<const N: usize>(b: &mut Vec<u8>, le: [u8; N]) {
    b.extend_from_slice(&le);
}

/// Appends a spec `String`: `u32` byte length, UTF-8 bytes.
pub(super) fn put_str(b: &mut Vec<u8>, s: &str) {
    put(b, (s.len() as u32).to_le_bytes());
    b.extend_from_slice(s.as_bytes());
}

/// Appends a `Map<String, String>`: `u32` byte length of the entries, then key, value, …
pub(super) fn put_str_map(b: &mut Vec<u8>, m: &std::collections::BTreeMap<String, String>) {
    let len: usize = m.iter().map(|(k, v)| 8 + k.len() + v.len()).sum();
    put(b, (len as u32).to_le_bytes());
    for (k, v) in m {
        put_str(b, k);
        put_str(b, v);
    }
}

/// Appends a `Map<uint16, uint64>` (channel id → count or offset).
pub(super) fn put_u16_u64_map(b: &mut Vec<u8>, m: &[(u16, u64)]) {
    put(b, ((m.len() * 10) as u32).to_le_bytes());
    for &(k, v) in m {
        put(b, k.to_le_bytes());
        put(b, v.to_le_bytes());
    }
}

/// Appends a whole record: opcode, `u64` length, then what `body` appends.
pub(super) fn put_record(b: &mut Vec<u8>, opcode: u8, body: impl FnOnce(&mut Vec<u8>)) {
    b.push(opcode);
    let at = b.len();
    b.extend_from_slice(&[0; 8]);
    body(b);
    let len = (b.len() - at - 8) as u64;
    b[at..at + 8].copy_from_slice(&len.to_le_bytes());
}

/// Where the file's bytes go: the sink, the position in the file and the running CRC-32 of
/// the section being written (the data section, then the summary).
pub(super) struct Out<W: Write> {
    pub(super) w: W,
    pub(super) pos: u64,
    pub(super) crc: crc32fast::Hasher,
}

impl<W: Write> Out<W> {
    /// Writes `bytes` and adds them to the position and the CRC.
    pub(super) fn put(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.w.write_all(bytes)?;
        self.pos += bytes.len() as u64;
        self.crc.update(bytes);
        Ok(())
    }

    /// Writes `bytes` whose CRC `hashed` already has (hashed once, not twice).
    pub(super) fn put_hashed(
        &mut self,
        bytes: &[u8],
        hashed: &crc32fast::Hasher,
    ) -> io::Result<()> {
        self.w.write_all(bytes)?;
        self.pos += bytes.len() as u64;
        self.crc.combine(hashed);
        Ok(())
    }

    /// The CRC of what was written since the last call (or the start); starts a new one.
    pub(super) fn take_crc(&mut self) -> u32 {
        std::mem::take(&mut self.crc).finalize()
    }
}

/// The open chunk: its records (uncompressed), time bounds and per-channel message indexes,
/// all in buffers reused from chunk to chunk.
pub(super) struct ChunkBuf {
    /// the chunk's records, uncompressed: `records[..used]` (the bytes past `used` are
    /// initialised scratch kept from earlier chunks, so a message is encoded straight into
    /// place with no copy and no clearing)
    records: Vec<u8>,
    used: usize,
    /// a chunk is open (a record was added since the last [`ChunkBuf::finish`])
    open: bool,
    bounds: Option<(u64, u64)>,
    /// per channel id: (log time, offset in `records`) of each message of this chunk
    index: Vec<Vec<(u64, u64)>>,
    compression: ChunkCompression,
    zstd: Option<zstd::bulk::Compressor<'static>>,
    /// the compressed chunk, and the records written after the chunk's data
    zbuf: Vec<u8>,
    tail: Vec<u8>,
    /// the Chunk record's header, and the MessageIndex offsets of the chunk being closed
    head: Vec<u8>,
    offsets: Vec<(u16, u64)>,
}

impl ChunkBuf {
    /// An empty chunk buffer for chunks of about `size_bytes` (uncompressed).
    pub(super) fn new(size_bytes: u64, compression: ChunkCompression) -> io::Result<Self> {
        let cap = usize::try_from(size_bytes).unwrap_or(1 << 20).min(1 << 26) + 4096;
        let zstd = match compression {
            ChunkCompression::Zstd => Some(zstd::bulk::Compressor::new(1)?),
            _ => None,
        };
        Ok(Self {
            records: Vec::with_capacity(cap),
            used: 0,
            open: false,
            bounds: None,
            index: Vec::new(),
            compression,
            zstd,
            zbuf: Vec::new(),
            tail: Vec::with_capacity(1024),
            head: Vec::with_capacity(64),
            offsets: Vec::with_capacity(16),
        })
    }

    /// Whether a chunk is open.
    pub(super) const fn is_open(&self) -> bool {
        self.open
    }

    /// Size of the open chunk's records, bytes (uncompressed).
    pub(super) const fn len(&self) -> u64 {
        self.used as u64
    }

    /// The open chunk's records.
    fn bytes(&self) -> &[u8] {
        &self.records[..self.used]
    }

    /// Makes `records[used..used + n]` writable: grows the initialised scratch (at most to
    /// the reserved capacity at once, so only the first chunk of a file pays for clearing).
    #[inline]
    fn room(&mut self, n: usize) -> &mut [u8] {
        let end = self.used + n;
        if self.records.len() < end {
            self.records.resize(end.max(self.records.capacity()), 0);
        }
        &mut self.records[self.used..end]
    }

    /// Appends a non-message record (a schema, a channel) to the chunk, opening it.
    pub(super) fn record(&mut self, opcode: u8, body: impl FnOnce(&mut Vec<u8>)) {
        self.open = true;
        self.records.truncate(self.used);
        put_record(&mut self.records, opcode, body);
        self.used = self.records.len();
    }

    /// Appends a Message record whose payload `encode` writes straight into the chunk (into
    /// a slice of `max_len` bytes; it returns the bytes it wrote, at most `max_len`), and
    /// indexes it: the payload is never copied.
    #[inline]
    pub(super) fn message_with(
        &mut self,
        h: &mcap::records::MessageHeader,
        max_len: usize,
        encode: impl FnOnce(&mut [u8]) -> usize,
    ) {
        self.open = true;
        let t = h.log_time;
        self.bounds = Some(self.bounds.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
        let ch = usize::from(h.channel_id);
        if self.index.len() <= ch {
            self.index.resize_with(ch + 1, Vec::new);
        }
        self.index[ch].push((t, self.used as u64));
        let b = self.room(31 + max_len);
        let (head, body) = b.split_at_mut(31);
        let n = encode(body);
        debug_assert!(n <= max_len, "an encoder wrote {n} bytes into {max_len}");
        let n = n.min(max_len);
        head[0] = op::MESSAGE;
        head[1..9].copy_from_slice(&(22 + n as u64).to_le_bytes());
        head[9..11].copy_from_slice(&h.channel_id.to_le_bytes());
        head[11..15].copy_from_slice(&h.sequence.to_le_bytes());
        head[15..23].copy_from_slice(&h.log_time.to_le_bytes());
        head[23..31].copy_from_slice(&h.publish_time.to_le_bytes());
        self.used += 31 + n;
    }

    /// Compresses the chunk's records in one call (or not at all): the chunk's data.
    fn compress(&mut self) -> io::Result<()> {
        self.zbuf.clear();
        match self.compression {
            ChunkCompression::None => {}
            ChunkCompression::Zstd => {
                let bound = zstd::zstd_safe::compress_bound(self.used);
                self.zbuf.reserve(bound);
                if let Some(z) = &mut self.zstd {
                    z.compress_to_buffer(&self.records[..self.used], &mut self.zbuf)?;
                }
            }
            ChunkCompression::Lz4 => {
                let mut enc = lz4::EncoderBuilder::new()
                    .level(0)
                    .block_checksum(lz4::liblz4::BlockChecksum::NoBlockChecksum)
                    .build(std::mem::take(&mut self.zbuf))?;
                enc.write_all(self.bytes())?;
                let (buf, r) = enc.finish();
                self.zbuf = buf;
                r?;
            }
        }
        Ok(())
    }

    /// Writes the open chunk to `out` (the Chunk record, then its MessageIndex records by
    /// channel id), appends its Chunk Index record to `index_records` (the summary's) and
    /// empties the buffers for the next chunk.
    pub(super) fn finish<W: Write>(
        &mut self,
        out: &mut Out<W>,
        index_records: &mut Vec<u8>,
    ) -> io::Result<()> {
        self.compress()?;
        let uncompressed_size = self.used as u64;
        let mut hashed = crc32fast::Hasher::new();
        hashed.update(self.bytes());
        let uncompressed_crc = hashed.clone().finalize();
        let data = if self.compression == ChunkCompression::None {
            &self.records[..self.used]
        } else {
            &self.zbuf
        };
        let name = self.compression.name();
        let (start, end) = self.bounds.unwrap_or((0, 0));
        let head = &mut self.head;
        head.clear();
        head.push(op::CHUNK);
        let record_len = 8 + 8 + 8 + 4 + 4 + name.len() as u64 + 8 + data.len() as u64;
        put(head, record_len.to_le_bytes());
        put(head, start.to_le_bytes());
        put(head, end.to_le_bytes());
        put(head, uncompressed_size.to_le_bytes());
        put(head, uncompressed_crc.to_le_bytes());
        put_str(head, name);
        put(head, (data.len() as u64).to_le_bytes());
        let chunk_start_offset = out.pos;
        out.put(head)?;
        if self.compression == ChunkCompression::None {
            out.put_hashed(data, &hashed)?; // the data section's CRC of the same bytes
        } else {
            out.put(data)?;
        }
        let compressed_size = data.len() as u64;
        let chunk_length = out.pos - chunk_start_offset;
        // the message indexes, one record per channel with messages, by channel id
        self.tail.clear();
        self.offsets.clear();
        for (ch, entries) in self.index.iter_mut().enumerate() {
            if entries.is_empty() {
                continue;
            }
            self.offsets
                .push((ch as u16, out.pos + self.tail.len() as u64));
            put_record(&mut self.tail, op::MESSAGE_INDEX, |b| {
                put(b, (ch as u16).to_le_bytes());
                put(b, ((entries.len() * 16) as u32).to_le_bytes());
                for &(t, off) in entries.iter() {
                    put(b, t.to_le_bytes());
                    put(b, off.to_le_bytes());
                }
            });
            entries.clear();
        }
        out.put(&self.tail)?;
        put_record(index_records, op::CHUNK_INDEX, |b| {
            put(b, start.to_le_bytes());
            put(b, end.to_le_bytes());
            put(b, chunk_start_offset.to_le_bytes());
            put(b, chunk_length.to_le_bytes());
            put_u16_u64_map(b, &self.offsets);
            put(b, (self.tail.len() as u64).to_le_bytes());
            put_str(b, name);
            put(b, compressed_size.to_le_bytes());
            put(b, uncompressed_size.to_le_bytes());
        });
        self.used = 0;
        self.open = false;
        self.bounds = None;
        Ok(())
    }
}
