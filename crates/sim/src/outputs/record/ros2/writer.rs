//! The writer of the `ros2` profile: the same calls as the default writer
//! ([`super::super::record_writer::RecordWriter`], on the loop's thread), the same log lines ([`super::super::events`]) and the same
//! transforms ([`crate::outputs::scene3d`]), written as `ros2msg`/`cdr` channels:
//!
//! | topic (variant 0; variant `i ≥ 1` under `/v<i>`) | type | rate |
//! |---|---|---|
//! | `/irb6/state` | `irb6_msgs/msg/State` | every cycle |
//! | `/jr3/wrench`, `/jr3/wrench_reference` | `geometry_msgs/msg/WrenchStamped` | every cycle |
//! | `/joint_states` | `sensor_msgs/msg/JointState` | every cycle (an arm) |
//! | `/tf` | `tf2_msgs/msg/TFMessage` | ≈ 30 Hz (an arm) |
//! | `/rosout` (all variants) | `rcl_interfaces/msg/Log` | events |
//! | `/robot_description` | `std_msgs/msg/String` | once at t = 0 (an arm) |
//!
//! Every channel carries its `offered_qos_profiles` ([`super::qos`]: `/robot_description`
//! latched). Frame ids are the URDF's link names (`base_link` … `tool`), prefixed `v<i>/` for variant
//! `i ≥ 1`; the tree's root is `world`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use firmware::StateRecord;

use super::super::chan::{Chan, McapW, Sink};
use super::super::events::{self, Level, TimeBase};
use super::super::record_writer::RecordWriter;
use super::super::writer::{
    ChunkCompression, RecordStats, chain, out_err, run_metadata, time_ns, write_options,
};
use super::msgs::{self, STATE_TYPE};
use super::qos;
use crate::error::SimError;
use crate::outputs::scene3d;
use crate::scenario::Scenario;

/// The schema names of the profile, in the order their ids are kept.
const TYPES: [&str; 7] = [
    STATE_TYPE,
    "geometry_msgs/msg/WrenchStamped",
    "sensor_msgs/msg/JointState",
    "tf2_msgs/msg/TFMessage",
    "rcl_interfaces/msg/Log",
    "std_msgs/msg/String",
    "builtin_interfaces/msg/Time",
];

/// The URDF's joint names (`joint1` … `joint5`).
pub const JOINT_NAMES: [&str; 5] = ["joint1", "joint2", "joint3", "joint4", "joint5"];

/// The topic prefix of variant `i` (`""` for variant 0, `/v<i>` after).
#[must_use]
pub fn namespace(variant: usize) -> String {
    if variant == 0 {
        String::new()
    } else {
        format!("/v{variant}")
    }
}

/// The frame id of URDF link `link` in variant `variant` (the link itself for variant 0).
#[must_use]
pub fn frame(variant: usize, link: &str) -> String {
    if variant == 0 {
        link.to_owned()
    } else {
        scene3d::frame_id(variant, link)
    }
}

/// The arm's part of the profile (firmware scenarios).
struct Arm {
    origins: [twin::urdf::Iso; 6],
    tf_every: u64,
    joints: Chan,
    tf: Chan,
    /// the current variant's transforms, built at its start and set in place each time
    /// (nothing allocated in a cycle)
    transforms: foxglove::schemas::FrameTransforms,
}

/// The channels of the current variant.
struct Channels {
    state: Chan,
    wrench: Chan,
    wrench_ref: Chan,
}

/// The `ros2` profile's writer.
pub(in super::super) struct Ros2Writer {
    w: McapW,
    path: PathBuf,
    schemas: [u16; 7],
    rosout: Chan,
    channels: Option<Channels>,
    arm: Option<Arm>,
    frames: [String; 7],
    prev: Option<events::PrevCycle>,
    /// the z contact as the metrics see it
    z_contact: events::ZContact,
    last_time_ns: u64,
    index: u64,
    run_seq: u64,
    variant: usize,
    stats: RecordStats,
    buf: Vec<u8>,
    /// header stamps and log times = experiment time (the CSV's `t_s`)
    clock: TimeBase,
}

impl Ros2Writer {
    /// Header (profile `ros2`), schemas, `/rosout`, the URDF (attachment and
    /// `/robot_description`) of an experiment with an arm, the `irb6_run` metadata.
    pub(in super::super) fn create(
        path: &Path,
        sink: Box<dyn Sink>,
        sc: &Scenario,
        seed: u64,
        (chunk_size_bytes, queue_segments, compression): (u64, usize, ChunkCompression),
    ) -> Result<Self, SimError> {
        let e = |e: mcap::McapError| out_err(path, chain(&e));
        let mut w = write_options(chunk_size_bytes, compression)
            .profile("ros2")
            .create(std::io::BufWriter::with_capacity(64 * 1024, sink))
            .map_err(e)?;
        let mut schemas = [0u16; 7];
        for (k, name) in TYPES.iter().enumerate() {
            schemas[k] = w
                .add_schema(name, "ros2msg", msgs::schema(name).as_bytes())
                .map_err(e)?;
        }
        let rosout = Chan::new(
            w.add_channel(
                schemas[4],
                "/rosout",
                "cdr",
                &qos::channel_metadata("/rosout"),
            )
            .map_err(e)?,
        );
        let has_arm = crate::experiments::of(sc.kind).start_pose_rad().is_some();
        let mut buf = Vec::with_capacity(4096);
        let arm = if has_arm {
            let robot = scene3d::firmware_robot();
            let urdf = scene3d::robot_urdf()?;
            w.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: super::super::URDF_ATTACHMENT.to_owned(),
                media_type: "application/xml".to_owned(),
                data: std::borrow::Cow::Borrowed(urdf.as_bytes()),
            })
            .map_err(e)?;
            let ch = w
                .add_channel(
                    schemas[5],
                    super::super::ROBOT_DESCRIPTION_TOPIC,
                    "cdr",
                    &qos::channel_metadata(super::super::ROBOT_DESCRIPTION_TOPIC),
                )
                .map_err(e)?;
            msgs::string(&mut buf, &urdf);
            Chan::new(ch).put(&mut w, 0, &buf).map_err(e)?;
            Some(Arm {
                origins: twin::urdf::joint_origins(&robot),
                tf_every: scene3d::decimation(sc.controller_dt_s),
                joints: Chan::new(0),
                tf: Chan::new(0),
                transforms: foxglove::schemas::FrameTransforms::default(),
            })
        } else {
            None
        };
        let mut meta = run_metadata(sc, seed, (chunk_size_bytes, queue_segments, compression));
        meta.insert("profile".to_owned(), "ros2".to_owned());
        w.write_metadata(&mcap::records::Metadata {
            name: "irb6_run".to_owned(),
            metadata: meta,
        })
        .map_err(e)?;
        Ok(Self {
            w,
            path: path.to_path_buf(),
            schemas,
            rosout,
            channels: None,
            arm,
            frames: twin::urdf::LINKS.map(|l| frame(0, l)),
            prev: None,
            z_contact: events::ZContact::default(),
            last_time_ns: 0,
            index: 0,
            run_seq: 0,
            variant: 0,
            stats: RecordStats::default(),
            buf,
            clock: TimeBase::default(),
        })
    }

    fn err(&self, e: &mcap::McapError) -> SimError {
        out_err(&self.path, chain(e))
    }

    fn begin(&mut self, index: usize) -> Result<(), SimError> {
        let ns = namespace(index);
        let s = self.schemas;
        let w = &mut self.w;
        let mut add = |schema: u16, topic: &str| {
            let topic = format!("{ns}{topic}");
            w.add_channel(schema, &topic, "cdr", &qos::channel_metadata(&topic))
                .map(Chan::new)
        };
        let r = (|| {
            let chs = Channels {
                state: add(s[0], "/irb6/state")?,
                wrench: add(s[1], "/jr3/wrench")?,
                wrench_ref: add(s[1], "/jr3/wrench_reference")?,
            };
            let arm = match &self.arm {
                Some(_) => Some((add(s[2], "/joint_states")?, add(s[3], "/tf")?)),
                None => None,
            };
            Ok::<_, mcap::McapError>((chs, arm))
        })();
        let (chs, arm_chs) = r.map_err(|e| self.err(&e))?;
        self.frames = twin::urdf::LINKS.map(|l| frame(index, l));
        if let (Some(a), Some((j, t))) = (&mut self.arm, arm_chs) {
            a.joints = j;
            a.tf = t;
            a.transforms = scene3d::frame_transforms(0, &self.frames, &a.origins, &[0.0; 5]);
        }
        self.channels = Some(chs);
        self.prev = None;
        self.z_contact = events::ZContact::default();
        self.last_time_ns = 0;
        self.index = 0;
        self.variant = index;
        self.clock.reset();
        Ok(())
    }

    fn log(&mut self, t: u64, level: Level, message: &str) -> Result<(), SimError> {
        let name = format!("sim/v{}", self.variant);
        msgs::log(&mut self.buf, t, level.ros(), &name, message);
        let r = self.rosout.put(&mut self.w, t, &self.buf);
        r.map_err(|e| self.err(&e))?;
        self.stats.log_messages += 1;
        Ok(())
    }

    fn cycle(&mut self, rec: &StateRecord, contact_n: f64) -> Result<(), SimError> {
        let Some(chs) = &mut self.channels else {
            return Err(out_err(
                &self.path,
                "a cycle arrived before its variant began",
            ));
        };
        // strictly increasing per channel even if a record repeats a time
        let t_s = self.clock.record_s(rec.time_s);
        let t = time_ns(t_s).max(if chs.state.seq == 0 {
            0
        } else {
            self.last_time_ns + 1
        });
        self.last_time_ns = t;
        let (w, buf, base) = (&mut self.w, &mut self.buf, &self.frames[0]);
        let extra = (self.variant, self.run_seq, contact_n);
        let r = (|| {
            msgs::state(buf, t, base, rec, extra);
            chs.state.put(w, t, buf)?;
            let f = scene3d::force_in_base_n(rec.mode, [0, 1, 2].map(|k| rec.force_n[k]));
            msgs::wrench_stamped(buf, t, base, f, [0.0, 0.0, rec.force_n[3]]);
            chs.wrench.put(w, t, buf)?;
            let f = scene3d::force_in_base_n(rec.mode, rec.force_ref_n);
            msgs::wrench_stamped(buf, t, base, f, [0.0; 3]);
            chs.wrench_ref.put(w, t, buf)
        })();
        r.map_err(|e| self.err(&e))?;
        self.stats.state_messages += 1;
        self.stats.wrench_messages += 1;
        self.run_seq += 1;
        self.arm_cycle(t, rec)?;
        let (prev, vt) = (self.prev, (self.variant, t_s));
        for (lvl, m) in events::cycle_events(prev, rec, vt, contact_n, &mut self.z_contact) {
            self.log(t, lvl, &m)?;
        }
        self.prev = Some(events::PrevCycle::of(rec));
        Ok(())
    }

    /// The joint states of every cycle and the decimated transforms.
    fn arm_cycle(&mut self, t: u64, rec: &StateRecord) -> Result<(), SimError> {
        let Some(a) = &mut self.arm else {
            return Ok(());
        };
        let (w, buf) = (&mut self.w, &mut self.buf);
        let i = self.index;
        self.index += 1;
        let r = (|| {
            msgs::joint_state(buf, t, &JOINT_NAMES, &rec.q_rad);
            a.joints.put(w, t, buf)?;
            self.stats.joint_messages += 1;
            if i.is_multiple_of(a.tf_every) {
                scene3d::set_frame_transforms(&mut a.transforms, t, &a.origins, &rec.q_rad);
                msgs::tf_message(buf, t, &a.transforms);
                a.tf.put(w, t, buf)?;
                self.stats.transform_messages += 1;
            }
            Ok(())
        })();
        r.map_err(|e: mcap::McapError| out_err(&self.path, chain(&e)))
    }

    fn finish(&mut self) -> Result<RecordStats, SimError> {
        self.stats.path = self.path.clone();
        let s = &self.stats;
        let meta: BTreeMap<String, String> = [
            ("state_messages", s.state_messages),
            ("log_messages", s.log_messages),
            ("transform_messages", s.transform_messages),
            ("wrench_messages", s.wrench_messages),
            ("joint_messages", s.joint_messages),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v.to_string()))
        .collect();
        let r = self.w.write_metadata(&mcap::records::Metadata {
            name: "irb6_recording".to_owned(),
            metadata: meta,
        });
        r.and_then(|()| self.w.finish()).map_err(|e| self.err(&e))?;
        Ok(self.stats.clone())
    }
}

impl RecordWriter for Ros2Writer {
    fn begin_variant(&mut self, index: usize, _label: &str) -> Result<(), SimError> {
        self.begin(index)
    }
    fn record_cycle(&mut self, rec: &StateRecord, contact_n: f64) -> Result<(), SimError> {
        self.cycle(rec, contact_n)
    }
    fn end_variant(&mut self, error: Option<&str>) -> Result<(), SimError> {
        if self.channels.is_some() {
            let t = self.last_time_ns + 1;
            self.last_time_ns = t;
            let (lvl, m) = events::end_line(self.variant, error);
            self.log(t, lvl, &m)?;
        }
        Ok(())
    }
    fn record_command(&mut self, ev: &crate::command::CommandEvent) -> Result<(), SimError> {
        let t = self.clock.event_ns(ev.time_s).max(self.last_time_ns);
        let (lvl, m) = events::command_line(ev);
        self.log(t, lvl, &m)
    }
    fn record_bus(&mut self, _bytes: &[u8]) -> Result<(), SimError> {
        Err(out_err(
            &self.path,
            "the bus trace (--record-bus) is recorded in the foxglove profile only",
        ))
    }
    fn record_event(&mut self, time_s: f64, level: Level, message: &str) -> Result<(), SimError> {
        if self.channels.is_none() {
            return Ok(());
        }
        let t = self.clock.event_ns(time_s).max(self.last_time_ns);
        self.log(t, level, message)
    }
    fn flush(&mut self) -> Result<(), SimError> {
        self.w.flush().map_err(|e| self.err(&e))
    }
    fn close(&mut self) -> Result<RecordStats, SimError> {
        self.finish()
    }
}
