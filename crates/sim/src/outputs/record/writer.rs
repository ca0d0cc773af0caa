//! The recorder's writer thread: turns the queued records into JSON, detects events (mode
//! changes, contact made/lost, new fault bits), writes the channels, the 3-D channels and
//! the summary of `run.mcap`. The queue's messages ([`Msg`]) are its protocol with the loop.

use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender};

use firmware::{Mode, StateRecord, flags};
use serde_json::json;

use super::schema::{
    COMMAND_SCHEMA_NAME, LOG_SCHEMA, STATE_SCHEMA_NAME, command_json, command_schema, mode_name,
    state_schema, write_state_json,
};
use crate::error::SimError;
use crate::outputs::scene3d;
use crate::scenario::Scenario;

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
    /// Bus trace segments (`/irb6/v<i>/bus`, recorded with `--record-bus`).
    pub bus_messages: u64,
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
pub(super) enum Msg {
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
    /// encoded bus trace segments (`super::bus`)
    Bus(Vec<u8>),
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

/// Where a recording goes: a file, or (fault injection, `Recorder::start_with_sink`) any
/// seekable writer.
pub trait Sink: Write + Seek + Send {}
impl<T: Write + Seek + Send> Sink for T {}

/// Records per queue entry: batching spares the writer a wake-up per cycle.
pub const BATCH: usize = 32;
pub(super) type Batch = [(StateRecord, f64); BATCH];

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

pub(super) fn out_err(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

pub(super) struct Writer {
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
    /// the bus channel (`/irb6/v<i>/bus`)
    bus: super::bus::BusChannel,
}

/// State of the `foxglove.FrameTransforms` / `foxglove.SceneUpdate` channels
/// ([`crate::outputs::scene3d`]).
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

impl ThreeD {
    /// The 3-D schemas of an experiment with an arm (`None`: the chapter-4 model, whose
    /// experiment has no start pose, records no 3-D channels).
    fn add_schemas(
        w: &mut mcap::Writer<BufWriter<Box<dyn Sink>>>,
        path: &Path,
        sc: &Scenario,
    ) -> Result<Option<Self>, SimError> {
        if crate::experiments::of(sc.kind).start_pose_rad().is_none() {
            return Ok(None);
        }
        let tf = w
            .add_schema(
                "foxglove.FrameTransforms",
                "jsonschema",
                scene3d::frame_transforms_schema().as_bytes(),
            )
            .map_err(|e| out_err(path, e))?;
        let scene = w
            .add_schema(
                "foxglove.SceneUpdate",
                "jsonschema",
                scene3d::scene_update_schema().as_bytes(),
            )
            .map_err(|e| out_err(path, e))?;
        let robot = scene3d::firmware_robot();
        Ok(Some(Self {
            tf_schema: tf,
            scene_schema: scene,
            channels: None,
            seq: [0; 2],
            robot,
            origins: twin::urdf::joint_origins(&robot),
            frames: scene3d::frame_ids(0),
            buf: Vec::with_capacity(2048),
            surface: scene3d::surface_of(sc, &robot),
            tf_every: scene3d::decimation(sc.controller_dt_s),
            scene_every: scene3d::scene_every(sc.controller_dt_s),
            index: 0,
        }))
    }
}

/// Log levels of `foxglove.Log`.
#[derive(Clone, Copy)]
pub(super) enum Level {
    Info = 2,
    Warning = 3,
    Error = 4,
}

fn time_ns(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

impl Writer {
    /// Creates the MCAP writer on `sink`: header, the state and log schemas, the 3-D schemas
    /// of an experiment with an arm, the `irb6_run` metadata (`queue`: the recorder's chunk
    /// size and queue capacity).
    pub(super) fn create(
        path: &Path,
        sink: Box<dyn Sink>,
        sc: &Scenario,
        seed: u64,
        (chunk_size_bytes, queue_capacity): (u64, usize),
    ) -> Result<Self, SimError> {
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(chunk_size_bytes))
            // zstd level 1: the fastest (the writer shares the machine with the loop)
            .compression_level(1)
            // compress in the writer thread itself: zstd's worker threads (the crate's default,
            // one per core) cost ≈ 15 % more CPU on fig5_4 and compete with the loop
            .compression_threads(0)
            .library(format!("irb6 sim {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(64 * 1024, sink))
            .map_err(|e| out_err(path, e))?;
        let state_schema = w
            .add_schema(STATE_SCHEMA_NAME, "jsonschema", state_schema().as_bytes())
            .map_err(|e| out_err(path, e))?;
        let log_schema = w
            .add_schema("foxglove.Log", "jsonschema", LOG_SCHEMA.as_bytes())
            .map_err(|e| out_err(path, e))?;
        let three_d = ThreeD::add_schemas(&mut w, path, sc)?;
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
        meta.insert("chunk_size_bytes".to_owned(), chunk_size_bytes.to_string());
        meta.insert("queue_capacity".to_owned(), queue_capacity.to_string());
        w.write_metadata(&mcap::records::Metadata {
            name: "irb6_run".to_owned(),
            metadata: meta,
        })
        .map_err(|e| out_err(path, e))?;
        Ok(Self {
            w,
            path: path.to_path_buf(),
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
            bus: super::bus::BusChannel::default(),
        })
    }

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
            td.frames = scene3d::frame_ids(index);
            td.seq = [0; 2];
            td.index = 0;
        }
        self.seq = [0; 2];
        self.prev = None;
        self.last_time_ns = 0;
        self.variant = index;
        self.bus.begin();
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
    /// [`crate::outputs::scene3d`]).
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
            scene3d::write_frame_transforms(&mut td.buf, t, &td.frames, &td.origins, &rec.q_rad);
        }
        if i % td.scene_every == 0 {
            let v = scene3d::scene_update_json(t, self.variant, &td.robot, td.surface);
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
        self.stats.bus_messages = self.bus.messages;
        if self.bus.messages > 0 {
            meta.insert("bus_messages".to_owned(), self.bus.messages.to_string());
        }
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

pub(super) fn writer_thread(rx: &Receiver<Msg>, mut w: Writer) -> Result<RecordStats, SimError> {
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
            Ok(Msg::Bus(bytes)) => {
                let v = w.variant;
                w.bus
                    .write(&mut w.w, v, &bytes)
                    .map_err(|e| out_err(&w.path, e))?;
            }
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
