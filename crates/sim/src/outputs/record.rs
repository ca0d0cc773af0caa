//! MCAP recording of a run (`run.mcap` in the output folder), readable by Foxglove and the
//! `mcap` readers (Rust crate, PyPI `mcap`).
//!
//! # File layout
//! - Profile none; zstd-compressed chunks, message indexes, chunk indexes, statistics and the
//!   summary section (written by [`Recorder::finish`]).
//! - Schemas (Foxglove's JSON conventions: schema encoding `jsonschema`, message encoding
//!   `json`): `irb6.State` ([`state_schema`]) and `foxglove.Log` ([`LOG_SCHEMA`]).
//! - Channels, per variant `i` of the scenario (channel metadata `variant_label`):
//!   `/irb6/v<i>/state` — one message per controller cycle, every [`StateRecord`] field by its
//!   own name (units in the names: `_s`, `_rad`, `_deg`, `_mm`, `_n`, …; axis arrays
//!   `[x, y, z]`, joint arrays `[q1 … q5]`, Foxglove plots them as `.f_mm[2]`), plus
//!   `variant`, `run_seq` (cycle index over the whole run) and `contact_normal_n` (the
//!   plant's true contact normal force, N); `/irb6/v<i>/log` — `foxglove.Log` for the start
//!   and end of the variant, mode changes, contact made/lost (per axis), new fault bits and
//!   the error that stopped a run, and one line per remote command;
//!   `/irb6/v<i>/commands` (`irb6.Command`, [`command_schema`], created at the variant's
//!   first remote command: [`crate::remote`]) — every command handled, accepted or rejected
//!   with its reason; firmware scenarios also `/irb6/v<i>/tf` (`foxglove.FrameTransforms`,
//!   ≈ 30 Hz) and `/irb6/v<i>/scene` (`foxglove.SceneUpdate`, ≈ 1 Hz): [`crate::scene3d`].
//! - Metadata records: `irb6_run` at the start (scenario, title, kind, seed, crate version,
//!   controller period, variant labels, chunk size, queue capacity) and `irb6_recording` at
//!   the end (messages per channel kind, the times the loop had to wait for the writer).
//! - Log time = publish time = the record's `time_s` in ns (each variant's clock starts near
//!   0, so variants overlay in Foxglove; state times increase strictly; log times never
//!   decrease, events of one cycle share its time).
//!
//! # Off the hot path
//! [`Recorder`] is a [`CycleObserver`]: each cycle copies the [`StateRecord`] (no
//! allocation) into a bounded [`std::sync::mpsc::sync_channel`] of
//! [`RecordConfig::queue_capacity`] entries; a writer thread turns records into JSON,
//! detects events and writes the MCAP file. If the queue is full the loop **waits** (no
//! message is ever dropped) and counts the waits: [`RecordStats::queue_full_waits`], shown
//! in the run summary (not in the file: it depends on the machine's timing, and the file must be
//! byte-identical for the same scenario and seed).
//!
//! # A killed run
//! A chunk is closed and handed to the OS once its uncompressed size reaches
//! [`RecordConfig::chunk_size_bytes`] (default [`DEFAULT_CHUNK_SIZE_BYTES`] = 64 KiB ≈ 50
//! cycles ≈ 0.25 s simulated of the 4.9 ms firmware cycle; ≈ 1.3 KB of JSON per cycle). A SIGKILLed run leaves every
//! finished chunk readable by a streaming reader (no summary, no end magic: the reader
//! reports the truncation after the last complete chunk); at most the open chunk and the
//! 64 KiB write buffer are lost.
//!
//! ```
//! let dir = std::env::temp_dir().join(format!("sim-record-doc-{}", std::process::id()));
//! let sc = sim::scenario::Scenario::load("fig4_4").unwrap();
//! let mut rec = sim::outputs::record::Recorder::start(&dir.join("run.mcap"), &sc, 1, Default::default())
//!     .unwrap();
//! let res = sim::experiments::run_observed(&sc, 1, &mut |_| {}, &mut rec).unwrap();
//! let stats = rec.finish().unwrap();
//! assert_eq!(stats.state_messages, res.variants[0].rows.len() as u64);
//! # std::fs::remove_dir_all(&dir).ok();
//! ```

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use firmware::{Mode, StateRecord, flags};
use serde_json::{Value, json};

use crate::error::SimError;
use crate::experiments::CycleObserver;
use crate::scenario::{Scenario, Variant};

/// Default uncompressed chunk size, bytes (see the module docs, "A killed run").
pub const DEFAULT_CHUNK_SIZE_BYTES: u64 = 64 * 1024;
/// Default queue capacity, records (≈ 20 s of 4.9 ms cycles).
pub const DEFAULT_QUEUE_CAPACITY: usize = 4096;
/// Name of the state schema.
pub const STATE_SCHEMA_NAME: &str = "irb6.State";

/// Foxglove's `foxglove.Log` JSON schema (as published in foxglove/schemas).
pub const LOG_SCHEMA: &str = r#"{
  "title": "foxglove.Log",
  "description": "A log message",
  "type": "object",
  "properties": {
    "timestamp": {
      "type": "object",
      "title": "time",
      "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}
      },
      "description": "Timestamp of log message"
    },
    "level": {
      "title": "foxglove.LogLevel",
      "description": "Log level",
      "oneOf": [
        {"title": "UNKNOWN", "const": 0},
        {"title": "DEBUG", "const": 1},
        {"title": "INFO", "const": 2},
        {"title": "WARNING", "const": 3},
        {"title": "ERROR", "const": 4},
        {"title": "FATAL", "const": 5}
      ]
    },
    "message": {"type": "string", "description": "Log message"},
    "name": {"type": "string", "description": "Process or node name"},
    "file": {"type": "string", "description": "Filename"},
    "line": {"type": "integer", "minimum": 0, "description": "Line number in the file"}
  }
}"#;

/// Recorder settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordConfig {
    /// Target uncompressed chunk size, bytes (≥ 1024).
    pub chunk_size_bytes: u64,
    /// Capacity of the loop → writer queue, records (≥ 1; rounded up to whole batches of
    /// [`BATCH`]).
    pub queue_capacity: usize,
}

impl Default for RecordConfig {
    fn default() -> Self {
        Self {
            chunk_size_bytes: DEFAULT_CHUNK_SIZE_BYTES,
            queue_capacity: DEFAULT_QUEUE_CAPACITY,
        }
    }
}

/// What a finished recording wrote.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RecordStats {
    /// The file.
    pub path: PathBuf,
    /// State messages (one per cycle, all variants).
    pub state_messages: u64,
    /// `foxglove.Log` messages.
    pub log_messages: u64,
    /// `/irb6/v<i>/commands` messages (remote commands, accepted or rejected).
    pub command_messages: u64,
    /// `foxglove.FrameTransforms` messages (`/irb6/v<i>/tf`).
    pub transform_messages: u64,
    /// `foxglove.SceneUpdate` messages (`/irb6/v<i>/scene`).
    pub scene_messages: u64,
    /// Times the loop found the queue full and waited for the writer (one per batch of
    /// [`BATCH`] cycles; 0 = the writer always kept up).
    pub queue_full_waits: u64,
}

impl std::fmt::Display for RecordStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "recorded {} state + {} log messages to {}; ",
            self.state_messages,
            self.log_messages,
            self.path.display()
        )?;
        if self.queue_full_waits == 0 {
            write!(f, "the writer kept up (no waits)")
        } else {
            write!(
                f,
                "WRITER FELL BEHIND: the loop waited for it {} times (nothing dropped)",
                self.queue_full_waits
            )
        }
    }
}

// records travel by value through the queue: no allocation per cycle (no Box)
#[allow(clippy::large_enum_variant)]
enum Msg {
    Begin {
        index: usize,
        label: String,
    },
    /// `n` cycles (record, contact force) of a batch
    Cycles {
        batch: Batch,
        n: usize,
    },
    End {
        error: Option<String>,
    },
    Command(crate::command::CommandEvent),
    /// an event of the simulator (fault injection, rejected command) for the log channel
    Event {
        time_s: f64,
        level: Level,
        message: String,
    },
    Finish {
        queue_full_waits: u64,
    },
    /// close the open chunk, flush the file, then acknowledge
    Sync(SyncSender<bool>),
}

/// Where a recording goes: a file, or (fault injection, [`Recorder::start_with_sink`]) any
/// seekable writer.
pub trait Sink: Write + Seek + Send {}
impl<T: Write + Seek + Send> Sink for T {}

/// Records per queue entry: batching spares the writer a wake-up per cycle.
pub const BATCH: usize = 32;
type Batch = [(StateRecord, f64); BATCH];

/// Records a run into an MCAP file through a writer thread (module docs).
#[derive(Debug)]
pub struct Recorder {
    tx: Option<SyncSender<Msg>>,
    handle: Option<JoinHandle<Result<RecordStats, SimError>>>,
    path: PathBuf,
    queue_full_waits: u64,
    writer_gone: bool,
    batch: Batch,
    n: usize,
}

/// An error with its sources (`mcap` wraps the I/O error that says what went wrong).
fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(x) = src {
        s.push_str(": ");
        s.push_str(&x.to_string());
        src = x.source();
    }
    s
}

fn out_err(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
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
        let file = File::create(path).map_err(|e| out_err(path, e))?;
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
        let file = sink;
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(cfg.chunk_size_bytes))
            // zstd level 1: the fastest (the writer shares the machine with the loop)
            .compression_level(1)
            // compress in the writer thread itself: zstd's worker threads (the crate's default,
            // one per core) cost ≈ 15 % more CPU on fig5_4 and compete with the loop
            .compression_threads(0)
            .library(format!("irb6 sim {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(64 * 1024, file))
            .map_err(|e| out_err(path, e))?;
        let state_schema = w
            .add_schema(STATE_SCHEMA_NAME, "jsonschema", state_schema().as_bytes())
            .map_err(|e| out_err(path, e))?;
        let log_schema = w
            .add_schema("foxglove.Log", "jsonschema", LOG_SCHEMA.as_bytes())
            .map_err(|e| out_err(path, e))?;
        // 3-D channels for an experiment with an arm (not the chapter-4 model)
        let three_d = if crate::experiments::of(sc.kind).start_pose_rad().is_none() {
            None
        } else {
            let tf = w
                .add_schema(
                    "foxglove.FrameTransforms",
                    "jsonschema",
                    super::scene3d::frame_transforms_schema().as_bytes(),
                )
                .map_err(|e| out_err(path, e))?;
            let scene = w
                .add_schema(
                    "foxglove.SceneUpdate",
                    "jsonschema",
                    super::scene3d::scene_update_schema().as_bytes(),
                )
                .map_err(|e| out_err(path, e))?;
            let robot = super::scene3d::firmware_robot();
            Some(ThreeD {
                tf_schema: tf,
                scene_schema: scene,
                channels: None,
                seq: [0; 2],
                robot,
                origins: twin::urdf::joint_origins(&robot),
                frames: super::scene3d::frame_ids(0),
                buf: Vec::with_capacity(2048),
                surface: super::scene3d::surface_of(sc, &robot),
                tf_every: super::scene3d::decimation(sc.controller_dt_s),
                scene_every: super::scene3d::scene_every(sc.controller_dt_s),
                index: 0,
            })
        };
        let mut meta = BTreeMap::new();
        meta.insert("scenario".to_owned(), sc.name.clone());
        meta.insert("title".to_owned(), sc.title.clone());
        meta.insert("kind".to_owned(), format!("{:?}", sc.kind));
        meta.insert("seed".to_owned(), seed.to_string());
        meta.insert(
            "sim_version".to_owned(),
            env!("CARGO_PKG_VERSION").to_owned(),
        );
        meta.insert("controller_dt_s".to_owned(), sc.controller_dt_s.to_string());
        meta.insert("duration_s".to_owned(), sc.duration_s.to_string());
        meta.insert(
            "variants".to_owned(),
            serde_json::to_string(&sc.variants.iter().map(|v| &v.label).collect::<Vec<_>>())
                .unwrap_or_default(),
        );
        meta.insert(
            "chunk_size_bytes".to_owned(),
            cfg.chunk_size_bytes.to_string(),
        );
        meta.insert("queue_capacity".to_owned(), cfg.queue_capacity.to_string());
        w.write_metadata(&mcap::records::Metadata {
            name: "irb6_run".to_owned(),
            metadata: meta,
        })
        .map_err(|e| out_err(path, e))?;
        let (tx, rx) = sync_channel(cfg.queue_capacity.div_ceil(BATCH));
        let p = path.to_path_buf();
        let handle = std::thread::Builder::new()
            .name("mcap-writer".to_owned())
            .spawn(move || {
                writer_thread(
                    &rx,
                    Writer {
                        w,
                        path: p,
                        state_schema,
                        log_schema,
                        channels: None,
                        commands: None,
                        three_d,
                        seq: [0; 2],
                        prev: None,
                        last_time_ns: 0,
                        run_seq: 0,
                        variant: 0,
                        stats: RecordStats::default(),
                        buf: Vec::with_capacity(4096),
                    },
                )
            })
            .map_err(|e| out_err(path, e))?;
        Ok(Self {
            tx: Some(tx),
            handle: Some(handle),
            path: path.to_path_buf(),
            queue_full_waits: 0,
            writer_gone: false,
            batch: [(StateRecord::default(), 0.0); BATCH],
            n: 0,
        })
    }

    /// The file being written.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn flush_batch(&mut self) {
        if self.n > 0 {
            let (batch, n) = (self.batch, self.n);
            self.n = 0;
            self.send(Msg::Cycles { batch, n });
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
        self.batch[self.n] = (*rec, contact_normal_n);
        self.n += 1;
        if self.n == BATCH {
            self.flush_batch();
        }
    }
    fn command(&mut self, event: &crate::command::CommandEvent) {
        // after the cycles before it, so the log stays in time order
        self.flush_batch();
        self.send(Msg::Command(*event));
    }
    fn end_variant(&mut self, _index: usize, outcome: Result<usize, &SimError>) {
        self.flush_batch();
        self.send(Msg::End {
            error: outcome.err().map(ToString::to_string),
        });
    }
}

struct Writer {
    w: mcap::Writer<BufWriter<Box<dyn Sink>>>,
    path: PathBuf,
    state_schema: u16,
    log_schema: u16,
    /// (state, log) channel ids of the current variant
    channels: Option<(u16, u16)>,
    /// `/irb6/v<i>/commands` of the current variant (created at its first command), its
    /// sequence and last time
    commands: Option<(u16, u32, u64)>,
    /// The 3-D channels (firmware scenarios)
    three_d: Option<ThreeD>,
    /// per-channel sequence numbers (state, log) of the current variant
    seq: [u32; 2],
    prev: Option<StateRecord>,
    last_time_ns: u64,
    run_seq: u64,
    variant: usize,
    stats: RecordStats,
    /// reused JSON buffer
    buf: Vec<u8>,
}

/// State of the `foxglove.FrameTransforms` / `foxglove.SceneUpdate` channels
/// ([`crate::scene3d`]).
struct ThreeD {
    tf_schema: u16,
    scene_schema: u16,
    /// (tf, scene) channel ids of the current variant
    channels: Option<(u16, u16)>,
    seq: [u32; 2],
    robot: kinematics::Irb6,
    /// the chain's fixed joint origins
    origins: [twin::urdf::Iso; 6],
    /// frame ids of the current variant
    frames: [String; 7],
    /// reused JSON buffer of the transforms
    buf: Vec<u8>,
    surface: Option<([f64; 3], [f64; 3])>,
    tf_every: u64,
    scene_every: u64,
    /// cycle index in the variant
    index: u64,
}

/// Log levels of `foxglove.Log`.
#[derive(Clone, Copy)]
enum Level {
    Info = 2,
    Warning = 3,
    Error = 4,
}

fn mode_name(code: u32) -> &'static str {
    const MODES: [(Mode, &str); 10] = [
        (Mode::Off, "Off"),
        (Mode::Idle, "Idle"),
        (Mode::JointPtp, "JointPtp"),
        (Mode::CartesianPtp, "CartesianPtp"),
        (Mode::CartesianPath, "CartesianPath"),
        (Mode::ForceZ1Dof, "ForceZ1Dof"),
        (Mode::Force3Axis, "Force3Axis"),
        (Mode::PidForce, "PidForce"),
        (Mode::Stopped, "Stopped"),
        (Mode::Fault, "Fault"),
    ];
    MODES
        .iter()
        .find(|(m, _)| m.code() == code)
        .map_or("unknown", |(_, n)| n)
}

fn time_ns(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

impl Writer {
    fn err(&self, e: impl std::fmt::Display) -> SimError {
        out_err(&self.path, e)
    }

    fn begin(&mut self, index: usize, label: &str) -> Result<(), SimError> {
        let mut md = BTreeMap::new();
        md.insert("variant_label".to_owned(), label.to_owned());
        let s = self
            .w
            .add_channel(
                self.state_schema,
                &format!("/irb6/v{index}/state"),
                "json",
                &md,
            )
            .map_err(|e| self.err(chain(&e)))?;
        let l = self
            .w
            .add_channel(self.log_schema, &format!("/irb6/v{index}/log"), "json", &md)
            .map_err(|e| self.err(chain(&e)))?;
        self.channels = Some((s, l));
        self.commands = None;
        if let Some(td) = &mut self.three_d {
            let md = BTreeMap::new();
            let tf = self
                .w
                .add_channel(td.tf_schema, &format!("/irb6/v{index}/tf"), "json", &md)
                .map_err(|e| out_err(&self.path, e))?;
            let sc = self
                .w
                .add_channel(
                    td.scene_schema,
                    &format!("/irb6/v{index}/scene"),
                    "json",
                    &md,
                )
                .map_err(|e| out_err(&self.path, e))?;
            td.channels = Some((tf, sc));
            td.frames = super::scene3d::frame_ids(index);
            td.seq = [0; 2];
            td.index = 0;
        }
        self.seq = [0; 2];
        self.prev = None;
        self.last_time_ns = 0;
        self.variant = index;
        Ok(())
    }

    fn write(&mut self, log: bool, time_ns: u64, data: &[u8]) -> Result<(), SimError> {
        let Some((s, l)) = self.channels else {
            return Err(self.err("a cycle arrived before its variant began"));
        };
        let (ch, k) = if log { (l, 1) } else { (s, 0) };
        self.w
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ch,
                    sequence: self.seq[k],
                    log_time: time_ns,
                    publish_time: time_ns,
                },
                data,
            )
            .map_err(|e| self.err(chain(&e)))?;
        self.seq[k] = self.seq[k].wrapping_add(1);
        if log {
            self.stats.log_messages += 1;
        } else {
            self.stats.state_messages += 1;
        }
        Ok(())
    }

    fn log(&mut self, time_ns: u64, level: Level, message: &str) -> Result<(), SimError> {
        let v = json!({
            "timestamp": {"sec": time_ns / 1_000_000_000, "nsec": time_ns % 1_000_000_000},
            "level": level as u8,
            "message": message,
            "name": format!("sim/v{}", self.variant),
            "file": "",
            "line": 0,
        });
        let data = serde_json::to_vec(&v).map_err(|e| self.err(chain(&e)))?;
        self.write(true, time_ns, &data)
    }

    fn cycle(&mut self, rec: &StateRecord, contact_n: f64) -> Result<(), SimError> {
        // strictly increasing per channel even if a record repeats a time
        let t = time_ns(rec.time_s).max(if self.seq[0] == 0 {
            0
        } else {
            self.last_time_ns + 1
        });
        self.last_time_ns = t;
        let mut buf = std::mem::take(&mut self.buf);
        write_state_json(&mut buf, rec, self.variant, self.run_seq, contact_n);
        let r = self.write(false, t, &buf);
        self.buf = buf;
        r?;
        self.run_seq += 1;
        self.three_d(t, rec)?;
        match self.prev {
            None => {
                let m = format!(
                    "variant {} starts in mode {}",
                    self.variant,
                    mode_name(rec.mode)
                );
                self.log(t, Level::Info, &m)?;
            }
            Some(p) => {
                if p.mode != rec.mode {
                    let m = format!("mode {} -> {}", mode_name(p.mode), mode_name(rec.mode));
                    let lvl = if rec.mode == Mode::Fault.code() {
                        Level::Error
                    } else {
                        Level::Info
                    };
                    self.log(t, lvl, &m)?;
                }
                for (bit, axis) in [
                    (flags::CONTACT_X, 'x'),
                    (flags::CONTACT_Y, 'y'),
                    (flags::CONTACT_Z, 'z'),
                ] {
                    let (was, is) = (p.flags & bit != 0, rec.flags & bit != 0);
                    if was != is {
                        let m = format!(
                            "contact {} {} at {:.4} s (F = {:.3} N)",
                            axis,
                            if is { "made" } else { "lost" },
                            rec.time_s,
                            contact_n
                        );
                        self.log(t, if is { Level::Info } else { Level::Warning }, &m)?;
                    }
                }
            }
        }
        if rec.new_fault_bits != 0 {
            let m = format!(
                "fault bits 0x{:08x} (latched 0x{:08x}, {} faults in total)",
                rec.new_fault_bits, rec.fault_bits, rec.faults_total
            );
            self.log(t, Level::Error, &m)?;
            // a newly latched fault closes the chunk: every cycle up to it reaches the OS
            // (a crash or kill right after the fault loses nothing before it)
            let was = self.prev.map_or(0, |p| p.fault_bits);
            if rec.new_fault_bits & !was != 0 {
                self.w.flush().map_err(|e| self.err(chain(&e)))?;
            }
        }
        self.prev = Some(*rec);
        Ok(())
    }

    fn command(&mut self, ev: &crate::command::CommandEvent) -> Result<(), SimError> {
        if self.channels.is_none() {
            return Err(self.err("a command arrived before its variant began"));
        }
        // the cycle the command followed (log times never decrease)
        let t = time_ns(ev.time_s).max(self.last_time_ns);
        let (ch, seq, last) = match self.commands {
            Some(c) => c,
            None => {
                let schema = self
                    .w
                    .add_schema(
                        COMMAND_SCHEMA_NAME,
                        "jsonschema",
                        command_schema().as_bytes(),
                    )
                    .map_err(|e| self.err(e))?;
                let ch = self
                    .w
                    .add_channel(
                        schema,
                        &format!("/irb6/v{}/commands", self.variant),
                        "json",
                        &BTreeMap::new(),
                    )
                    .map_err(|e| self.err(e))?;
                (ch, 0, 0)
            }
        };
        let t = t.max(last);
        let data = serde_json::to_vec(&command_json(ev)).map_err(|e| self.err(e))?;
        self.w
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ch,
                    sequence: seq,
                    log_time: t,
                    publish_time: t,
                },
                &data,
            )
            .map_err(|e| self.err(e))?;
        self.commands = Some((ch, seq.wrapping_add(1), t));
        self.stats.command_messages += 1;
        let (lvl, m) = match &ev.outcome {
            Ok(c) => (
                Level::Info,
                format!(
                    "command #{} accepted: {} (effective from run_seq {})",
                    ev.request.seq,
                    crate::command::Describe(c),
                    ev.received_run_seq + 1
                ),
            ),
            Err(r) => (
                Level::Warning,
                format!("command #{} rejected: {r}", ev.request.seq),
            ),
        };
        self.log(t, lvl, &m)
    }

    /// The decimated transforms and the ~1 Hz scene of this cycle (module docs of
    /// [`crate::scene3d`]).
    fn three_d(&mut self, t: u64, rec: &StateRecord) -> Result<(), SimError> {
        let Some(td) = &mut self.three_d else {
            return Ok(());
        };
        let Some((tf_ch, scene_ch)) = td.channels else {
            return Ok(());
        };
        let i = td.index;
        td.index += 1;
        let mut scene = None;
        let tf = i % td.tf_every == 0;
        if tf {
            super::scene3d::write_frame_transforms(
                &mut td.buf,
                t,
                &td.frames,
                &td.origins,
                &rec.q_rad,
            );
        }
        if i % td.scene_every == 0 {
            let v = super::scene3d::scene_update_json(t, self.variant, &td.robot, td.surface);
            scene = Some(serde_json::to_vec(&v).unwrap_or_default());
        }
        let out = [
            tf.then_some((tf_ch, 0, td.buf.as_slice())),
            scene.as_deref().map(|d| (scene_ch, 1, d)),
        ];
        for (ch, k, data) in out.into_iter().flatten() {
            let seq = td.seq[k];
            td.seq[k] = seq.wrapping_add(1);
            self.w
                .write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id: ch,
                        sequence: seq,
                        log_time: t,
                        publish_time: t,
                    },
                    data,
                )
                .map_err(|e| out_err(&self.path, e))?;
            if k == 0 {
                self.stats.transform_messages += 1;
            } else {
                self.stats.scene_messages += 1;
            }
        }
        Ok(())
    }

    fn end(&mut self, error: Option<&str>) -> Result<(), SimError> {
        if self.channels.is_none() {
            return Ok(());
        }
        let t = self.last_time_ns + u64::from(self.seq[0] > 0);
        self.last_time_ns = t;
        match error {
            None => self.log(
                t,
                Level::Info,
                &format!("variant {} finished", self.variant),
            ),
            Some(e) => self.log(
                t,
                Level::Error,
                &format!("variant {} stopped: {e}", self.variant),
            ),
        }
    }

    fn finish(&mut self, queue_full_waits: u64) -> Result<RecordStats, SimError> {
        self.stats.queue_full_waits = queue_full_waits;
        self.stats.path = self.path.clone();
        let mut meta = BTreeMap::new();
        meta.insert(
            "state_messages".to_owned(),
            self.stats.state_messages.to_string(),
        );
        meta.insert(
            "log_messages".to_owned(),
            self.stats.log_messages.to_string(),
        );
        // `queue_full_waits` depends on the machine's timing, not on the run: it is reported
        // (RecordStats, the run's summary line) but never written into the file, which must be
        // byte-identical for the same scenario and seed.
        meta.insert(
            "command_messages".to_owned(),
            self.stats.command_messages.to_string(),
        );
        meta.insert(
            "transform_messages".to_owned(),
            self.stats.transform_messages.to_string(),
        );
        meta.insert(
            "scene_messages".to_owned(),
            self.stats.scene_messages.to_string(),
        );
        self.w
            .write_metadata(&mcap::records::Metadata {
                name: "irb6_recording".to_owned(),
                metadata: meta,
            })
            .map_err(|e| self.err(chain(&e)))?;
        self.w.finish().map_err(|e| self.err(chain(&e)))?;
        Ok(self.stats.clone())
    }
}

fn writer_thread(rx: &Receiver<Msg>, mut w: Writer) -> Result<RecordStats, SimError> {
    loop {
        match rx.recv() {
            Ok(Msg::Begin { index, label }) => w.begin(index, &label)?,
            Ok(Msg::Cycles { batch, n }) => {
                for (rec, contact_n) in &batch[..n] {
                    w.cycle(rec, *contact_n)?;
                }
            }
            Ok(Msg::End { error }) => w.end(error.as_deref())?,
            Ok(Msg::Command(ev)) => w.command(&ev)?,
            Ok(Msg::Event {
                time_s,
                level,
                message,
            }) => {
                if w.channels.is_some() {
                    let t = time_ns(time_s).max(w.last_time_ns);
                    w.log(t, level, &message)?;
                }
            }
            Ok(Msg::Sync(ack)) => {
                let r = w.w.flush().map_err(|e| w.err(chain(&e)));
                let _ = ack.send(r.is_ok());
                r?;
            }
            Ok(Msg::Finish { queue_full_waits }) => return w.finish(queue_full_waits),
            // cannot happen (`finish` and `Drop` send `Finish` first); close the file anyway
            Err(_) => return w.finish(0),
        }
    }
}

/// Name of the command schema.
pub const COMMAND_SCHEMA_NAME: &str = "irb6.Command";

/// The JSON message of one handled command (see [`command_schema`]).
#[must_use]
pub fn command_json(ev: &crate::command::CommandEvent) -> Value {
    let r = &ev.request;
    let num = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    let (accepted, reason, reason_code, describe) = match &ev.outcome {
        Ok(c) => (
            true,
            String::new(),
            0,
            crate::command::Describe(c).to_string(),
        ),
        Err(e) => (false, e.to_string(), e.code(), String::new()),
    };
    json!({
        "seq": r.seq,
        "kind": r.kind,
        "arg": r.arg,
        "values": r.values.iter().map(|&x| num(x)).collect::<Vec<_>>(),
        "received_run_seq": ev.received_run_seq,
        "effective_run_seq": ev.received_run_seq + 1,
        "time_s": num(ev.time_s),
        "accepted": accepted,
        "reason_code": reason_code,
        "reason": reason,
        "command": describe,
    })
}

/// The JSON schema of the `/irb6/v<i>/commands` messages.
#[must_use]
pub fn command_schema() -> String {
    let int = json!({"type": "integer", "minimum": 0});
    let s = json!({
        "title": COMMAND_SCHEMA_NAME,
        "description": "A remote command handled between two firmware cycles (sim::remote)",
        "type": "object",
        "properties": {
            "seq": {"type": "integer", "minimum": 0, "description": "sender's sequence number"},
            "kind": {"type": "integer", "minimum": 0, "description": "sim::remote::kind code"},
            "arg": int,
            "values": {"type": "array", "items": {"type": ["number", "null"]},
                       "minItems": 10, "maxItems": 10,
                       "description": "raw parameters (null = non-finite)"},
            "received_run_seq": {"type": "integer", "minimum": 0,
                                 "description": "run_seq of the last cycle before the command was read"},
            "effective_run_seq": {"type": "integer", "minimum": 0,
                                  "description": "run_seq of the first cycle that shows it (accepted)"},
            "time_s": {"type": ["number", "null"], "description": "time of the received_run_seq cycle, s"},
            "accepted": {"type": "boolean"},
            "reason_code": {"type": "integer", "minimum": 0, "description": "sim::remote::reason code"},
            "reason": {"type": "string", "description": "why it was rejected (empty if accepted)"},
            "command": {"type": "string", "description": "the validated command (empty if rejected)"},
        },
        "required": ["seq", "kind", "arg", "values", "received_run_seq", "effective_run_seq",
                     "time_s", "accepted", "reason_code", "reason", "command"],
        "additionalProperties": false,
    });
    serde_json::to_string_pretty(&s).unwrap_or_default()
}

/// A numeric field of the state message.
enum Field<'a> {
    F(&'a [f64]),
    F1(f64),
    U(&'a [u32]),
    U1(u64),
}

/// Every field of the state message, in [`StateRecord`] order, then the recorder's own
/// (`variant`, `run_seq`, `contact_normal_n`), with a description (units).
fn fields<'a>(
    r: &'a StateRecord,
    variant: usize,
    run_seq: u64,
    contact_n: f64,
) -> [(&'static str, Field<'a>, &'static str); 38] {
    use Field::{F, F1, U, U1};
    [
        (
            "time_s",
            F1(r.time_s),
            "firmware time of the cycle start, s",
        ),
        ("q_rad", F(&r.q_rad), "joint angles q1..q5, rad"),
        (
            "motor_deg",
            F(&r.motor_deg),
            "motor angles read back, motor degrees",
        ),
        ("x_mm", F(&r.x_mm), "tool point X (x, y, z), mm"),
        ("rpy_rad", F(&r.rpy_rad), "tool roll-pitch-yaw (2.30), rad"),
        ("x_desired_mm", F(&r.x_desired_mm), "desired trajectory, mm"),
        ("xc_mm", F(&r.xc_mm), "control trajectory XC, mm"),
        (
            "x_ref_mm",
            F(&r.x_ref_mm),
            "adaptive reference xR (3.8), mm",
        ),
        (
            "force_raw_n",
            F(&r.force_raw_n),
            "JR3 Fx, Fy, Fz (N), Mz (N m), untared",
        ),
        (
            "force_n",
            F(&r.force_n),
            "tared, gravity-compensated Fx, Fy, Fz (N), Mz (N m)",
        ),
        (
            "force_filtered_n",
            F(&r.force_filtered_n),
            "filtered force F, N",
        ),
        ("force_ref_n", F(&r.force_ref_n), "reference force fR, N"),
        ("e_n", F(&r.e_n), "force error e = fR - F (3.3), N"),
        ("em_n", F(&r.em_n), "reference-model output em (3.10), N"),
        ("f_mm", F(&r.f_mm), "adaptive f (3.38), mm"),
        ("kp_mm_per_n", F(&r.kp_mm_per_n), "adaptive kp, mm/N"),
        ("kd_mm_s_per_n", F(&r.kd_mm_s_per_n), "adaptive kd, mm s/N"),
        (
            "motor_rate_cmd_deg_s",
            F(&r.motor_rate_cmd_deg_s),
            "commanded motor rates, deg/s",
        ),
        (
            "motor_target_deg",
            F(&r.motor_target_deg),
            "commanded motor positions, deg",
        ),
        (
            "manipulability",
            F1(r.manipulability),
            "normalised manipulability (0..1)",
        ),
        (
            "compute_time_s",
            F1(r.compute_time_s),
            "cycle compute time (8253), s",
        ),
        (
            "period_measured_s",
            F1(r.period_measured_s),
            "measured cycle period (8253), s",
        ),
        ("cycle", U1(r.cycle), "firmware cycle number"),
        (
            "faults_total",
            U1(r.faults_total),
            "faults logged since start-up",
        ),
        ("mode", U1(u64::from(r.mode)), "firmware mode code"),
        (
            "fault_bits",
            U1(u64::from(r.fault_bits)),
            "latched fault bits",
        ),
        (
            "new_fault_bits",
            U1(u64::from(r.new_fault_bits)),
            "faults new in this cycle",
        ),
        (
            "flags",
            U1(u64::from(r.flags)),
            "flag bits (firmware::flags)",
        ),
        ("velocity_word", U(&r.velocity_word), "LM628 velocity words"),
        ("lm628_status", U(&r.lm628_status), "LM628 status bytes"),
        ("dio_inputs", U1(u64::from(r.dio_inputs)), "DIO input lines"),
        (
            "compute_ticks",
            U1(u64::from(r.compute_ticks)),
            "compute time, 8253 ticks",
        ),
        (
            "contact_z",
            U1(u64::from(r.flags & flags::CONTACT_Z != 0)),
            "CONTACT_Z flag (0/1)",
        ),
        (
            "in_fault",
            U1(u64::from(r.mode == Mode::Fault.code())),
            "mode is Fault (0/1)",
        ),
        (
            "motors_off",
            U1(u64::from(r.flags & flags::MOTORS_OFF != 0)),
            "MOTORS_OFF flag (0/1)",
        ),
        (
            "variant",
            U1(variant as u64),
            "variant index in the scenario",
        ),
        ("run_seq", U1(run_seq), "cycle index over the whole run"),
        (
            "contact_normal_n",
            F1(contact_n),
            "plant's true contact normal force, N",
        ),
    ]
}

fn push_f64(buf: &mut Vec<u8>, x: f64) {
    // serde_json writes the shortest text that reads back to the same f64 (ryu: "1e-7",
    // "0.5", "3.0") and `null` for a non-finite value (JSON has no NaN; the schema allows
    // null for floats)
    let _ = serde_json::to_writer(&mut *buf, &x);
}

/// Writes the JSON message of one cycle (see [`state_schema`]) into `buf` (cleared first);
/// no allocation once `buf` has grown to a message's size.
pub fn write_state_json(
    buf: &mut Vec<u8>,
    rec: &StateRecord,
    variant: usize,
    run_seq: u64,
    contact_n: f64,
) {
    use std::io::Write as _;
    buf.clear();
    buf.push(b'{');
    for (i, (name, f, _)) in fields(rec, variant, run_seq, contact_n).iter().enumerate() {
        if i > 0 {
            buf.push(b',');
        }
        buf.push(b'"');
        buf.extend_from_slice(name.as_bytes());
        buf.extend_from_slice(b"\":");
        match f {
            Field::F(a) => {
                buf.push(b'[');
                for (k, &x) in a.iter().enumerate() {
                    if k > 0 {
                        buf.push(b',');
                    }
                    push_f64(buf, x);
                }
                buf.push(b']');
            }
            Field::F1(x) => push_f64(buf, *x),
            Field::U(a) => {
                buf.push(b'[');
                for (k, x) in a.iter().enumerate() {
                    if k > 0 {
                        buf.push(b',');
                    }
                    let _ = write!(buf, "{x}");
                }
                buf.push(b']');
            }
            Field::U1(x) => {
                let _ = write!(buf, "{x}");
            }
        }
    }
    buf.push(b'}');
}

/// The JSON message of one cycle as a [`Value`] (parsed back from [`write_state_json`]).
#[must_use]
pub fn state_json(rec: &StateRecord, variant: usize, run_seq: u64, contact_n: f64) -> Value {
    let mut buf = Vec::new();
    write_state_json(&mut buf, rec, variant, run_seq, contact_n);
    serde_json::from_slice(&buf).unwrap_or(Value::Null)
}

/// The JSON schema (draft 2020-12 keywords, Foxglove `jsonschema` encoding) of the state
/// messages: every field required, float fields `number` or `null` (= a non-finite value),
/// integer fields `integer` ≥ 0, arrays of fixed length.
#[must_use]
pub fn state_schema() -> String {
    let r = StateRecord::default();
    let mut props = serde_json::Map::new();
    let mut required = Vec::new();
    let fnum = json!({"type": ["number", "null"]});
    let fint = json!({"type": "integer", "minimum": 0});
    for (name, f, desc) in fields(&r, 0, 0, 0.0) {
        let v = match f {
            Field::F(a) => json!({"type": "array", "items": fnum, "minItems": a.len(),
                                  "maxItems": a.len(), "description": desc}),
            Field::U(a) => json!({"type": "array", "items": fint, "minItems": a.len(),
                                  "maxItems": a.len(), "description": desc}),
            Field::F1(_) => json!({"type": ["number", "null"], "description": desc}),
            Field::U1(_) => json!({"type": "integer", "minimum": 0, "description": desc}),
        };
        props.insert(name.to_owned(), v);
        required.push(Value::from(name));
    }
    let s = json!({
        "title": STATE_SCHEMA_NAME,
        "description": "One controller cycle of the IRb 6 twin (firmware::StateRecord + recorder fields)",
        "type": "object",
        "properties": props,
        "required": required,
        "additionalProperties": false,
    });
    serde_json::to_string_pretty(&s).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_json_has_every_schema_field_and_nan_is_null() {
        let mut r = StateRecord {
            time_s: 1.5,
            ..StateRecord::default()
        };
        r.f_mm[2] = f64::NAN;
        let v = state_json(&r, 1, 7, 2.0);
        let schema: Value = serde_json::from_str(&state_schema()).unwrap();
        let req = schema["required"].as_array().unwrap();
        let obj = v.as_object().unwrap();
        assert_eq!(req.len(), obj.len());
        for k in req {
            assert!(obj.contains_key(k.as_str().unwrap()), "{k}");
        }
        assert_eq!(v["f_mm"][2], Value::Null);
        let mut r2 = r;
        r2.f_mm[2] = 1e-7;
        r2.e_n[1] = -123.456_789_012_345_67;
        r2.kd_mm_s_per_n[0] = 3.0;
        r2.velocity_word[3] = u32::MAX;
        let v2 = state_json(&r2, 0, u64::MAX, 0.1);
        assert_eq!(v2["f_mm"][2].as_f64(), Some(1e-7));
        // exact text (Rust's shortest round-trip form; serde_json's parser may be 1 ulp off)
        let mut buf = Vec::new();
        write_state_json(&mut buf, &r2, 0, 0, 0.1);
        let text = String::from_utf8(buf).unwrap();
        let e = "\"e_n\":[0.0,-123.45678901234567,0.0]";
        assert!(text.contains(e), "{text}");
        assert_eq!("-123.45678901234567".parse::<f64>(), Ok(r2.e_n[1]));
        assert_eq!(v2["kd_mm_s_per_n"][0].as_f64(), Some(3.0));
        assert_eq!(v2["velocity_word"][3].as_u64(), Some(u64::from(u32::MAX)));
        assert_eq!(v2["run_seq"].as_u64(), Some(u64::MAX));
        assert_eq!(v["run_seq"], 7);
        assert_eq!(v["q_rad"].as_array().unwrap().len(), 5);
        assert_eq!(schema["properties"]["q_rad"]["maxItems"], 5);
        assert_eq!(mode_name(Mode::Fault.code()), "Fault");
        assert_eq!(mode_name(99), "unknown");
    }

    #[test]
    fn bad_config_is_rejected() {
        let sc = Scenario::load("fig4_4").unwrap();
        let p = std::env::temp_dir().join("never-created-bad-config.mcap");
        let cfg = RecordConfig {
            chunk_size_bytes: 10,
            queue_capacity: 1,
        };
        assert!(Recorder::start(&p, &sc, 1, cfg).is_err());
        assert!(!p.exists());
    }
}
