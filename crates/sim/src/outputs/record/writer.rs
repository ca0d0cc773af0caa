//! The foxglove profile's writer, driven on the loop's thread by [`super::Recorder`]
//! ([`super::record_writer::RecordWriter`]): turns each cycle's record into protobuf
//! messages, detects events (mode changes, contact made/lost, new fault bits), writes the
//! channels, the 3-D channels and the summary of `run.mcap` (the bytes reach the file on the
//! `mcap-io` thread: [`super::io_thread`]).

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use firmware::StateRecord;
use foxglove::schemas::Log;

use super::chan::{Chan, McapW, Sink, add_sdk_schema, encode_sdk};
use super::schema::{
    COMMAND_SCHEMA_NAME, STATE_MAX_BYTES, STATE_SCHEMA_NAME, StateAt, StateFields,
    WRENCH_SCHEMA_NAME, WrenchFrame, command_descriptor, encode_state, encode_wrench,
    state_descriptor, wrench_descriptor, write_command_proto,
};
pub use super::stats::RecordStats;
use super::three_d::ThreeD;
use crate::error::SimError;
use crate::outputs::scene3d;
use crate::scenario::Scenario;

/// An error with its sources (`mcap` wraps the I/O error that says what went wrong).
pub(super) fn chain(e: &dyn std::error::Error) -> String {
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

/// The channels of the current variant.
struct VariantChannels {
    state: Chan,
    log: Chan,
    wrench: Chan,
}

pub(super) struct Writer {
    w: McapW,
    path: PathBuf,
    state_schema: u16,
    log_schema: u16,
    wrench_schema: u16,
    channels: Option<VariantChannels>,
    /// `/irb6/v<i>/commands` of the current variant (created at its first command) and its
    /// last time
    commands: Option<(Chan, u64)>,
    /// The 3-D channels (firmware scenarios)
    three_d: Option<ThreeD>,
    /// what the events need of the variant's previous cycle
    prev: Option<super::events::PrevCycle>,
    /// z contact as the metrics see it (`experiments::metrics`: after the first contact,
    /// the detector on and the contact force > 0), and whether contact was made yet
    /// the z contact as the metrics see it ([`super::events::ZContact`])
    z_contact: super::events::ZContact,
    last_time_ns: u64,
    run_seq: u64,
    variant: usize,
    /// the record fields the state messages carry (all but the experiment's absent ones)
    state_fields: StateFields,
    /// frame of the wrench's axes (`v<i>/base_link`), encoded
    wrench_frame: WrenchFrame,
    stats: RecordStats,
    /// reused message buffer
    buf: Vec<u8>,
    /// the bus channel (`/irb6/v<i>/bus`)
    bus: super::bus::BusChannel,
    /// log time = experiment time (the CSV's `t_s`)
    clock: super::events::TimeBase,
}

pub use super::chunk::ChunkCompression;

/// Log levels of `foxglove.Log` (shared with the ROS 2 profile: [`super::events`]).
pub(super) use super::events::Level;

pub use super::events::time_ns;

impl Writer {
    /// Creates the MCAP writer on `sink`: header, the state, log and wrench schemas, the 3-D
    /// schemas and the robot of an experiment with an arm, the `irb6_run` metadata (the
    /// recorder's chunk size, I/O queue's segments and chunk compression).
    pub(super) fn create(
        path: &Path,
        sink: Box<dyn Sink>,
        sc: &Scenario,
        seed: u64,
        (chunk_size_bytes, queue_segments, compression): (u64, usize, ChunkCompression),
    ) -> Result<Self, SimError> {
        let e = |e: mcap::McapError| out_err(path, chain(&e));
        let mut w = write_options(chunk_size_bytes, compression)
            .create(BufWriter::with_capacity(64 * 1024, sink))
            .map_err(e)?;
        let state_schema = w
            .add_schema(STATE_SCHEMA_NAME, "protobuf", &state_descriptor())
            .map_err(e)?;
        let log_schema = add_sdk_schema::<Log>(&mut w).map_err(e)?;
        let wrench_schema = w
            .add_schema(WRENCH_SCHEMA_NAME, "protobuf", &wrench_descriptor())
            .map_err(e)?;
        let three_d = ThreeD::add(&mut w, sc).map_err(e)?;
        w.write_metadata(&mcap::records::Metadata {
            name: "irb6_run".to_owned(),
            metadata: run_metadata(sc, seed, (chunk_size_bytes, queue_segments, compression)),
        })
        .map_err(e)?;
        Ok(Self {
            w,
            path: path.to_path_buf(),
            state_schema,
            log_schema,
            wrench_schema,
            channels: None,
            commands: None,
            three_d,
            prev: None,
            z_contact: super::events::ZContact::default(),
            last_time_ns: 0,
            run_seq: 0,
            variant: 0,
            state_fields: StateFields::of(sc),
            wrench_frame: WrenchFrame::default(),
            stats: RecordStats::default(),
            buf: Vec::with_capacity(4096),
            bus: super::bus::BusChannel::default(),
            clock: super::events::TimeBase::default(),
        })
    }

    fn err(&self, e: impl std::fmt::Display) -> SimError {
        out_err(&self.path, e)
    }

    fn mcap_err(&self, e: &mcap::McapError) -> SimError {
        out_err(&self.path, chain(e))
    }

    fn begin(&mut self, index: usize, label: &str) -> Result<(), SimError> {
        let mut md = BTreeMap::new();
        md.insert("variant_label".to_owned(), label.to_owned());
        let mut state_md = md.clone();
        let absent = self.state_fields.absent_names();
        if !absent.is_empty() {
            state_md.insert("absent_fields".to_owned(), absent);
        }
        let mut add = |schema, kind: &str, md: &BTreeMap<String, String>| {
            self.w
                .add_channel(schema, &format!("/irb6/v{index}/{kind}"), "protobuf", md)
                .map(Chan::new)
        };
        let r = (|| {
            Ok::<_, mcap::McapError>(VariantChannels {
                state: add(self.state_schema, "state", &state_md)?,
                log: add(self.log_schema, "log", &md)?,
                wrench: add(self.wrench_schema, "wrench", &md)?,
            })
        })();
        let chs = r.map_err(|e| self.mcap_err(&e))?;
        self.channels = Some(chs);
        self.commands = None;
        if let Some(td) = &mut self.three_d {
            td.begin(&mut self.w, index)
                .map_err(|e| out_err(&self.path, chain(&e)))?;
        }
        self.wrench_frame = WrenchFrame::new(&scene3d::frame_id(index, twin::urdf::LINKS[0]));
        self.prev = None;
        self.z_contact = super::events::ZContact::default();
        self.last_time_ns = 0;
        self.variant = index;
        self.clock.reset();
        self.bus.begin();
        Ok(())
    }

    fn log(&mut self, time_ns: u64, level: Level, message: &str) -> Result<(), SimError> {
        let Some(chs) = &mut self.channels else {
            return Err(self.err("a log message arrived before its variant began"));
        };
        let m = Log {
            timestamp: Some(scene3d::timestamp(time_ns)),
            level: level as i32,
            message: message.to_owned(),
            name: format!("sim/v{}", self.variant),
            file: String::new(),
            line: 0,
        };
        encode_sdk(&mut self.buf, &m);
        let r = chs.log.put(&mut self.w, time_ns, &self.buf);
        r.map_err(|e| self.mcap_err(&e))?;
        self.stats.log_messages += 1;
        Ok(())
    }

    fn cycle(&mut self, rec: &StateRecord, contact_n: f64) -> Result<(), SimError> {
        let Some(chs) = &mut self.channels else {
            return Err(self.err("a cycle arrived before its variant began"));
        };
        // strictly increasing per channel even if a record repeats a time
        let t_s = self.clock.record_s(rec.time_s);
        let t = time_ns(t_s).max(if chs.state.seq == 0 {
            0
        } else {
            self.last_time_ns + 1
        });
        self.last_time_ns = t;
        let at = StateAt {
            variant: self.variant,
            run_seq: self.run_seq,
            contact_normal_n: contact_n,
        };
        let fields = self.state_fields;
        let r = chs
            .state
            .put_encoded(&mut self.w, t, STATE_MAX_BYTES, |out| {
                encode_state(out, rec, at, fields)
            });
        r.map_err(|e| out_err(&self.path, chain(&e)))?;
        let frame = &self.wrench_frame;
        let r = chs
            .wrench
            .put_encoded(&mut self.w, t, frame.max_message_bytes(), |out| {
                encode_wrench(out, frame, rec)
            });
        r.map_err(|e| out_err(&self.path, chain(&e)))?;
        self.stats.state_messages += 1;
        self.stats.wrench_messages += 1;
        self.run_seq += 1;
        if let Some(td) = &mut self.three_d {
            td.cycle(&mut self.w, t, rec)
                .map_err(|e| out_err(&self.path, chain(&e)))?;
        }
        self.events((t, t_s), rec, contact_n)?;
        self.prev = Some(super::events::PrevCycle::of(rec));
        Ok(())
    }

    /// The log lines of a cycle: the variant's start, mode changes, contact made/lost, new
    /// fault bits.
    fn events(
        &mut self,
        (t, t_s): (u64, f64),
        rec: &StateRecord,
        contact_n: f64,
    ) -> Result<(), SimError> {
        let (prev, vt) = (self.prev, (self.variant, t_s));
        let lines = super::events::cycle_events(prev, rec, vt, contact_n, &mut self.z_contact);
        for (lvl, m) in lines {
            self.log(t, lvl, &m)?;
        }
        if rec.new_fault_bits != 0 {
            // a newly latched fault closes the chunk: every cycle up to it reaches the OS
            // (a crash or kill right after the fault loses nothing before it)
            let was = self.prev.map_or(0, |p| p.fault_bits);
            if rec.new_fault_bits & !was != 0 {
                self.w.flush().map_err(|e| self.mcap_err(&e))?;
            }
        }
        Ok(())
    }

    fn command(&mut self, ev: &crate::command::CommandEvent) -> Result<(), SimError> {
        if self.channels.is_none() {
            return Err(self.err("a command arrived before its variant began"));
        }
        // the cycle the command followed (log times never decrease)
        let t = self.clock.event_ns(ev.time_s).max(self.last_time_ns);
        let (mut ch, last) = match self.commands {
            Some(c) => c,
            None => {
                let r = self
                    .w
                    .add_schema(COMMAND_SCHEMA_NAME, "protobuf", &command_descriptor())
                    .and_then(|schema| {
                        self.w.add_channel(
                            schema,
                            &format!("/irb6/v{}/commands", self.variant),
                            "protobuf",
                            &BTreeMap::new(),
                        )
                    });
                (Chan::new(r.map_err(|e| self.mcap_err(&e))?), 0)
            }
        };
        let t = t.max(last);
        write_command_proto(&mut self.buf, ev);
        let r = ch.put(&mut self.w, t, &self.buf);
        r.map_err(|e| self.mcap_err(&e))?;
        self.commands = Some((ch, t));
        self.stats.command_messages += 1;
        let (lvl, m) = super::events::command_line(ev);
        self.log(t, lvl, &m)
    }

    fn end(&mut self, error: Option<&str>) -> Result<(), SimError> {
        let Some(chs) = &self.channels else {
            return Ok(());
        };
        let t = self.last_time_ns + u64::from(chs.state.seq > 0);
        self.last_time_ns = t;
        let (lvl, m) = super::events::end_line(self.variant, error);
        self.log(t, lvl, &m)
    }

    fn finish(&mut self) -> Result<RecordStats, SimError> {
        if let Some(td) = &self.three_d {
            let c = td.counts;
            self.stats.transform_messages = c.transforms;
            self.stats.scene_messages = c.scenes;
            self.stats.joint_messages = c.joints;
            self.stats.force_messages = c.forces;
        }
        self.stats.path = self.path.clone();
        // the I/O thread's waits and CPU time depend on the machine's timing, not on the run:
        // the recorder adds them to the stats (the run's summary line), never to the file,
        // which must be byte-identical for the same scenario and seed
        self.stats.bus_messages = self.bus.messages;
        let s = &self.stats;
        let mut meta: BTreeMap<String, String> = [
            ("state_messages", s.state_messages),
            ("log_messages", s.log_messages),
            ("command_messages", s.command_messages),
            ("transform_messages", s.transform_messages),
            ("scene_messages", s.scene_messages),
            ("wrench_messages", s.wrench_messages),
            ("joint_messages", s.joint_messages),
            ("force_messages", s.force_messages),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v.to_string()))
        .collect();
        if s.bus_messages > 0 {
            meta.insert("bus_messages".to_owned(), s.bus_messages.to_string());
        }
        self.w
            .write_metadata(&mcap::records::Metadata {
                name: "irb6_recording".to_owned(),
                metadata: meta,
            })
            .map_err(|e| self.mcap_err(&e))?;
        self.w.finish().map_err(|e| self.mcap_err(&e))?;
        Ok(self.stats.clone())
    }
}

/// The MCAP writer options of a recording (both profiles: [`super::mcap_file`]).
pub(super) fn write_options(
    chunk_size_bytes: u64,
    compression: ChunkCompression,
) -> super::mcap_file::WriteOptions {
    super::mcap_file::WriteOptions::new(chunk_size_bytes, compression)
}

/// The `irb6_run` metadata record.
pub(super) fn run_metadata(
    sc: &Scenario,
    seed: u64,
    (chunk_size_bytes, queue_segments, compression): (u64, usize, ChunkCompression),
) -> BTreeMap<String, String> {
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
    meta.insert("queue_segments".to_owned(), queue_segments.to_string());
    let c = compression.name();
    meta.insert(
        "compression".to_owned(),
        if c.is_empty() { "none" } else { c }.to_owned(),
    );
    meta
}

impl super::record_writer::RecordWriter for Writer {
    fn begin_variant(&mut self, index: usize, label: &str) -> Result<(), SimError> {
        self.begin(index, label)
    }
    fn record_cycle(&mut self, rec: &StateRecord, contact_n: f64) -> Result<(), SimError> {
        self.cycle(rec, contact_n)
    }
    fn end_variant(&mut self, error: Option<&str>) -> Result<(), SimError> {
        self.end(error)
    }
    fn record_command(&mut self, ev: &crate::command::CommandEvent) -> Result<(), SimError> {
        self.command(ev)
    }
    fn record_bus(&mut self, bytes: &[u8]) -> Result<(), SimError> {
        let v = self.variant;
        self.bus
            .write(&mut self.w, v, bytes)
            .map_err(|e| out_err(&self.path, e))
    }
    fn record_event(&mut self, time_s: f64, level: Level, message: &str) -> Result<(), SimError> {
        if self.channels.is_none() {
            return Ok(());
        }
        let t = self.clock.event_ns(time_s).max(self.last_time_ns);
        self.log(t, level, message)
    }
    fn flush(&mut self) -> Result<(), SimError> {
        self.w.flush().map_err(|e| self.err(chain(&e)))
    }
    fn close(&mut self) -> Result<RecordStats, SimError> {
        self.finish()
    }
}
