//! The MCAP file writer of both recording profiles (<https://mcap.dev/spec>): magic, header,
//! schemas and channels (inside the chunks, repeated in the summary), messages in chunks
//! ([`super::chunk`]), attachments, metadata, then at [`McapFile::finish`] the data end, the
//! summary (schemas, channels, statistics, chunk, attachment and metadata indexes), the
//! summary offsets, the footer and the closing magic, with every CRC the spec defines.
//!
//! It has the calls of the `mcap` crate's `Writer` that the recorders use (same names, same
//! errors, same deduplication of schemas and channels) and, for uncompressed chunks, writes
//! the same bytes; what it saves is the per-message cost: a message is one header write and
//! its payload encoded straight into the open chunk, or copied there once (no per-field
//! serialiser, no per-write CRC, no seek-back),
//! and a chunk is compressed in one call. Chunks close by their uncompressed size only.

use std::collections::BTreeMap;
use std::io::{self, BufWriter, Seek, Write};

use mcap::records::MessageHeader;
use mcap::{McapError, McapResult};

use super::chunk::ChunkCompression;
use super::chunk::{ChunkBuf, Out, op, put, put_record, put_str, put_str_map};

/// Where a recording goes: a file, or (fault injection, `Recorder::start_with_sink`) any
/// seekable writer.
pub trait Sink: Write + Seek + Send {}
impl<T: Write + Seek + Send> Sink for T {}

/// Room reserved for the summary's Chunk Index records, bytes: ≈ 1 000 chunk indexes (a
/// 64 MB file of the default 64 KiB chunks) before the first reallocation.
const CHUNK_INDEX_ROOM: usize = 128 * 1024;

/// The file's opening and closing magic.
const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// How a file is written: chunk size, compression, header profile and library.
#[derive(Debug, Clone)]
pub(super) struct WriteOptions {
    chunk_size_bytes: u64,
    compression: ChunkCompression,
    profile: String,
    library: String,
}

impl WriteOptions {
    /// Chunks of `chunk_size_bytes` (uncompressed), compressed with `compression`; profile
    /// empty; library `irb6 sim <version>`.
    pub(super) fn new(chunk_size_bytes: u64, compression: ChunkCompression) -> Self {
        Self {
            chunk_size_bytes,
            compression,
            profile: String::new(),
            library: format!("irb6 sim {}", env!("CARGO_PKG_VERSION")),
        }
    }

    /// The header's profile (`ros2`, or empty).
    pub(super) fn profile(mut self, profile: &str) -> Self {
        profile.clone_into(&mut self.profile);
        self
    }

    /// Writes the magic and the header into `w` and returns the writer.
    ///
    /// # Errors
    /// [`McapError::Io`] if they cannot be written.
    pub(super) fn create(self, w: BufWriter<Box<dyn Sink>>) -> McapResult<McapFile> {
        McapFile::new(w, self)
    }
}

/// A schema or channel as added (the id is its index + 1).
#[derive(PartialEq, Eq)]
struct SchemaRec {
    name: String,
    encoding: String,
    data: Vec<u8>,
}

#[derive(PartialEq, Eq)]
struct ChannelRec {
    schema_id: u16,
    topic: String,
    encoding: String,
    metadata: BTreeMap<String, String>,
}

/// The summary's attachment index entry (op 0x0A).
struct AttachmentIndex {
    offset: u64,
    length: u64,
    log_time: u64,
    create_time: u64,
    data_size: u64,
    name: String,
    media_type: String,
}

/// Writes one MCAP file (module docs).
pub(super) struct McapFile {
    out: Out<BufWriter<Box<dyn Sink>>>,
    chunk: ChunkBuf,
    opts: WriteOptions,
    schemas: Vec<SchemaRec>,
    channels: Vec<ChannelRec>,
    /// the summary's Chunk Index records, one per written chunk (reserved for
    /// [`CHUNK_INDEX_ROOM`] bytes: a chunk closes without allocating until then), and their
    /// number
    chunk_index_records: Vec<u8>,
    chunks: u32,
    attachment_indexes: Vec<AttachmentIndex>,
    /// (offset, length, name) of each metadata record
    metadata_indexes: Vec<(u64, u64, String)>,
    /// smallest and largest log time of all messages
    bounds: Option<(u64, u64)>,
    /// messages per channel id
    counts: Vec<u64>,
    /// a write failed: every later call fails ([`McapError::AttemptedWriteAfterFailure`])
    failed: bool,
    finished: bool,
}

impl McapFile {
    fn new(w: BufWriter<Box<dyn Sink>>, opts: WriteOptions) -> McapResult<Self> {
        let mut w = w;
        let pos = w.stream_position()?;
        let chunk = ChunkBuf::new(opts.chunk_size_bytes, opts.compression)?;
        let mut f = Self {
            out: Out {
                w,
                pos,
                crc: crc32fast::Hasher::new(),
            },
            chunk,
            opts,
            schemas: Vec::new(),
            channels: Vec::new(),
            chunk_index_records: Vec::with_capacity(CHUNK_INDEX_ROOM),
            chunks: 0,
            attachment_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            bounds: None,
            counts: Vec::new(),
            failed: false,
            finished: false,
        };
        let mut b = MAGIC.to_vec();
        put_record(&mut b, op::HEADER, |b| {
            put_str(b, &f.opts.profile);
            put_str(b, &f.opts.library);
        });
        f.io(|f| f.out.put(&b))?;
        Ok(f)
    }

    /// Runs a write; an I/O error marks the file failed.
    fn io<T>(&mut self, op: impl FnOnce(&mut Self) -> io::Result<T>) -> McapResult<T> {
        if self.failed || self.finished {
            return Err(McapError::AttemptedWriteAfterFailure);
        }
        op(self).map_err(|e| {
            self.failed = true;
            McapError::Io(e)
        })
    }

    /// Writes the open chunk, if any.
    fn close_chunk(&mut self) -> io::Result<()> {
        if self.chunk.is_open() {
            self.chunk
                .finish(&mut self.out, &mut self.chunk_index_records)?;
            self.chunks += 1;
        }
        Ok(())
    }

    /// Adds a schema (into the open chunk) and returns its id; the same content again returns
    /// the first id.
    ///
    /// # Errors
    /// [`McapError::TooManySchemas`]; a failed earlier write.
    pub(super) fn add_schema(
        &mut self,
        name: &str,
        encoding: &str,
        data: &[u8],
    ) -> McapResult<u16> {
        let rec = SchemaRec {
            name: name.to_owned(),
            encoding: encoding.to_owned(),
            data: data.to_vec(),
        };
        if let Some(i) = self.schemas.iter().position(|s| *s == rec) {
            return Ok(i as u16 + 1);
        }
        let id = u16::try_from(self.schemas.len() + 1).map_err(|_| McapError::TooManySchemas)?;
        self.io(|f| {
            f.chunk.record(op::SCHEMA, |b| put_schema(b, id, &rec));
            f.schemas.push(rec);
            Ok(id)
        })
    }

    /// Adds a channel (into the open chunk) and returns its id; the same content again returns
    /// the first id.
    ///
    /// # Errors
    /// [`McapError::UnknownSchema`] for a schema id not added (0 = no schema);
    /// [`McapError::TooManyChannels`]; a failed earlier write.
    pub(super) fn add_channel(
        &mut self,
        schema_id: u16,
        topic: &str,
        encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> McapResult<u16> {
        let rec = ChannelRec {
            schema_id,
            topic: topic.to_owned(),
            encoding: encoding.to_owned(),
            metadata: metadata.clone(),
        };
        if let Some(i) = self.channels.iter().position(|c| *c == rec) {
            return Ok(i as u16 + 1);
        }
        if usize::from(schema_id) > self.schemas.len() {
            return Err(McapError::UnknownSchema(topic.to_owned(), schema_id));
        }
        let id = u16::try_from(self.channels.len() + 1).map_err(|_| McapError::TooManyChannels)?;
        self.io(|f| {
            f.chunk.record(op::CHANNEL, |b| put_channel(b, id, &rec));
            f.channels.push(rec);
            Ok(id)
        })
    }

    /// Writes a message on an added channel into the open chunk; the chunk is written first
    /// once it holds more than the chunk size.
    ///
    /// # Errors
    /// [`McapError::UnknownChannel`]; an I/O error writing a full chunk; a failed earlier
    /// write.
    #[inline]
    pub(super) fn write_to_known_channel(
        &mut self,
        h: &MessageHeader,
        data: &[u8],
    ) -> McapResult<()> {
        self.write_encoded(h, data.len(), |b| {
            b.copy_from_slice(data);
            data.len()
        })
    }

    /// As [`Self::write_to_known_channel`], with the payload encoded by `encode` straight into
    /// the chunk: it gets `max_len` bytes and returns how many it wrote (no copy).
    ///
    /// # Errors
    /// As [`Self::write_to_known_channel`].
    #[inline]
    pub(super) fn write_encoded(
        &mut self,
        h: &MessageHeader,
        max_len: usize,
        encode: impl FnOnce(&mut [u8]) -> usize,
    ) -> McapResult<()> {
        let ch = usize::from(h.channel_id);
        if ch == 0 || ch > self.channels.len() {
            return Err(McapError::UnknownChannel(h.sequence, h.channel_id));
        }
        if self.failed || self.finished {
            return Err(McapError::AttemptedWriteAfterFailure);
        }
        let t = h.log_time;
        self.bounds = Some(self.bounds.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
        if self.counts.len() <= ch {
            self.counts.resize(ch + 1, 0);
        }
        self.counts[ch] += 1;
        if self.chunk.is_open() && self.chunk.len() > self.opts.chunk_size_bytes {
            self.io(Self::close_chunk)?;
        }
        self.chunk.message_with(h, max_len, encode);
        Ok(())
    }

    /// Writes an attachment (after the open chunk, which it closes).
    ///
    /// # Errors
    /// An I/O error; a failed earlier write.
    pub(super) fn attach(&mut self, a: &mcap::Attachment<'_>) -> McapResult<()> {
        self.io(|f| {
            f.close_chunk()?;
            let mut b = Vec::with_capacity(a.data.len() + 64);
            put_record(&mut b, op::ATTACHMENT, |b| {
                put(b, a.log_time.to_le_bytes());
                put(b, a.create_time.to_le_bytes());
                put_str(b, &a.name);
                put_str(b, &a.media_type);
                put(b, (a.data.len() as u64).to_le_bytes());
                b.extend_from_slice(&a.data);
                let crc = crc32fast::hash(&b[9..]);
                put(b, crc.to_le_bytes());
            });
            f.attachment_indexes.push(AttachmentIndex {
                offset: f.out.pos,
                length: b.len() as u64,
                log_time: a.log_time,
                create_time: a.create_time,
                data_size: a.data.len() as u64,
                name: a.name.clone(),
                media_type: a.media_type.clone(),
            });
            f.out.put(&b)
        })
    }

    /// Writes a metadata record (after the open chunk, which it closes).
    ///
    /// # Errors
    /// An I/O error; a failed earlier write.
    pub(super) fn write_metadata(&mut self, m: &mcap::records::Metadata) -> McapResult<()> {
        self.io(|f| {
            f.close_chunk()?;
            let mut b = Vec::new();
            put_record(&mut b, op::METADATA, |b| {
                put_str(b, &m.name);
                put_str_map(b, &m.metadata);
            });
            let index = (f.out.pos, b.len() as u64, m.name.clone());
            f.metadata_indexes.push(index);
            f.out.put(&b)
        })
    }

    /// Writes the open chunk and flushes the file to the OS: everything written so far is
    /// readable by a streaming reader.
    ///
    /// # Errors
    /// An I/O error; a failed earlier write.
    pub(super) fn flush(&mut self) -> McapResult<()> {
        self.io(|f| {
            f.close_chunk()?;
            f.out.w.flush()
        })
    }

    /// Writes the open chunk, the data end, the summary, the footer and the closing magic,
    /// and flushes. Later calls fail.
    ///
    /// # Errors
    /// An I/O error; a failed earlier write.
    pub(super) fn finish(&mut self) -> McapResult<()> {
        self.io(|f| {
            f.close_chunk()?;
            let data_crc = f.out.take_crc();
            let mut b = Vec::new();
            put_record(&mut b, op::DATA_END, |b| put(b, data_crc.to_le_bytes()));
            f.out.put(&b)?;
            f.summary()
        })?;
        self.finished = true;
        Ok(())
    }

    /// The summary section (the groups, their offsets), the footer and the magic.
    fn summary(&mut self) -> io::Result<()> {
        let start = self.out.pos;
        self.out.take_crc();
        let mut b = Vec::new();
        let mut offsets: Vec<(u8, usize, usize)> = Vec::new();
        let mut group = |b: &mut Vec<u8>, opcode: u8, fill: &dyn Fn(&mut Vec<u8>)| {
            let at = b.len();
            fill(b);
            if b.len() > at {
                offsets.push((opcode, at, b.len() - at));
            }
        };
        group(&mut b, op::SCHEMA, &|b| {
            for (i, s) in self.schemas.iter().enumerate() {
                put_record(b, op::SCHEMA, |b| put_schema(b, i as u16 + 1, s));
            }
        });
        group(&mut b, op::CHANNEL, &|b| {
            for (i, c) in self.channels.iter().enumerate() {
                put_record(b, op::CHANNEL, |b| put_channel(b, i as u16 + 1, c));
            }
        });
        group(&mut b, op::STATISTICS, &|b| self.put_statistics(b));
        group(&mut b, op::CHUNK_INDEX, &|b| {
            b.extend_from_slice(&self.chunk_index_records);
        });
        group(&mut b, op::ATTACHMENT_INDEX, &|b| {
            for a in &self.attachment_indexes {
                put_attachment_index(b, a);
            }
        });
        group(&mut b, op::METADATA_INDEX, &|b| {
            for (offset, length, name) in &self.metadata_indexes {
                put_record(b, op::METADATA_INDEX, |b| {
                    put(b, offset.to_le_bytes());
                    put(b, length.to_le_bytes());
                    put_str(b, name);
                });
            }
        });
        let offsets_start = start + b.len() as u64;
        for (opcode, at, len) in offsets {
            put_record(&mut b, op::SUMMARY_OFFSET, |b| {
                b.push(opcode);
                put(b, (start + at as u64).to_le_bytes());
                put(b, (len as u64).to_le_bytes());
            });
        }
        b.push(op::FOOTER);
        put(&mut b, 20u64.to_le_bytes());
        put(&mut b, start.to_le_bytes());
        put(&mut b, offsets_start.to_le_bytes());
        self.out.put(&b)?;
        let crc = self.out.take_crc();
        self.out.put(&crc.to_le_bytes())?;
        self.out.put(MAGIC)?;
        self.out.w.flush()
    }

    fn put_statistics(&self, b: &mut Vec<u8>) {
        let (start, end) = self.bounds.unwrap_or((0, 0));
        let counts: Vec<(u16, u64)> = (self.counts.iter().enumerate())
            .filter(|&(_, &n)| n > 0)
            .map(|(ch, &n)| (ch as u16, n))
            .collect();
        put_record(b, op::STATISTICS, |b| {
            put(b, self.counts.iter().sum::<u64>().to_le_bytes());
            put(b, (self.schemas.len() as u16).to_le_bytes());
            put(b, (self.channels.len() as u32).to_le_bytes());
            put(b, (self.attachment_indexes.len() as u32).to_le_bytes());
            put(b, (self.metadata_indexes.len() as u32).to_le_bytes());
            put(b, self.chunks.to_le_bytes());
            put(b, start.to_le_bytes());
            put(b, end.to_le_bytes());
            super::chunk::put_u16_u64_map(b, &counts);
        });
    }
}

impl Drop for McapFile {
    /// As the `mcap` crate's writer: a file dropped unfinished is finished (errors ignored).
    fn drop(&mut self) {
        if !self.finished && !self.failed {
            let _ = self.finish();
        }
    }
}

fn put_schema(b: &mut Vec<u8>, id: u16, s: &SchemaRec) {
    put(b, id.to_le_bytes());
    put_str(b, &s.name);
    put_str(b, &s.encoding);
    put(b, (s.data.len() as u32).to_le_bytes());
    b.extend_from_slice(&s.data);
}

fn put_channel(b: &mut Vec<u8>, id: u16, c: &ChannelRec) {
    put(b, id.to_le_bytes());
    put(b, c.schema_id.to_le_bytes());
    put_str(b, &c.topic);
    put_str(b, &c.encoding);
    put_str_map(b, &c.metadata);
}

fn put_attachment_index(b: &mut Vec<u8>, a: &AttachmentIndex) {
    put_record(b, op::ATTACHMENT_INDEX, |b| {
        put(b, a.offset.to_le_bytes());
        put(b, a.length.to_le_bytes());
        put(b, a.log_time.to_le_bytes());
        put(b, a.create_time.to_le_bytes());
        put(b, a.data_size.to_le_bytes());
        put_str(b, &a.name);
        put_str(b, &a.media_type);
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::borrow::Cow;

    /// The same calls on this writer and on the `mcap` crate's `Writer` (`ops` gets either
    /// through the closure's `W`).
    trait Calls {
        fn schema(&mut self, name: &str, data: &[u8]) -> u16;
        fn channel(&mut self, schema: u16, topic: &str, md: &BTreeMap<String, String>) -> u16;
        fn message(&mut self, ch: u16, seq: u32, t: u64, data: &[u8]);
        fn attachment(&mut self, name: &str, data: &[u8]);
        fn metadata(&mut self, name: &str, md: &BTreeMap<String, String>);
        fn sync(&mut self);
        fn end(&mut self);
    }

    /// The same methods on both writers (their calls have the same names and arguments).
    macro_rules! calls {
        ($t:ty) => {
            impl Calls for $t {
                fn schema(&mut self, name: &str, data: &[u8]) -> u16 {
                    self.add_schema(name, "protobuf", data).unwrap()
                }
                fn channel(
                    &mut self,
                    schema: u16,
                    topic: &str,
                    md: &BTreeMap<String, String>,
                ) -> u16 {
                    self.add_channel(schema, topic, "protobuf", md).unwrap()
                }
                fn message(&mut self, ch: u16, seq: u32, t: u64, data: &[u8]) {
                    let h = header(ch, seq, t);
                    self.write_to_known_channel(&h, data).unwrap();
                }
                fn attachment(&mut self, name: &str, data: &[u8]) {
                    self.attach(&attachment(name, data)).unwrap();
                }
                fn metadata(&mut self, name: &str, md: &BTreeMap<String, String>) {
                    self.write_metadata(&metadata(name, md)).unwrap();
                }
                fn sync(&mut self) {
                    self.flush().unwrap();
                }
                fn end(&mut self) {
                    let _ = self.finish().unwrap();
                }
            }
        };
    }

    type Crate = mcap::Writer<BufWriter<Box<dyn Sink>>>;
    calls!(McapFile);
    calls!(Crate);

    const fn header(channel_id: u16, sequence: u32, t: u64) -> MessageHeader {
        MessageHeader {
            channel_id,
            sequence,
            log_time: t,
            publish_time: t + 7,
        }
    }

    fn attachment<'a>(name: &str, data: &'a [u8]) -> mcap::Attachment<'a> {
        mcap::Attachment {
            log_time: 3,
            create_time: 4,
            name: name.to_owned(),
            media_type: "application/xml".to_owned(),
            data: Cow::Borrowed(data),
        }
    }

    fn metadata(name: &str, md: &BTreeMap<String, String>) -> mcap::records::Metadata {
        mcap::records::Metadata {
            name: name.to_owned(),
            metadata: md.clone(),
        }
    }

    /// Schemas (one twice), channels (one twice), an attachment, metadata, messages of three
    /// sizes on four channels over many 1 KiB chunks, a flush mid-chunk, a late channel.
    fn ops(w: &mut impl Calls) {
        let md: BTreeMap<String, String> = [("variant_label".to_owned(), "a b".to_owned())].into();
        let s1 = w.schema("irb6.State", b"descriptor one");
        let s2 = w.schema("irb6.Wrench", b"descriptor two");
        assert_eq!(w.schema("irb6.State", b"descriptor one"), s1);
        let c1 = w.channel(s1, "/irb6/v0/state", &md);
        let c2 = w.channel(s2, "/irb6/v0/wrench", &BTreeMap::new());
        assert_eq!(w.channel(s1, "/irb6/v0/state", &md), c1);
        w.attachment("robot.urdf", b"<robot name=\"irb6\"/>");
        w.metadata("irb6_run", &md);
        let c3 = w.channel(0, "/untyped", &BTreeMap::new());
        for i in 0..400u32 {
            let t = u64::from(i) * 1_000_000;
            w.message(c1, i, t, &vec![i as u8; 60 + (i as usize % 7) * 30]);
            w.message(c2, i, t, &[1, 2, 3, i as u8]);
            if i % 9 == 0 {
                w.message(c3, i / 9, t, b"");
            }
            if i == 150 {
                w.sync();
                let c4 = w.channel(s2, "/irb6/v1/wrench", &md);
                w.message(c4, 0, t, b"late");
            }
        }
        w.metadata("irb6_recording", &BTreeMap::new());
        w.end();
    }

    fn file(name: &str) -> (std::path::PathBuf, BufWriter<Box<dyn Sink>>) {
        let p = std::env::temp_dir().join(format!("mcap-file-{name}-{}.mcap", std::process::id()));
        let f = std::fs::File::create(&p).unwrap();
        (p, BufWriter::new(Box::new(f)))
    }

    #[test]
    fn uncompressed_bytes_equal_the_mcap_crates() {
        let (pa, wa) = file("ours");
        let mut ours = WriteOptions::new(1024, ChunkCompression::None)
            .profile("ros2")
            .create(wa)
            .unwrap();
        ops(&mut ours);
        drop(ours);
        let (pb, wb) = file("crate");
        let mut theirs: Crate = mcap::WriteOptions::new()
            .compression(None)
            .chunk_size(Some(1024))
            .profile("ros2")
            .library(format!("irb6 sim {}", env!("CARGO_PKG_VERSION")))
            .create(wb)
            .unwrap();
        ops(&mut theirs);
        drop(theirs);
        let (a, b) = (std::fs::read(&pa).unwrap(), std::fs::read(&pb).unwrap());
        std::fs::remove_file(&pa).ok();
        std::fs::remove_file(&pb).ok();
        assert!(a.len() > 20_000, "{} bytes", a.len());
        let first = a.iter().zip(&b).position(|(x, y)| x != y);
        assert_eq!((a.len(), first), (b.len(), None), "first differing byte");
    }

    #[test]
    fn compressed_files_hold_the_same_messages_and_pass_the_crate_checks() {
        let mut tables = Vec::new();
        for c in [
            ChunkCompression::None,
            ChunkCompression::Lz4,
            ChunkCompression::Zstd,
        ] {
            let (p, w) = file(c.name());
            let mut f = WriteOptions::new(1024, c).create(w).unwrap();
            ops(&mut f);
            drop(f);
            let bytes = std::fs::read(&p).unwrap();
            std::fs::remove_file(&p).ok();
            let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
            assert!(summary.chunk_indexes.len() > 20);
            assert!(
                summary
                    .chunk_indexes
                    .iter()
                    .all(|i| i.compression == c.name())
            );
            // every message through the chunk indexes and message indexes …
            let mut indexed = Vec::new();
            for ci in &summary.chunk_indexes {
                for m in summary.stream_chunk(&bytes, ci).unwrap() {
                    let m = m.unwrap();
                    indexed.push((m.channel.id, m.sequence, m.log_time, m.data.into_owned()));
                }
                if ci.message_index_offsets.is_empty() {
                    continue; // a chunk of schemas and channels only has no message index
                }
                let idx = summary.read_message_indexes(&bytes, ci).unwrap();
                let n: usize = idx.values().map(Vec::len).sum();
                assert_eq!(n, summary.stream_chunk(&bytes, ci).unwrap().count());
            }
            // … and linearly, with the CRCs checked
            let linear: Vec<_> = mcap::MessageStream::new(&bytes)
                .unwrap()
                .map(|m| {
                    let m = m.unwrap();
                    (m.channel.id, m.sequence, m.log_time, m.data.into_owned())
                })
                .collect();
            assert_eq!(linear, indexed);
            let stats = summary.stats.unwrap();
            assert_eq!(stats.message_count, linear.len() as u64);
            tables.push(linear);
        }
        assert_eq!(tables[0].len(), 400 * 2 + 45 + 1);
        assert_eq!(tables[0], tables[1]);
        assert_eq!(tables[0], tables[2]);
    }
}
