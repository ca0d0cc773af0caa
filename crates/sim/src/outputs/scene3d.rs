//! Foxglove 3-D channels of `run.mcap`: `foxglove.FrameTransforms` (the link frames from the
//! measured joint angles) and `foxglove.SceneUpdate` (the arm's links, the tool and the
//! table), so Foxglove's 3-D panel shows the robot moving.
//!
//! # Channels (firmware scenarios; the chapter-4 model has no joints)
//! - `/irb6/v<i>/tf` (`foxglove.FrameTransforms`): `world → v<i>/base_link` (identity) and
//!   the chain [`twin::urdf::link_transforms`] of the record's `q_rad` (`v<i>/base_link →
//!   v<i>/link1 → … → v<i>/link5 → v<i>/tool`), m, at a decimated rate: every
//!   [`decimation`]-th cycle of the variant (≈ [`TF_RATE_HZ`]: every 7th 4.9 ms cycle = 29.2
//!   Hz, every 4th 8.3 ms cycle = 30 Hz), starting with its first cycle, at that cycle's
//!   time. The frame prefix `v<i>/` keeps variants apart (they overlay in time).
//! - `/irb6/v<i>/scene` (`foxglove.SceneUpdate`): one cylinder per link (from its frame to
//!   the next joint, [`twin::urdf::link_segments_mm`]; a cube for the zero-length wrist
//!   link), a cube at the tool, all `frame_locked` to their link frames; and the table, a
//!   thin cube in `world` at the scenario's plane pose (point, normal), top face on the plane.
//!   Written at the variant's first cycle and then once per simulated second
//!   ([`scene_every`]), so a viewer that seeks still finds it.
//!
//! The schemas ([`frame_transforms_schema`], [`scene_update_schema`]) follow Foxglove's
//! published JSON schemas field by field (names, types, nesting); the scene schema lists the
//! primitive kinds written here (cubes, cylinders) and the deletions.
//!
//! Written by the recorder's writer thread (off the hot path): the loop only queues records.

use kinematics::Irb6;
use serde_json::{Value, json};
use twin::urdf::{self, Iso, LINK_RADIUS_MM, LINKS};

use crate::scenario::Scenario;

/// Target rate of the transforms, Hz.
pub const TF_RATE_HZ: f64 = 30.0;

/// Transforms every `n`-th cycle: `max(1, round(1 / (TF_RATE_HZ · dt)))`.
#[must_use]
pub fn decimation(controller_dt_s: f64) -> u64 {
    let n = (1.0 / (TF_RATE_HZ * controller_dt_s)).round();
    if n.is_finite() && n >= 1.0 {
        n as u64
    } else {
        1
    }
}

/// The scene every `n`-th cycle (≈ 1 s; a multiple of [`decimation`]).
#[must_use]
pub fn scene_every(controller_dt_s: f64) -> u64 {
    let d = decimation(controller_dt_s);
    let per_s = (1.0 / controller_dt_s).round();
    let n = if per_s.is_finite() && per_s >= 1.0 {
        per_s as u64
    } else {
        1
    };
    n.div_ceil(d).max(1) * d
}

/// The robot description the firmware computes `x_mm` with (the thesis presets'), so the
/// tool frame of [`frame_transforms_json`] lands on the recorded tool position.
#[must_use]
pub fn firmware_robot() -> Irb6 {
    firmware::FirmwareConfig::thesis_5_1().robot
}

/// The table of a firmware scenario as (point, unit normal), mm, as its experiment places it
/// for the start pose of `robot` ([`crate::experiments::table_pose`]). `None` for the
/// chapter-4 model (no arm).
#[must_use]
pub fn surface_of(sc: &Scenario, robot: &Irb6) -> Option<([f64; 3], [f64; 3])> {
    crate::experiments::table_pose(sc, robot)
}

fn time(t_ns: u64) -> Value {
    json!({"sec": t_ns / 1_000_000_000, "nsec": t_ns % 1_000_000_000})
}

fn v3(v: [f64; 3]) -> Value {
    json!({"x": v[0], "y": v[1], "z": v[2]})
}

fn quat(q: [f64; 4]) -> Value {
    json!({"x": q[0], "y": q[1], "z": q[2], "w": q[3]})
}

/// Frame id of link `name` in variant `variant`.
#[must_use]
pub fn frame_id(variant: usize, name: &str) -> String {
    format!("v{variant}/{name}")
}

/// The `foxglove.FrameTransforms` message of one cycle (translations in m).
#[must_use]
pub fn frame_transforms_json(t_ns: u64, variant: usize, robot: &Irb6, q_rad: &[f64; 5]) -> Value {
    let mut tfs = vec![json!({
        "timestamp": time(t_ns),
        "parent_frame_id": "world",
        "child_frame_id": frame_id(variant, LINKS[0]),
        "translation": v3([0.0; 3]),
        "rotation": quat([0.0, 0.0, 0.0, 1.0]),
    })];
    // a non-finite angle (a fault) must not reach the viewer: hold the joints at 0
    let q = if q_rad.iter().all(|x| x.is_finite()) {
        *q_rad
    } else {
        [0.0; 5]
    };
    for (k, t) in urdf::link_transforms(robot, &q).iter().enumerate() {
        tfs.push(json!({
            "timestamp": time(t_ns),
            "parent_frame_id": frame_id(variant, LINKS[k]),
            "child_frame_id": frame_id(variant, LINKS[k + 1]),
            "translation": v3(t.t_mm.map(|x| x / 1e3)),
            "rotation": quat(t.quaternion_xyzw()),
        }));
    }
    json!({ "transforms": tfs })
}

/// [`frame_transforms_json`] written straight into `buf` (cleared first; the same JSON
/// text as serialising the value, up to float formatting): the recorder's per-message path,
/// no intermediate `Value`. `frames` are the 7 frame ids of the variant ([`frame_ids`]).
pub fn write_frame_transforms(
    buf: &mut Vec<u8>,
    t_ns: u64,
    frames: &[String; 7],
    origins: &[Iso; 6],
    q_rad: &[f64; 5],
) {
    use std::io::Write as _;
    let q = if q_rad.iter().all(|x| x.is_finite()) {
        *q_rad
    } else {
        [0.0; 5]
    };
    let (sec, nsec) = (t_ns / 1_000_000_000, t_ns % 1_000_000_000);
    let num = |buf: &mut Vec<u8>, x: f64| {
        let _ = serde_json::to_writer(&mut *buf, &x);
    };
    buf.clear();
    buf.extend_from_slice(b"{\"transforms\":[");
    for k in 0..7 {
        let (parent, child, t) = if k == 0 {
            ("world", frames[0].as_str(), Iso::IDENTITY)
        } else {
            let t = if k <= 5 {
                origins[k - 1].mul(&Iso::rz(q[k - 1]))
            } else {
                origins[5]
            };
            (frames[k - 1].as_str(), frames[k].as_str(), t)
        };
        if k > 0 {
            buf.push(b',');
        }
        let _ = write!(
            buf,
            "{{\"timestamp\":{{\"sec\":{sec},\"nsec\":{nsec}}},\"parent_frame_id\":\"{parent}\",\"child_frame_id\":\"{child}\",\"translation\":{{"
        );
        for (i, (key, v)) in ["x", "y", "z"].iter().zip(t.t_mm).enumerate() {
            if i > 0 {
                buf.push(b',');
            }
            let _ = write!(buf, "\"{key}\":");
            num(buf, v / 1e3);
        }
        buf.extend_from_slice(b"},\"rotation\":{");
        for (i, (key, v)) in ["x", "y", "z", "w"]
            .iter()
            .zip(t.quaternion_xyzw())
            .enumerate()
        {
            if i > 0 {
                buf.push(b',');
            }
            let _ = write!(buf, "\"{key}\":");
            num(buf, v);
        }
        buf.extend_from_slice(b"}}");
    }
    buf.extend_from_slice(b"]}");
}

/// The 7 frame ids of variant `variant` (`v<i>/base_link` … `v<i>/tool`).
#[must_use]
pub fn frame_ids(variant: usize) -> [String; 7] {
    LINKS.map(|n| frame_id(variant, n))
}

/// Rotation taking +z to the unit vector `d`.
fn z_to(d: [f64; 3]) -> Iso {
    let pitch = d[2].clamp(-1.0, 1.0).acos();
    let yaw = if pitch.abs() < 1e-12 || (pitch - std::f64::consts::PI).abs() < 1e-12 {
        0.0
    } else {
        d[1].atan2(d[0])
    };
    let (sp, cp) = pitch.sin_cos();
    let ry = Iso {
        r: [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]],
        t_mm: [0.0; 3],
    };
    Iso::rz(yaw).mul(&ry)
}

fn pose(p_m: [f64; 3], r: &Iso) -> Value {
    json!({"position": v3(p_m), "orientation": quat(r.quaternion_xyzw())})
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

fn entity(t_ns: u64, frame: String, id: &str, locked: bool) -> Value {
    json!({
        "timestamp": time(t_ns),
        "frame_id": frame,
        "id": id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": locked,
        "metadata": [],
        "cubes": [],
        "cylinders": [],
    })
}

/// The `foxglove.SceneUpdate` message: the links, the tool and the table (module docs).
#[must_use]
pub fn scene_update_json(
    t_ns: u64,
    variant: usize,
    robot: &Irb6,
    surface: Option<([f64; 3], [f64; 3])>,
) -> Value {
    let mut ents = Vec::new();
    let orange = color(1.0, 0.55, 0.1, 1.0);
    let d_m = 2.0 * LINK_RADIUS_MM / 1e3;
    for (k, seg) in urdf::link_segments_mm(robot).iter().enumerate() {
        let name = LINKS[k + 1];
        let mut e = entity(t_ns, frame_id(variant, name), name, true);
        let len = (seg[0] * seg[0] + seg[1] * seg[1] + seg[2] * seg[2]).sqrt();
        if len > 1e-9 {
            let r = z_to(seg.map(|x| x / len));
            e["cylinders"] = json!([{
                "pose": pose(seg.map(|x| x / 2e3), &r),
                "size": v3([d_m, d_m, len / 1e3]),
                "bottom_scale": 1.0,
                "top_scale": 1.0,
                "color": orange,
            }]);
        } else {
            e["cubes"] = json!([{
                "pose": pose([0.0; 3], &Iso::IDENTITY),
                "size": v3([d_m, d_m, d_m]),
                "color": orange,
            }]);
        }
        ents.push(e);
    }
    let mut tool = entity(t_ns, frame_id(variant, LINKS[6]), "tool", true);
    tool["cubes"] = json!([{
        "pose": pose([0.0; 3], &Iso::IDENTITY),
        "size": v3([0.04, 0.04, 0.04]),
        "color": color(0.2, 0.6, 1.0, 1.0),
    }]);
    ents.push(tool);
    if let Some((p, n)) = surface {
        let thick_m = 0.02;
        let r = z_to(n);
        // top face on the plane
        let c = [0, 1, 2].map(|i| p[i] / 1e3 - n[i] * thick_m / 2.0);
        let mut e = entity(t_ns, "world".to_owned(), "surface", false);
        e["cubes"] = json!([{
            "pose": pose(c, &r),
            "size": v3([0.8, 0.8, thick_m]),
            "color": color(0.6, 0.45, 0.3, 0.8),
        }]);
        ents.push(e);
    }
    json!({"deletions": [], "entities": ents})
}

fn s_time(desc: &str) -> Value {
    json!({"type": "object", "title": "time", "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}},
        "description": desc})
}

fn s_v3(desc: &str) -> Value {
    json!({"title": "foxglove.Vector3", "description": desc, "type": "object", "properties": {
        "x": {"type": "number", "description": "x coordinate length"},
        "y": {"type": "number", "description": "y coordinate length"},
        "z": {"type": "number", "description": "z coordinate length"}}})
}

fn s_quat(desc: &str) -> Value {
    json!({"title": "foxglove.Quaternion", "description": desc, "type": "object", "properties": {
        "x": {"type": "number", "description": "x value"},
        "y": {"type": "number", "description": "y value"},
        "z": {"type": "number", "description": "z value"},
        "w": {"type": "number", "description": "w value"}}})
}

fn s_pose(desc: &str) -> Value {
    json!({"title": "foxglove.Pose", "description": desc, "type": "object", "properties": {
        "position": s_v3("Point denoting position in 3D space"),
        "orientation": s_quat("Quaternion denoting orientation in 3D space")}})
}

fn s_color(desc: &str) -> Value {
    json!({"title": "foxglove.Color", "description": desc, "type": "object", "properties": {
        "r": {"type": "number", "description": "Red value between 0 and 1"},
        "g": {"type": "number", "description": "Green value between 0 and 1"},
        "b": {"type": "number", "description": "Blue value between 0 and 1"},
        "a": {"type": "number", "description": "Alpha value between 0 and 1"}}})
}

/// Foxglove's `foxglove.FrameTransforms` JSON schema.
#[must_use]
pub fn frame_transforms_schema() -> String {
    let s = json!({
        "title": "foxglove.FrameTransforms",
        "description": "An array of FrameTransform messages",
        "type": "object",
        "properties": {"transforms": {"type": "array", "description": "Array of transforms",
            "items": {"title": "foxglove.FrameTransform",
                "description": "A transform between two reference frames in 3D space",
                "type": "object", "properties": {
                    "timestamp": s_time("Timestamp of transform"),
                    "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
                    "child_frame_id": {"type": "string", "description": "Name of the child frame"},
                    "translation": s_v3("Translation component of the transform"),
                    "rotation": s_quat("Rotation component of the transform")}}}}
    });
    serde_json::to_string_pretty(&s).unwrap_or_default()
}

/// Foxglove's `foxglove.SceneUpdate` JSON schema (the deletions and the entity fields, with
/// the cube and cylinder primitives written here).
#[must_use]
pub fn scene_update_schema() -> String {
    let cube = json!({"title": "foxglove.CubePrimitive",
        "description": "A primitive representing a cube or rectangular prism", "type": "object",
        "properties": {
            "pose": s_pose("Position of the center of the cube and orientation of the cube"),
            "size": s_v3("Size of the cube along each axis"),
            "color": s_color("Color of the cube")}});
    let cylinder = json!({"title": "foxglove.CylinderPrimitive",
        "description": "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
        "type": "object", "properties": {
            "pose": s_pose("Position of the center of the cylinder and orientation of the cylinder. The flat face(s) are perpendicular to the z-axis."),
            "size": s_v3("Size of the cylinder's bounding box"),
            "bottom_scale": {"type": "number", "description": "0-1, ratio of the diameter of the cylinder's bottom face (min z) to the bottom of the bounding box"},
            "top_scale": {"type": "number", "description": "0-1, ratio of the diameter of the cylinder's top face (max z) to the top of the bounding box"},
            "color": s_color("Color of the cylinder")}});
    let s = json!({
        "title": "foxglove.SceneUpdate",
        "description": "An update to the entities displayed in a 3D scene",
        "type": "object",
        "properties": {
            "deletions": {"type": "array", "description": "Scene entities to delete",
                "items": {"title": "foxglove.SceneEntityDeletion",
                    "description": "Command to remove previously published entities",
                    "type": "object", "properties": {
                        "timestamp": s_time("Timestamp of the deletion. Only matching entities earlier than this timestamp will be deleted."),
                        "type": {"title": "foxglove.SceneEntityDeletionType",
                            "description": "Type of deletion action to perform",
                            "oneOf": [{"title": "MATCHING_ID", "const": 0}, {"title": "ALL", "const": 1}]},
                        "id": {"type": "string", "description": "Identifier which must match if `type` is `MATCHING_ID`."}}}},
            "entities": {"type": "array", "description": "Scene entities to add or replace",
                "items": {"title": "foxglove.SceneEntity",
                    "description": "A visual element in a 3D scene. An entity may be composed of multiple primitives which all share the same frame of reference.",
                    "type": "object", "properties": {
                        "timestamp": s_time("Timestamp of the entity"),
                        "frame_id": {"type": "string", "description": "Frame of reference"},
                        "id": {"type": "string", "description": "Identifier for the entity. A entity will replace any prior entity on the same topic with the same `id`."},
                        "lifetime": {"type": "object", "title": "duration", "properties": {
                            "sec": {"type": "integer"},
                            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}},
                            "description": "Length of time (relative to `timestamp`) after which the entity should be automatically removed. Zero value indicates the entity should remain visible until it is replaced or deleted."},
                        "frame_locked": {"type": "boolean", "description": "Whether the entity should keep its location in the fixed frame (false) or follow the frame specified in `frame_id` as it moves relative to the fixed frame (true)"},
                        "metadata": {"type": "array", "description": "Additional user-provided metadata associated with the entity. Keys must be unique.",
                            "items": {"title": "foxglove.KeyValuePair", "type": "object", "properties": {
                                "key": {"type": "string"}, "value": {"type": "string"}}}},
                        "cubes": {"type": "array", "items": cube, "description": "Cube primitives"},
                        "cylinders": {"type": "array", "items": cylinder, "description": "Cylinder primitives"}}}}
        }
    });
    serde_json::to_string_pretty(&s).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_are_about_30_hz_and_the_scene_about_1_hz() {
        assert_eq!(decimation(0.0049), 7);
        assert_eq!(decimation(1.0 / 120.0), 4);
        assert_eq!(decimation(0.1), 1);
        assert_eq!(scene_every(0.0049), 210);
        assert_eq!(scene_every(1.0 / 120.0), 120);
    }

    #[test]
    fn composed_transforms_land_on_the_fk_tool_point_and_z_to_maps_z() {
        let robot = firmware_robot();
        let q = [0.3, 0.1, -0.2, 0.4, 0.5];
        let v = frame_transforms_json(5, 0, &robot, &q);
        let tfs = v["transforms"].as_array().unwrap();
        assert_eq!(tfs.len(), 7);
        let mut acc = Iso::IDENTITY;
        for t in tfs {
            let tr = &t["translation"];
            let r = &t["rotation"];
            let (x, y, z, w) = (
                r["x"].as_f64().unwrap(),
                r["y"].as_f64().unwrap(),
                r["z"].as_f64().unwrap(),
                r["w"].as_f64().unwrap(),
            );
            let m = Iso {
                r: [
                    [
                        1.0 - 2.0 * (y * y + z * z),
                        2.0 * (x * y - z * w),
                        2.0 * (x * z + y * w),
                    ],
                    [
                        2.0 * (x * y + z * w),
                        1.0 - 2.0 * (x * x + z * z),
                        2.0 * (y * z - x * w),
                    ],
                    [
                        2.0 * (x * z - y * w),
                        2.0 * (y * z + x * w),
                        1.0 - 2.0 * (x * x + y * y),
                    ],
                ],
                t_mm: ["x", "y", "z"].map(|k| tr[k].as_f64().unwrap() * 1e3),
            };
            acc = acc.mul(&m);
        }
        let p = robot.fk(&q).unwrap().position_mm;
        for i in 0..3 {
            assert!((acc.t_mm[i] - p[i]).abs() < 1e-9);
        }
        for d in [
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [0.6, 0.0, 0.8],
            [0.0, -0.6, 0.8],
        ] {
            let r = z_to(d);
            for i in 0..3 {
                assert!((r.r[i][2] - d[i]).abs() < 1e-12, "{d:?}");
            }
        }
        assert_eq!(tfs[1]["child_frame_id"], "v0/link1");
        // the recorder's writer gives the same message
        let mut buf = Vec::new();
        let o = urdf::joint_origins(&robot);
        write_frame_transforms(&mut buf, 5, &frame_ids(0), &o, &q);
        let w: Value = serde_json::from_slice(&buf).unwrap();
        assert_eq!(w["transforms"].as_array().unwrap().len(), 7);
        for (a, b) in w["transforms"].as_array().unwrap().iter().zip(tfs) {
            assert_eq!(a["parent_frame_id"], b["parent_frame_id"]);
            assert_eq!(a["child_frame_id"], b["child_frame_id"]);
            assert_eq!(a["timestamp"], b["timestamp"]);
            for k in ["x", "y", "z"] {
                let d =
                    a["translation"][k].as_f64().unwrap() - b["translation"][k].as_f64().unwrap();
                assert!(d.abs() < 1e-15);
            }
            for k in ["x", "y", "z", "w"] {
                let d = a["rotation"][k].as_f64().unwrap() - b["rotation"][k].as_f64().unwrap();
                assert!(d.abs() < 1e-15);
            }
        }
    }

    #[test]
    fn the_scene_has_links_tool_and_surface() {
        let sc = Scenario::load("fig5_5").unwrap();
        let robot = firmware_robot();
        let s = surface_of(&sc, &robot).unwrap();
        let v = scene_update_json(0, 1, &robot, Some(s));
        let e = v["entities"].as_array().unwrap();
        assert_eq!(e.len(), 7);
        assert_eq!(e[3]["cubes"].as_array().unwrap().len(), 1); // the wrist (link 4)
        assert_eq!(e[6]["id"], "surface");
        assert!(surface_of(&Scenario::load("fig4_4").unwrap(), &robot).is_none());
    }
}
