//! MCAP recording of a run (`run.mcap` in the output folder), readable by Foxglove and the
//! `mcap` readers (Rust crate, PyPI `mcap`).
//!
//! # File layout
//! - Profile none; uncompressed chunks by default ([`RecordConfig::compression`]: lz4 or
//!   zstd on request), message indexes, chunk indexes, statistics and the
//!   summary section (written by [`Recorder::finish`]).
//! - Schemas: the project's own messages in protobuf (schema encoding `protobuf`, the
//!   `FileDescriptorSet` built from the field list: [`proto`]) — `irb6.State`
//!   ([`state_fields`]), `irb6.Wrench` ([`wrench_fields`]), `irb6.Command`
//!   ([`command_fields`]); Foxglove's messages from the official SDK types
//!   (`foxglove::schemas`: `foxglove.Log`, `foxglove.FrameTransforms`,
//!   `foxglove.SceneUpdate`, `foxglove.JointStates`); and `/robot_description`
//!   (`std_msgs/String` in JSON). No JSON schema has a type array; a non-finite float is a
//!   protobuf `double` like any other.
//! - Channels, per variant `i` of the scenario (channel metadata `variant_label` on the
//!   state, log and wrench channels):
//!   `/irb6/v<i>/state` — one message per controller cycle, every [`StateRecord`] field by its
//!   own name (units in the names: `_s`, `_rad`, `_deg`, `_mm`, `_n`, …; axis arrays
//!   `[x, y, z]`, joint arrays `[q1 … q5]`, Foxglove plots them as `.f_mm[2]`), plus
//!   `variant`, `run_seq` (cycle index over the whole run) and `contact_normal_n` (the
//!   plant's true contact normal force, N); a chapter-4 run leaves out the fields its model
//!   has no counterpart for (joints, LM628 words, PC timing: [`StateFields`], named in the
//!   state channel's metadata `absent_fields`), so a reader gets empty arrays there, not
//!   zero readings; `/irb6/v<i>/wrench` — the JR3 force of every
//!   cycle as scalars (`fz_n`, `fz_ref_n`, …); `/irb6/v<i>/log` — `foxglove.Log` for the
//!   start and end of the variant, mode changes, contact made/lost (per axis; z as the
//!   metrics see it: the detector on and the contact force > 0), the fault bits when they
//!   change and the error that stopped a run, and one line per remote command;
//!   `/irb6/v<i>/commands` (`irb6.Command`, created at the variant's first remote command:
//!   [`crate::command`]) — every command handled, accepted or rejected with its reason;
//!   firmware scenarios also `/irb6/v<i>/tf` (`foxglove.FrameTransforms`, ≈ 30 Hz),
//!   `/irb6/v<i>/joints` (`foxglove.JointStates`, every cycle), `/irb6/v<i>/force` (the
//!   force arrows, ≈ 30 Hz) and `/irb6/v<i>/scene` (`foxglove.SceneUpdate`, ≈ 1 Hz):
//!   [`super::scene3d`]; and once, at time 0, the URDF as the attachment
//!   [`URDF_ATTACHMENT`] and on [`ROBOT_DESCRIPTION_TOPIC`].
//! - Metadata records: `irb6_run` at the start (scenario, title, kind, seed, crate version,
//!   controller period, variant labels, chunk size, queue capacity) and `irb6_recording` at
//!   the end (messages per channel kind, the times the loop had to wait for the writer).
//! - Messages are proto3's canonical encoding ([`proto`]): a single value at its default (0)
//!   is left out and read back as 0 by every decoder.
//! - Log time = publish time = the record's `time_s` in ns (each variant's clock starts near
//!   0, so variants overlay in Foxglove; state times increase strictly; log times never
//!   decrease, events of one cycle share its time).
//!
//! # Off the hot path
//! [`Recorder`] is a [`CycleObserver`]: each cycle copies the [`StateRecord`] (no
//! allocation) into a bounded [`std::sync::mpsc::sync_channel`] of
//! [`RecordConfig::queue_capacity`] entries; a writer thread turns records into protobuf,
//! detects events and writes the MCAP file. If the queue is full the loop **waits** (no
//! message is ever dropped) and counts the waits: [`RecordStats::queue_full_waits`], shown
//! in the run summary (not in the file: it depends on the machine's timing, and the file must be
//! byte-identical for the same scenario and seed).
//!
//! # A killed run
//! A chunk is closed and handed to the OS once its uncompressed size reaches
//! [`RecordConfig::chunk_size_bytes`] (default [`DEFAULT_CHUNK_SIZE_BYTES`] = 64 KiB ≈ 65
//! cycles ≈ 0.3 s simulated of the 4.9 ms firmware cycle: ≈ 1 KB of protobuf per cycle with
//! the state, wrench and joint states). A SIGKILLed run leaves every
//! finished chunk readable by a streaming reader (no summary, no end magic: the reader
//! reports the truncation after the last complete chunk); lost are the open chunk, the
//! 64 KiB write buffer, the file's block buffer (less than [`DIRECT_WRITE_BYTES`] + 4 KiB:
//! `direct.rs`) and the cycles not yet handed to the writer (the loop's batch of at
//! most [`BATCH`] cycles or [`BATCH_SPAN_S`] of controller time, and the queued batches if the
//! writer had fallen behind). (`sim run` records into the run's partial folder,
//! `.<name>.partial-<pid>`, so a killed run's file stays there, never under the final name:
//! `outputs/staging.rs`.)
//!
//! ```
//! let dir = std::env::temp_dir().join(format!("sim-record-doc-{}", std::process::id()));
//! let sc = sim::scenario::Scenario::load("fig4_4").unwrap();
//! let path = dir.join("run.mcap");
//! let mut rec = sim::outputs::record::Recorder::start(&path, &sc, 1, Default::default()).unwrap();
//! let res = sim::experiments::run_observed(&sc, 1, &mut |_| {}, &mut rec).unwrap();
//! let stats = rec.finish().unwrap();
//! assert_eq!(stats.state_messages, res.variants[0].rows.len() as u64);
//! # std::fs::remove_dir_all(&dir).ok();
//! ```
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | [`Recorder`] (the loop's side: copies records into batches), [`RecordConfig`] |
//! | `stats.rs` | [`RecordStats`]: what a finished recording wrote |
//! | `queue.rs` | the loop → writer protocol: messages, batches, the writer thread's loop |
//! | `writer.rs` | the foxglove profile's writer: channels, events, the 3-D channels, the summary; [`RecordStats`] |
//! | `schema.rs` | the state, wrench and command messages (protobuf) and their field lists |
//! | `proto.rs` | protobuf wire helpers and the `FileDescriptorSet` of a field list |
//! | `chan.rs` | a channel and its sequence numbers; SDK schema and encoding helpers |
//! | `direct.rs` | [`DirectFile`]: the file itself, written in whole 4 KiB blocks past the page cache (`O_DIRECT`) where the OS allows it |
//! | `mcap_file.rs` | the MCAP file writer of both profiles: header, schemas, channels, attachments, metadata, summary, footer |
//! | `chunk.rs` | the open chunk (one header write per message, the payload encoded in place, one compressor call per chunk) and the record encoding |
//! | `three_d.rs` | the 3-D channels, the URDF attachment and `/robot_description` |
//! | `decode.rs` | any message of the file back to JSON by its schema (tests, tools) |
//! | `events.rs` | the log lines of both profiles (start, mode, contact, faults, commands, end) |
//! | `ros2/` | the `ros2` profile ([`Profile::Ros2`]): CDR, `.msg` schemas, its writer |
//! | `bus.rs` | the `/irb6/v<i>/bus` channel: the firmware's port accesses (`--record-bus`, `docs/bus-trace.md`) |

use std::path::{Path, PathBuf};
use std::sync::mpsc::{SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use firmware::StateRecord;

use crate::error::SimError;
use crate::experiments::CycleObserver;
use crate::scenario::{Scenario, Variant};

mod bus;
mod chan;
mod chunk;
pub mod decode;
mod direct;
mod events;
mod mcap_file;
pub mod proto;
mod queue;
pub mod ros2;
mod schema;
mod stats;
mod three_d;
mod writer;

pub use bus::{BUS_MESSAGE_ENCODING, BUS_SCHEMA, BUS_SCHEMA_ENCODING, BUS_SCHEMA_NAME, bus_topic};
pub use chan::Sink;
pub use direct::{DIRECT_WRITE_BYTES, DirectFile};
pub use events::TimeBase;
pub use queue::{BATCH, BATCH_SPAN_S, batch_cycles};
use queue::{Batch, Msg, Pool, writer_thread};
pub use schema::{
    COMMAND_SCHEMA_NAME, FORCE_TORQUE, STATE_SCHEMA_NAME, StateAt, StateFields, VEC3,
    WRENCH_SCHEMA_NAME, command_descriptor, command_fields, composite_of, state_descriptor,
    state_fields, wrench_descriptor, wrench_fields, write_command_proto, write_state_proto,
    write_wrench_proto,
};
pub use three_d::{ROBOT_DESCRIPTION_TOPIC, URDF_ATTACHMENT};
pub use writer::{ChunkCompression, RecordStats, time_ns};
use writer::{Level, Writer, out_err};

/// Default uncompressed chunk size, bytes (see the module docs, "A killed run").
pub const DEFAULT_CHUNK_SIZE_BYTES: u64 = 64 * 1024;
/// Default queue capacity, records (≈ 20 s of 4.9 ms cycles).
pub const DEFAULT_QUEUE_CAPACITY: usize = 4096;
/// Recorder settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordConfig {
    /// Target uncompressed chunk size, bytes (≥ 1024).
    pub chunk_size_bytes: u64,
    /// Capacity of the loop → writer queue, records (≥ 1; rounded up to whole batches of
    /// [`batch_cycles`] of the scenario's controller period).
    pub queue_capacity: usize,
    /// What the file is written for ([`Profile`]; default `foxglove`).
    pub profile: Profile,
    /// Chunk compression (default none: the cheapest to write, [`ChunkCompression`]).
    pub compression: ChunkCompression,
}

/// The recording profile of `run.mcap` (`sim run --profile`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Profile {
    /// Foxglove: protobuf `irb6.*` and `foxglove.*` channels (the module docs).
    #[default]
    Foxglove,
    /// ROS 2: `ros2msg` schemas, `cdr` messages, ROS topics ([`ros2`]).
    Ros2,
}

impl Default for RecordConfig {
    fn default() -> Self {
        Self {
            chunk_size_bytes: DEFAULT_CHUNK_SIZE_BYTES,
            queue_capacity: DEFAULT_QUEUE_CAPACITY,
            profile: Profile::Foxglove,
            compression: ChunkCompression::None,
        }
    }
}

/// Records a run into an MCAP file through a writer thread (module docs).
#[derive(Debug)]
pub struct Recorder {
    tx: Option<SyncSender<Msg>>,
    handle: Option<JoinHandle<Result<RecordStats, SimError>>>,
    path: PathBuf,
    queue_full_waits: u64,
    writer_gone: bool,
    /// the cycles not yet sent (capacity `batch_cycles`, never exceeded)
    batch: Batch,
    /// cycles per batch ([`batch_cycles`] of the scenario's controller period)
    batch_cycles: usize,
    /// the batches not in use (the writer gives each written one back)
    pool: Pool,
    /// whether the firmware's bus traffic is recorded, and the segments not yet sent
    bus: Option<Vec<u8>>,
}

impl Recorder {
    /// Creates `path` (and its folder), writes the header, schemas and the `irb6_run`
    /// metadata, and starts the writer thread.
    ///
    /// # Errors
    /// [`SimError::Output`] if the file cannot be created or the configuration is invalid.
    pub fn start(
        path: &Path,
        sc: &Scenario,
        seed: u64,
        cfg: RecordConfig,
    ) -> Result<Self, SimError> {
        if cfg.chunk_size_bytes < 1024 || cfg.queue_capacity == 0 {
            return Err(out_err(
                path,
                format!(
                    "invalid recorder config: chunk {} B (≥ 1024), queue {} (≥ 1)",
                    cfg.chunk_size_bytes, cfg.queue_capacity
                ),
            ));
        }
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d).map_err(|e| out_err(d, e))?;
        }
        let file = DirectFile::create(path).map_err(|e| out_err(path, e))?;
        Self::start_with_sink(path, Box::new(file), sc, seed, cfg)
    }

    /// As [`Recorder::start`], writing into `sink` (e.g. a writer that fails like a full
    /// disk, for fault injection); `path` only names the recording in errors and stats.
    ///
    /// # Errors
    /// [`SimError::Output`] if the header cannot be written.
    pub fn start_with_sink(
        path: &Path,
        sink: Box<dyn Sink>,
        sc: &Scenario,
        seed: u64,
        cfg: RecordConfig,
    ) -> Result<Self, SimError> {
        if cfg.chunk_size_bytes < 1024 || cfg.queue_capacity == 0 {
            return Err(out_err(path, "invalid recorder config"));
        }
        let sizes = (cfg.chunk_size_bytes, cfg.queue_capacity, cfg.compression);
        let cycles = batch_cycles(sc.controller_dt_s);
        let slots = cfg.queue_capacity.div_ceil(cycles);
        let (tx, rx) = sync_channel(slots);
        // full from the start: the loop never allocates a batch (`slots` queued and one being
        // written leave one spare when the loop takes its next, after each send; the loop's
        // first batch is its own)
        let pool = Pool::new(slots + 2, cycles);
        let writer_pool = pool.clone();
        let thread = std::thread::Builder::new().name("mcap-writer".to_owned());
        let handle = match cfg.profile {
            Profile::Foxglove => {
                let writer = Writer::create(path, sink, sc, seed, sizes)?;
                thread.spawn(move || writer_thread(&rx, &writer_pool, writer))
            }
            Profile::Ros2 => {
                let writer = ros2::writer::Ros2Writer::create(path, sink, sc, seed, sizes)?;
                thread.spawn(move || writer_thread(&rx, &writer_pool, writer))
            }
        }
        .map_err(|e| out_err(path, e))?;
        Ok(Self {
            tx: Some(tx),
            handle: Some(handle),
            path: path.to_path_buf(),
            queue_full_waits: 0,
            writer_gone: false,
            batch: Batch::with_capacity(cycles),
            batch_cycles: cycles,
            pool,
            bus: None,
        })
    }

    /// The file being written.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Records the firmware's bus traffic too (the `/irb6/v<i>/bus` channel, `bus.rs`) if `on`.
    pub fn set_record_bus(&mut self, on: bool) {
        self.bus = on.then(Vec::new);
    }

    fn flush_batch(&mut self) {
        if let Some(b) = &mut self.bus
            && !b.is_empty()
        {
            let bytes = std::mem::replace(b, Vec::with_capacity(b.capacity()));
            self.send(Msg::Bus(bytes));
        }
        if !self.batch.is_empty() {
            // sent first, then the next one taken: once the send is through, the queue holds
            // at most `slots` batches and the writer one, so the pool has one left (taken
            // before the send, a full queue left the pool empty and `take` allocated)
            let batch = std::mem::take(&mut self.batch);
            self.send(Msg::Cycles { batch });
            self.batch = self.pool.take();
        }
    }

    fn send(&mut self, m: Msg) {
        let Some(tx) = &self.tx else { return };
        let r = match tx.try_send(m) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(m)) => {
                self.queue_full_waits += 1;
                tx.send(m).map_err(|_| ())
            }
            Err(TrySendError::Disconnected(_)) => Err(()),
        };
        if r.is_err() {
            // the writer thread stopped on an I/O error: `finish` reports it
            self.writer_gone = true;
            self.tx = None;
        }
    }

    /// `true` once the writer thread has stopped on an error (a full disk, a write error):
    /// nothing sent afterwards reaches the file; [`Recorder::finish`] reports the error.
    #[must_use]
    pub const fn writer_failed(&self) -> bool {
        self.writer_gone
    }

    /// Writes an event of the simulator into the current variant's `foxglove.Log` channel,
    /// after every cycle observed so far (`time_s`: the cycle's firmware time). Allocates
    /// (events are rare); a no-op once the writer has failed.
    pub fn log_event(&mut self, time_s: f64, error: bool, message: &str) {
        self.flush_batch();
        self.send(Msg::Event {
            time_s,
            level: if error { Level::Error } else { Level::Warning },
            message: message.to_owned(),
        });
    }

    /// Waits until the writer has written everything sent so far into the file (the open
    /// chunk closed, the buffer flushed to the OS). `false` if the writer has failed.
    pub fn sync(&mut self) -> bool {
        self.flush_batch();
        let (tx, rx) = sync_channel(1);
        self.send(Msg::Sync(tx));
        !self.writer_gone && rx.recv().unwrap_or(false)
    }

    /// Ends the recording: the writer drains the queue, writes the `irb6_recording`
    /// metadata and the summary section, and closes the file.
    ///
    /// # Errors
    /// [`SimError::Output`] for any write error of the writer thread.
    pub fn finish(mut self) -> Result<RecordStats, SimError> {
        self.flush_batch();
        let waits = self.queue_full_waits;
        self.send(Msg::Finish {
            queue_full_waits: waits,
        });
        self.tx = None;
        let h = self.handle.take();
        match h.map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(out_err(&self.path, "the MCAP writer thread panicked")),
            None => Err(out_err(&self.path, "recorder already finished")),
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // not finished: let the writer close the file properly (summary included)
        if self.tx.is_some() {
            self.flush_batch();
            let waits = self.queue_full_waits;
            self.send(Msg::Finish {
                queue_full_waits: waits,
            });
        }
        self.tx = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

impl CycleObserver for Recorder {
    fn begin_variant(&mut self, index: usize, variant: &Variant) {
        self.send(Msg::Begin {
            index,
            label: variant.label.clone(),
        });
    }
    fn cycle(&mut self, rec: &StateRecord, contact_normal_n: f64) {
        self.batch.push((*rec, contact_normal_n));
        if self.batch.len() >= self.batch_cycles {
            self.flush_batch();
        }
    }
    fn command(&mut self, event: &crate::command::CommandEvent) {
        // after the cycles before it, so the log stays in time order
        self.flush_batch();
        self.send(Msg::Command(*event));
    }
    fn wants_bus(&self) -> bool {
        self.bus.is_some()
    }
    fn bus(&mut self, segments: &[u8]) {
        if let Some(b) = &mut self.bus {
            b.extend_from_slice(segments);
        }
    }
    fn end_variant(&mut self, _index: usize, outcome: Result<usize, &SimError>) {
        self.flush_batch();
        self.send(Msg::End {
            error: outcome.err().map(ToString::to_string),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_config_is_rejected() {
        let sc = Scenario::load("fig4_4").unwrap();
        let p = std::env::temp_dir().join("never-created-bad-config.mcap");
        let cfg = RecordConfig {
            chunk_size_bytes: 10,
            queue_capacity: 1,
            ..RecordConfig::default()
        };
        assert!(Recorder::start(&p, &sc, 1, cfg).is_err());
        assert!(!p.exists());
    }
}
