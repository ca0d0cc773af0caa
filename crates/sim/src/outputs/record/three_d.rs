//! The recorder's 3-D channels of a firmware scenario ([`crate::outputs::scene3d`]): the
//! transforms, the joint states, the force arrows and the scene of each variant; and the
//! robot itself — the URDF as the attachment `irb6.urdf` and on `/robot_description`
//! (`std_msgs/String` in JSON: `{"data": "<robot …>"}`, once at time 0), the chain the
//! transforms are computed with ([`scene3d::firmware_robot`]).

use std::collections::BTreeMap;

use firmware::StateRecord;
use foxglove::schemas::{FrameTransforms, JointStates, SceneUpdate};
use serde_json::json;

use super::chan::{Chan, McapW, add_sdk_schema, encode_sdk};
use crate::outputs::scene3d;
use crate::scenario::Scenario;

/// Name of the URDF attachment.
pub const URDF_ATTACHMENT: &str = "irb6.urdf";
/// The robot-description channel (the whole file, all variants).
pub const ROBOT_DESCRIPTION_TOPIC: &str = "/robot_description";

/// The JSON schema of `/robot_description` (one string property: no type arrays).
const STRING_SCHEMA: &str = r#"{"title":"std_msgs/String","type":"object","properties":{"data":{"type":"string","description":"the URDF (XML) of the IRb 6 chain"}},"required":["data"]}"#;

/// Messages written on the 3-D channels.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Counts {
    pub(super) transforms: u64,
    pub(super) scenes: u64,
    pub(super) joints: u64,
    pub(super) forces: u64,
}

/// The 3-D channels of the current variant.
struct Channels {
    tf: Chan,
    scene: Chan,
    joints: Chan,
    force: Chan,
}

/// State of the 3-D channels.
pub(super) struct ThreeD {
    schemas: [u16; 3],
    channels: Option<Channels>,
    robot: kinematics::Irb6,
    /// the chain's fixed joint origins
    origins: [twin::urdf::Iso; 6],
    buf: Vec<u8>,
    /// the current variant's messages, reused: built at its start (names, frame ids, the
    /// scene), their times, angles and forces set in place, so a cycle allocates nothing
    joints: JointStates,
    tf: FrameTransforms,
    arrows: SceneUpdate,
    scene: SceneUpdate,
    surface: Option<([f64; 3], [f64; 3])>,
    tf_every: u64,
    scene_every: u64,
    /// cycle index in the variant
    index: u64,
    pub(super) counts: Counts,
}

impl ThreeD {
    /// The 3-D schemas, the URDF attachment and `/robot_description` of an experiment with an
    /// arm (`None`: the chapter-4 model, whose experiment has no start pose, has no arm).
    pub(super) fn add(w: &mut McapW, sc: &Scenario) -> mcap::McapResult<Option<Self>> {
        if crate::experiments::of(sc.kind).start_pose_rad().is_none() {
            return Ok(None);
        }
        let robot = scene3d::firmware_robot();
        let urdf = scene3d::robot_urdf()
            .map_err(|e| mcap::McapError::Io(std::io::Error::other(e.to_string())))?;
        w.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: URDF_ATTACHMENT.to_owned(),
            media_type: "application/xml".to_owned(),
            data: std::borrow::Cow::Borrowed(urdf.as_bytes()),
        })?;
        let s = w.add_schema("std_msgs/String", "jsonschema", STRING_SCHEMA.as_bytes())?;
        let ch = w.add_channel(s, ROBOT_DESCRIPTION_TOPIC, "json", &BTreeMap::new())?;
        let data = serde_json::to_vec(&json!({ "data": urdf })).unwrap_or_default();
        Chan::new(ch).put(w, 0, &data)?;
        let schemas = [
            add_sdk_schema::<FrameTransforms>(w)?,
            add_sdk_schema::<SceneUpdate>(w)?,
            add_sdk_schema::<JointStates>(w)?,
        ];
        Ok(Some(Self {
            schemas,
            channels: None,
            robot,
            origins: twin::urdf::joint_origins(&robot),
            buf: Vec::with_capacity(2048),
            joints: scene3d::joint_states(0, &[0.0; 5]),
            tf: FrameTransforms::default(),
            arrows: SceneUpdate::default(),
            scene: SceneUpdate::default(),
            surface: scene3d::surface_of(sc, &robot),
            tf_every: scene3d::decimation(sc.controller_dt_s),
            scene_every: scene3d::scene_every(sc.controller_dt_s),
            index: 0,
            counts: Counts::default(),
        }))
    }

    /// The channels of variant `index`.
    pub(super) fn begin(&mut self, w: &mut McapW, index: usize) -> mcap::McapResult<()> {
        let md = BTreeMap::new();
        let [tf_s, scene_s, joints_s] = self.schemas;
        let mut ch = |schema, kind: &str| {
            w.add_channel(schema, &format!("/irb6/v{index}/{kind}"), "protobuf", &md)
                .map(Chan::new)
        };
        self.channels = Some(Channels {
            tf: ch(tf_s, "tf")?,
            scene: ch(scene_s, "scene")?,
            joints: ch(joints_s, "joints")?,
            force: ch(scene_s, "force")?,
        });
        let origins = &self.origins;
        self.tf = scene3d::frame_transforms(0, &scene3d::frame_ids(index), origins, &[0.0; 5]);
        self.arrows = scene3d::force_arrows(0, index, [0.0; 3], 0, [0.0; 3], [0.0; 3]);
        self.scene = scene3d::scene_update(0, index, &self.robot, self.surface);
        self.index = 0;
        Ok(())
    }

    /// The joint states of this cycle; the decimated transforms and force arrows; the ~1 Hz
    /// scene ([`crate::outputs::scene3d`]).
    pub(super) fn cycle(
        &mut self,
        w: &mut McapW,
        t: u64,
        rec: &StateRecord,
    ) -> mcap::McapResult<()> {
        let Some(ch) = &mut self.channels else {
            return Ok(());
        };
        let i = self.index;
        self.index += 1;
        // = scene3d::joint_states(t, &rec.q_rad), without building the names every cycle
        self.joints.timestamp = Some(scene3d::timestamp(t));
        for (j, &q) in self.joints.joints.iter_mut().zip(&rec.q_rad) {
            j.position = Some(q);
        }
        encode_sdk(&mut self.buf, &self.joints);
        ch.joints.put(w, t, &self.buf)?;
        self.counts.joints += 1;
        if i.is_multiple_of(self.tf_every) {
            scene3d::set_frame_transforms(&mut self.tf, t, &self.origins, &rec.q_rad);
            encode_sdk(&mut self.buf, &self.tf);
            ch.tf.put(w, t, &self.buf)?;
            self.counts.transforms += 1;
            let tool = scene3d::chain(&self.origins, &rec.q_rad)
                .iter()
                .fold(twin::urdf::Iso::IDENTITY, |a, b| a.mul(b))
                .t_mm;
            let f = [0, 1, 2].map(|k| rec.force_n[k]);
            let forces = [f, rec.force_ref_n];
            scene3d::set_force_arrows(&mut self.arrows, t, tool, rec.mode, forces);
            encode_sdk(&mut self.buf, &self.arrows);
            ch.force.put(w, t, &self.buf)?;
            self.counts.forces += 1;
        }
        if i.is_multiple_of(self.scene_every) {
            scene3d::set_scene_time(&mut self.scene, t);
            encode_sdk(&mut self.buf, &self.scene);
            ch.scene.put(w, t, &self.buf)?;
            self.counts.scenes += 1;
        }
        Ok(())
    }
}
