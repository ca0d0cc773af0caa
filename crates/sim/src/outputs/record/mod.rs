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
//!   controller period, variant labels, chunk size, the I/O queue's segments, compression)
//!   and `irb6_recording` at the end (messages per channel kind).
//! - Messages are proto3's canonical encoding ([`proto`]): a single value at its default (0)
//!   is left out and read back as 0 by every decoder.
//! - Log time = publish time = the record's `time_s` in ns (each variant's clock starts near
//!   0, so variants overlay in Foxglove; state times increase strictly; log times never
//!   decrease, events of one cycle share its time).
//!
//! # Where the work runs
//! [`Recorder`] is a [`CycleObserver`]. Each cycle the profile's writer encodes the record on
//! the loop's thread, straight into the open chunk: the state and wrench messages, the joint
//! states, the events, the chunk's index and CRC (the per-cycle messages allocate nothing; the
//! ≈ 30 Hz and 1 Hz 3-D messages and the log lines build the SDK's message types, which do).
//! The file's bytes gather in segments of [`SEGMENT_BYTES`], which the `mcap-io` thread writes
//! into the file (`io_thread.rs`), so the loop never waits for the disk: only when
//! [`RecordConfig::queue_segments`] segments are already waiting does it **wait** (nothing is
//! ever dropped), counting the waits: [`RecordStats::queue_full_waits`], shown in the run
//! summary (not in the file: it depends on the machine's timing, and the file must be
//! byte-identical for the same scenario and seed).
//!
//! Encoding on the loop's thread is the cheaper place: a cycle's messages are ≈ 1 500
//! instructions over a record still in the cache, while handing each 720-byte record to a
//! writer thread (the design before) cost the copy, the thread switches and the writer's pass
//! over whole batches of records evicting the loop's working set from the cache (the loop
//! ran 0.5 % more instructions but 1–6 % more CPU time): the crate README's "Recording cost,
//! measured as CPU time" has the figures.
//!
//! # A killed run
//! A chunk is closed and handed on once its uncompressed size reaches
//! [`RecordConfig::chunk_size_bytes`] (default [`DEFAULT_CHUNK_SIZE_BYTES`] = 64 KiB ≈ 65
//! cycles ≈ 0.3 s simulated of the 4.9 ms firmware cycle: ≈ 1 KB of protobuf per cycle with
//! the state, wrench and joint states). A SIGKILLed run leaves every chunk that reached the
//! file readable by a streaming reader (no summary, no end magic: the reader reports the
//! truncation after the last complete chunk); lost are the open chunk, the open segment
//! (less than [`SEGMENT_BYTES`]), the segments still queued if the disk had fallen behind,
//! and the file's block buffer (less than [`DIRECT_WRITE_BYTES`] + 4 KiB: `direct.rs`).
//! (`sim run` records into the run's partial folder, `.<name>.partial-<pid>`, so a killed
//! run's file stays there, never under the final name: `outputs/staging.rs`.)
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
//! | `mod.rs` | [`Recorder`] (drives the profile's writer each cycle), [`RecordConfig`] |
//! | `stats.rs` | [`RecordStats`]: what a finished recording wrote |
//! | `record_writer.rs` | what a profile's writer does with each call of the recorder |
//! | `io_thread.rs` | the `mcap-io` thread: the file's bytes in segments, written off the loop |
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
mod io_thread;
mod mcap_file;
pub mod proto;
mod record_writer;
pub mod ros2;
mod schema;
mod stats;
mod three_d;
mod writer;

pub use bus::{BUS_MESSAGE_ENCODING, BUS_SCHEMA, BUS_SCHEMA_ENCODING, BUS_SCHEMA_NAME, bus_topic};
pub use chan::Sink;
pub use direct::{DIRECT_WRITE_BYTES, DirectFile};
pub use events::TimeBase;
pub use io_thread::SEGMENT_BYTES;
use io_thread::{IoStats, IoThread};
use record_writer::RecordWriter;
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
/// Default room of the queue to the `mcap-io` thread, segments of [`SEGMENT_BYTES`]
/// (1 MiB: ≈ 0.5 s of an 8 kHz chapter-4 recording, ≈ 5 s of a firmware one).
pub const DEFAULT_QUEUE_SEGMENTS: usize = 16;
/// Recorder settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordConfig {
    /// Target uncompressed chunk size, bytes (≥ 1024).
    pub chunk_size_bytes: u64,
    /// Room of the queue to the `mcap-io` thread, segments of [`SEGMENT_BYTES`] (≥ 1): how
    /// far the disk may fall behind before the loop waits ([`RecordStats::queue_full_waits`]).
    pub queue_segments: usize,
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
            queue_segments: DEFAULT_QUEUE_SEGMENTS,
            profile: Profile::Foxglove,
            compression: ChunkCompression::None,
        }
    }
}

/// Records a run into an MCAP file: the profile's writer encodes on the loop's thread, the
/// `mcap-io` thread writes the file (module docs).
pub struct Recorder {
    /// the profile's writer (`None` once it has failed or finished)
    writer: Option<Box<dyn RecordWriter>>,
    /// the error that stopped the writer ([`Recorder::finish`] returns it)
    error: Option<SimError>,
    /// the `mcap-io` thread's counts
    io: IoStats,
    path: PathBuf,
    /// whether the firmware's bus traffic is recorded
    record_bus: bool,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("writing", &self.writer.is_some())
            .field("error", &self.error)
            .field("record_bus", &self.record_bus)
            .finish_non_exhaustive()
    }
}

/// The recorder's configuration refused, with what was wrong.
fn check_config(path: &Path, cfg: &RecordConfig) -> Result<(), SimError> {
    if cfg.chunk_size_bytes < 1024 || cfg.queue_segments == 0 {
        return Err(out_err(
            path,
            format!(
                "invalid recorder config: chunk {} B (≥ 1024), queue {} segments (≥ 1)",
                cfg.chunk_size_bytes, cfg.queue_segments
            ),
        ));
    }
    Ok(())
}

impl Recorder {
    /// Creates `path` (and its folder), writes the header, schemas and the `irb6_run`
    /// metadata, and starts the `mcap-io` thread.
    ///
    /// # Errors
    /// [`SimError::Output`] if the file cannot be created or the configuration is invalid.
    pub fn start(
        path: &Path,
        sc: &Scenario,
        seed: u64,
        cfg: RecordConfig,
    ) -> Result<Self, SimError> {
        check_config(path, &cfg)?;
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d).map_err(|e| out_err(d, e))?;
        }
        let file = DirectFile::create(path).map_err(|e| out_err(path, e))?;
        let io = IoThread::spawn_file(file, cfg.queue_segments).map_err(|e| out_err(path, e))?;
        Self::start_on(path, io, sc, seed, cfg)
    }

    /// As [`Recorder::start`], writing into `sink` (e.g. a writer that fails like a full
    /// disk, for fault injection) on the `mcap-io` thread; `path` only names the recording in
    /// errors and stats.
    ///
    /// # Errors
    /// [`SimError::Output`] if the configuration is invalid, the thread cannot be started or
    /// the header cannot be written.
    pub fn start_with_sink(
        path: &Path,
        sink: Box<dyn Sink>,
        sc: &Scenario,
        seed: u64,
        cfg: RecordConfig,
    ) -> Result<Self, SimError> {
        check_config(path, &cfg)?;
        let io = IoThread::spawn(sink, cfg.queue_segments).map_err(|e| out_err(path, e))?;
        Self::start_on(path, io, sc, seed, cfg)
    }

    /// Writes the header, schemas and metadata through `io` and returns the recorder.
    fn start_on(
        path: &Path,
        io: IoThread,
        sc: &Scenario,
        seed: u64,
        cfg: RecordConfig,
    ) -> Result<Self, SimError> {
        let stats = io.stats();
        let sink: Box<dyn Sink> = Box::new(io);
        let sizes = (cfg.chunk_size_bytes, cfg.queue_segments, cfg.compression);
        let writer: Box<dyn RecordWriter> = match cfg.profile {
            Profile::Foxglove => Box::new(Writer::create(path, sink, sc, seed, sizes)?),
            Profile::Ros2 => Box::new(ros2::writer::Ros2Writer::create(
                path, sink, sc, seed, sizes,
            )?),
        };
        Ok(Self {
            writer: Some(writer),
            error: None,
            io: stats,
            path: path.to_path_buf(),
            record_bus: false,
        })
    }

    /// The file being written.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Records the firmware's bus traffic too (the `/irb6/v<i>/bus` channel, `bus.rs`) if `on`.
    pub const fn set_record_bus(&mut self, on: bool) {
        self.record_bus = on;
    }

    /// Runs `f` on the writer; its first error stops the writer (kept for
    /// [`Recorder::finish`]), after which nothing more is written.
    fn with_writer(&mut self, f: impl FnOnce(&mut dyn RecordWriter) -> Result<(), SimError>) {
        let Some(w) = self.writer.as_deref_mut() else {
            return;
        };
        if let Err(e) = f(w) {
            self.error = Some(e);
            self.writer = None;
        }
    }

    /// `true` once the writer has stopped on an error (a full disk, a write error): nothing
    /// written afterwards reaches the file; [`Recorder::finish`] reports the error.
    #[must_use]
    pub const fn writer_failed(&self) -> bool {
        self.error.is_some()
    }

    /// Writes an event of the simulator into the current variant's `foxglove.Log` channel,
    /// after every cycle observed so far (`time_s`: the cycle's firmware time). Allocates
    /// (events are rare); a no-op once the writer has failed.
    pub fn log_event(&mut self, time_s: f64, error: bool, message: &str) {
        let level = if error { Level::Error } else { Level::Warning };
        self.with_writer(|w| w.record_event(time_s, level, message));
    }

    /// Waits until everything written so far is in the file (the open chunk closed, the
    /// bytes flushed to the OS by the `mcap-io` thread). `false` if the writer has failed.
    pub fn sync(&mut self) -> bool {
        self.with_writer(|w| w.flush());
        !self.writer_failed()
    }

    /// Ends the recording: writes the `irb6_recording` metadata and the summary section,
    /// closes the file and waits for the `mcap-io` thread to write it.
    ///
    /// # Errors
    /// [`SimError::Output`] for the first write error of the recording.
    pub fn finish(mut self) -> Result<RecordStats, SimError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let Some(mut w) = self.writer.take() else {
            return Err(out_err(&self.path, "recorder already finished"));
        };
        let mut stats = w.close()?;
        // the sink goes with the writer: the `mcap-io` thread writes what is left and ends
        drop(w);
        stats.queue_full_waits = self.io.waits();
        stats.io_cpu_ns = self.io.cpu_ns();
        Ok(stats)
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // not finished: close the file properly (summary included)
        if let Some(mut w) = self.writer.take() {
            let _ = w.close();
        }
    }
}

impl CycleObserver for Recorder {
    fn begin_variant(&mut self, index: usize, variant: &Variant) {
        self.with_writer(|w| w.begin_variant(index, &variant.label));
    }
    fn cycle(&mut self, rec: &StateRecord, contact_normal_n: f64) {
        self.with_writer(|w| w.record_cycle(rec, contact_normal_n));
    }
    fn command(&mut self, event: &crate::command::CommandEvent) {
        self.with_writer(|w| w.record_command(event));
    }
    fn wants_bus(&self) -> bool {
        self.record_bus
    }
    fn bus(&mut self, segments: &[u8]) {
        if self.record_bus {
            self.with_writer(|w| w.record_bus(segments));
        }
    }
    fn end_variant(&mut self, _index: usize, outcome: Result<usize, &SimError>) {
        let error = outcome.err().map(ToString::to_string);
        self.with_writer(|w| w.end_variant(error.as_deref()));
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
            queue_segments: 1,
            ..RecordConfig::default()
        };
        assert!(Recorder::start(&p, &sc, 1, cfg).is_err());
        assert!(!p.exists());
    }
}
