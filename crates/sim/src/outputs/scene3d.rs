//! Foxglove 3-D channels of `run.mcap`, built from the official schemas of the `foxglove`
//! SDK (`foxglove::schemas`, protobuf): `foxglove.FrameTransforms` (the link frames from the
//! measured joint angles), `foxglove.JointStates` (the joint angles of every cycle),
//! `foxglove.SceneUpdate` (the arm's links, the tool and the table; and the JR3 force
//! arrows), so Foxglove's 3-D panel shows the robot moving and pushing.
//!
//! # Channels (firmware scenarios; the chapter-4 model has no joints)
//! - `/irb6/v<i>/tf` (`foxglove.FrameTransforms`): `world → v<i>/base_link` (identity) and
//!   the chain [`twin::urdf::link_transforms`] of the record's `q_rad` (`v<i>/base_link →
//!   v<i>/link1 → … → v<i>/link5 → v<i>/tool`), m, at a decimated rate: every
//!   [`decimation`]-th cycle of the variant (≈ [`TF_RATE_HZ`]: every 7th 4.9 ms cycle = 29.2
//!   Hz, every 4th 8.3 ms cycle = 30 Hz), starting with its first cycle, at that cycle's
//!   time. The frame prefix `v<i>/` keeps variants apart (they overlay in time).
//! - `/irb6/v<i>/joints` (`foxglove.JointStates`): `joint1 … joint5` (the URDF's joint
//!   names) at every cycle, rad.
//! - `/irb6/v<i>/force` (`foxglove.SceneUpdate`, with the transforms): two arrows at the tool
//!   point in `v<i>/base_link`, the measured JR3 force (`force_n`, red) and the reference
//!   (`force_ref_n`, green), [`FORCE_ARROW_M_PER_N`] long per newton, pointing the way the
//!   tool pushes on the environment (in the 1-DOF mode the record's axis is positive
//!   pressing down: drawn as −z).
//! - `/irb6/v<i>/scene` (`foxglove.SceneUpdate`): one cylinder per link (from its frame to
//!   the next joint, [`twin::urdf::link_segments_mm`]; a cube for the zero-length wrist
//!   link), a cube at the tool, all `frame_locked` to their link frames; and the table, a
//!   thin cube in `world` at the scenario's plane pose (point, normal), top face on the plane.
//!   Written at the variant's first cycle and then once per simulated second
//!   ([`scene_every`]), so a viewer that seeks still finds it.
//!
//! Written by the recorder on the loop's thread (`outputs/record/three_d.rs`), each message
//! built once per variant and then set in place ([`set_frame_transforms`], [`set_force_arrows`],
//! [`set_scene_time`]), so a cycle allocates nothing.

use foxglove::schemas::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, Duration, FrameTransform,
    FrameTransforms, JointState, JointStates, Pose, Quaternion, SceneEntity, SceneUpdate,
    Timestamp, Vector3,
};
use kinematics::Irb6;
use twin::urdf::{self, Iso, LINK_RADIUS_MM, LINKS};

use crate::scenario::Scenario;

/// Target rate of the transforms, Hz.
pub const TF_RATE_HZ: f64 = 30.0;

/// Length of a force arrow per newton, m (10 N = 0.1 m).
pub const FORCE_ARROW_M_PER_N: f64 = 0.01;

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
/// tool frame of [`frame_transforms`] lands on the recorded tool position.
#[must_use]
pub fn firmware_robot() -> Irb6 {
    firmware::FirmwareConfig::thesis_5_1().robot
}

/// The URDF of the arm the records describe: [`firmware_robot`]'s chain with the shipped
/// robot file's link masses, shapes and materials (`twin::robot::RobotFile::irb6`).
///
/// # Errors
/// The robot file's error (never for the shipped file: a test parses it).
pub fn robot_urdf() -> Result<String, twin::TwinError> {
    let file = twin::robot::RobotFile::irb6()?;
    Ok(urdf::urdf(&firmware_robot(), &file.links))
}

/// The table of a firmware scenario as (point, unit normal), mm, as its experiment places it
/// for the start pose of `robot` ([`crate::experiments::table_pose`]). `None` for the
/// chapter-4 model (no arm).
#[must_use]
pub fn surface_of(sc: &Scenario, robot: &Irb6) -> Option<([f64; 3], [f64; 3])> {
    crate::experiments::table_pose(sc, robot)
}

/// The SDK timestamp of `t_ns` (a run's time: far below `u32::MAX` s).
#[must_use]
pub fn timestamp(t_ns: u64) -> Timestamp {
    let sec = u32::try_from(t_ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (t_ns % 1_000_000_000) as u32)
}

const fn v3(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

const fn quat(q: [f64; 4]) -> Quaternion {
    Quaternion {
        x: q[0],
        y: q[1],
        z: q[2],
        w: q[3],
    }
}

/// Frame id of link `name` in variant `variant`.
#[must_use]
pub fn frame_id(variant: usize, name: &str) -> String {
    format!("v{variant}/{name}")
}

/// The 7 frame ids of variant `variant` (`v<i>/base_link` … `v<i>/tool`).
#[must_use]
pub fn frame_ids(variant: usize) -> [String; 7] {
    LINKS.map(|n| frame_id(variant, n))
}

/// A non-finite angle (a fault) must not reach the viewer: the joints are then held at 0.
fn finite_q(q_rad: &[f64; 5]) -> [f64; 5] {
    if q_rad.iter().all(|x| x.is_finite()) {
        *q_rad
    } else {
        [0.0; 5]
    }
}

/// The 7 transforms `world → base_link → link1 … link5 → tool` of `q_rad` (`origins`: the
/// chain's fixed joint origins, [`twin::urdf::joint_origins`]), mm.
#[must_use]
pub fn chain(origins: &[Iso; 6], q_rad: &[f64; 5]) -> [Iso; 7] {
    let q = finite_q(q_rad);
    let mut out = [Iso::IDENTITY; 7];
    for k in 1..7 {
        out[k] = if k <= 5 {
            origins[k - 1].mul(&Iso::rz(q[k - 1]))
        } else {
            origins[5]
        };
    }
    out
}

/// The `foxglove.FrameTransforms` message of one cycle (translations in m); `frames` are the
/// 7 frame ids of the variant ([`frame_ids`]).
#[must_use]
pub fn frame_transforms(
    t_ns: u64,
    frames: &[String; 7],
    origins: &[Iso; 6],
    q_rad: &[f64; 5],
) -> FrameTransforms {
    let transforms = (0..7)
        .map(|k| FrameTransform {
            parent_frame_id: if k == 0 {
                "world".to_owned()
            } else {
                frames[k - 1].clone()
            },
            child_frame_id: frames[k].clone(),
            ..Default::default()
        })
        .collect();
    let mut m = FrameTransforms { transforms };
    set_frame_transforms(&mut m, t_ns, origins, q_rad);
    m
}

/// Sets a [`frame_transforms`] message to another cycle's time and joint angles, in place
/// (the frame ids kept; nothing allocated): the message [`frame_transforms`] builds for them.
pub fn set_frame_transforms(
    m: &mut FrameTransforms,
    t_ns: u64,
    origins: &[Iso; 6],
    q_rad: &[f64; 5],
) {
    for (f, t) in m.transforms.iter_mut().zip(chain(origins, q_rad).iter()) {
        f.timestamp = Some(timestamp(t_ns));
        f.translation = Some(v3(t.t_mm.map(|x| x / 1e3)));
        f.rotation = Some(quat(t.quaternion_xyzw()));
    }
}

/// The `foxglove.JointStates` message of one cycle: `joint1 … joint5`, rad (the URDF's
/// names; non-finite angles are recorded as they are).
#[must_use]
pub fn joint_states(t_ns: u64, q_rad: &[f64; 5]) -> JointStates {
    JointStates {
        timestamp: Some(timestamp(t_ns)),
        joints: q_rad
            .iter()
            .enumerate()
            .map(|(k, &q)| JointState {
                name: format!("joint{}", k + 1),
                position: Some(q),
                ..Default::default()
            })
            .collect(),
    }
}

/// Rotation taking +z to the unit vector `d`.
fn z_to(d: [f64; 3]) -> Iso {
    let pitch = d[2].clamp(-1.0, 1.0).acos();
    let yaw = if pitch.abs() < 1e-12 || (pitch - std::f64::consts::PI).abs() < 1e-12 {
        0.0
    } else {
        d[1].atan2(d[0])
    };
    Iso::rz(yaw).mul(&ry(pitch))
}

fn ry(a: f64) -> Iso {
    let (sp, cp) = a.sin_cos();
    Iso {
        r: [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]],
        t_mm: [0.0; 3],
    }
}

fn pose(p_m: [f64; 3], r: &Iso) -> Option<Pose> {
    Some(Pose {
        position: Some(v3(p_m)),
        orientation: Some(quat(r.quaternion_xyzw())),
    })
}

const fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn entity(t_ns: u64, frame_id: String, id: &str, frame_locked: bool) -> SceneEntity {
    SceneEntity {
        timestamp: Some(timestamp(t_ns)),
        frame_id,
        id: id.to_owned(),
        lifetime: Some(Duration::new(0, 0)),
        frame_locked,
        ..Default::default()
    }
}

/// The `foxglove.SceneUpdate` message: the links, the tool and the table (module docs).
#[must_use]
pub fn scene_update(
    t_ns: u64,
    variant: usize,
    robot: &Irb6,
    surface: Option<([f64; 3], [f64; 3])>,
) -> SceneUpdate {
    let mut entities = Vec::new();
    let orange = color(1.0, 0.55, 0.1, 1.0);
    let d_m = 2.0 * LINK_RADIUS_MM / 1e3;
    for (k, seg) in urdf::link_segments_mm(robot).iter().enumerate() {
        let name = LINKS[k + 1];
        let mut e = entity(t_ns, frame_id(variant, name), name, true);
        let len = (seg[0] * seg[0] + seg[1] * seg[1] + seg[2] * seg[2]).sqrt();
        if len > 1e-9 {
            e.cylinders.push(CylinderPrimitive {
                pose: pose(seg.map(|x| x / 2e3), &z_to(seg.map(|x| x / len))),
                size: Some(v3([d_m, d_m, len / 1e3])),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: orange,
            });
        } else {
            e.cubes.push(CubePrimitive {
                pose: pose([0.0; 3], &Iso::IDENTITY),
                size: Some(v3([d_m, d_m, d_m])),
                color: orange,
            });
        }
        entities.push(e);
    }
    let mut tool = entity(t_ns, frame_id(variant, LINKS[6]), "tool", true);
    tool.cubes.push(CubePrimitive {
        pose: pose([0.0; 3], &Iso::IDENTITY),
        size: Some(v3([0.04, 0.04, 0.04])),
        color: color(0.2, 0.6, 1.0, 1.0),
    });
    entities.push(tool);
    if let Some((p, n)) = surface {
        let thick_m = 0.02;
        // top face on the plane
        let c = [0, 1, 2].map(|i| p[i] / 1e3 - n[i] * thick_m / 2.0);
        let mut e = entity(t_ns, "world".to_owned(), "surface", false);
        e.cubes.push(CubePrimitive {
            pose: pose(c, &z_to(n)),
            size: Some(v3([0.8, 0.8, thick_m])),
            color: color(0.6, 0.45, 0.3, 0.8),
        });
        entities.push(e);
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// A force of the record in base axes, the way the tool pushes on the environment: as
/// recorded, except in the 1-DOF mode (its axis is positive pressing down: −z).
#[must_use]
pub fn force_in_base_n(mode: u32, f_n: [f64; 3]) -> [f64; 3] {
    if mode == firmware::Mode::ForceZ1Dof.code() {
        [0.0, 0.0, -f_n[2]]
    } else {
        f_n
    }
}

/// An arrow from `from_m` along `f_n` ([`FORCE_ARROW_M_PER_N`]); `None` for a zero or
/// non-finite force.
fn arrow(from_m: [f64; 3], f_n: [f64; 3], rgba: [f64; 4]) -> Option<ArrowPrimitive> {
    let len_n = (f_n[0] * f_n[0] + f_n[1] * f_n[1] + f_n[2] * f_n[2]).sqrt();
    if !(len_n.is_finite() && len_n > 1e-9) {
        return None;
    }
    let len_m = len_n * FORCE_ARROW_M_PER_N;
    let head_m = (0.25 * len_m).min(0.03);
    // the arrow points along its +x: +x → +z (ry(−π/2)), then +z → the force
    let r = z_to(f_n.map(|x| x / len_n)).mul(&ry(-std::f64::consts::FRAC_PI_2));
    Some(ArrowPrimitive {
        pose: pose(from_m, &r),
        shaft_length: len_m - head_m,
        shaft_diameter: 0.008,
        head_length: head_m,
        head_diameter: 0.02,
        color: color(rgba[0], rgba[1], rgba[2], rgba[3]),
    })
}

/// The `foxglove.SceneUpdate` of the force arrows at the tool point `tool_mm` (base axes):
/// the measured force (red, id `force`) and the reference (green, id `force_ref`), both as
/// pushed on the environment ([`force_in_base_n`]).
#[must_use]
pub fn force_arrows(
    t_ns: u64,
    variant: usize,
    tool_mm: [f64; 3],
    mode: u32,
    measured_n: [f64; 3],
    reference_n: [f64; 3],
) -> SceneUpdate {
    let base = frame_id(variant, LINKS[0]);
    let mut entities = vec![
        entity(t_ns, base.clone(), "force", false),
        entity(t_ns, base, "force_ref", false),
    ];
    for e in &mut entities {
        e.arrows.reserve(1);
    }
    let mut m = SceneUpdate {
        deletions: Vec::new(),
        entities,
    };
    set_force_arrows(&mut m, t_ns, tool_mm, mode, [measured_n, reference_n]);
    m
}

/// Sets a [`force_arrows`] message to another cycle's time, tool point and forces
/// (`[measured, reference]`), in place (nothing allocated): the message [`force_arrows`]
/// builds for them.
pub fn set_force_arrows(
    m: &mut SceneUpdate,
    t_ns: u64,
    tool_mm: [f64; 3],
    mode: u32,
    forces_n: [[f64; 3]; 2],
) {
    const RGBA: [[f64; 4]; 2] = [[0.9, 0.1, 0.1, 1.0], [0.1, 0.8, 0.2, 0.7]];
    let from = tool_mm.map(|x| x / 1e3);
    for ((e, f), rgba) in m.entities.iter_mut().zip(forces_n).zip(RGBA) {
        e.timestamp = Some(timestamp(t_ns));
        e.arrows.clear();
        e.arrows.extend(arrow(from, force_in_base_n(mode, f), rgba));
    }
}

/// Sets the time of a [`scene_update`] message (its only part that changes), in place.
pub fn set_scene_time(m: &mut SceneUpdate, t_ns: u64) {
    for e in &mut m.entities {
        e.timestamp = Some(timestamp(t_ns));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iso_of(t: &FrameTransform) -> Iso {
        let tr = t.translation.unwrap();
        let q = t.rotation.unwrap();
        let (x, y, z, w) = (q.x, q.y, q.z, q.w);
        Iso {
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
            t_mm: [tr.x * 1e3, tr.y * 1e3, tr.z * 1e3],
        }
    }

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
        let o = urdf::joint_origins(&robot);
        let v = frame_transforms(5, &frame_ids(0), &o, &q);
        assert_eq!(v.transforms.len(), 7);
        let mut acc = Iso::IDENTITY;
        for t in &v.transforms {
            acc = acc.mul(&iso_of(t));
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
        assert_eq!(v.transforms[1].child_frame_id, "v0/link1");
        assert_eq!(v.transforms[0].parent_frame_id, "world");
        let j = joint_states(5, &q);
        assert_eq!(j.joints[4].name, "joint5");
        assert_eq!(j.joints[4].position, Some(0.5));
    }

    #[test]
    fn the_scene_has_links_tool_and_surface_and_arrows_point_along_the_force() {
        let sc = Scenario::load("fig5_5").unwrap();
        let robot = firmware_robot();
        let s = surface_of(&sc, &robot).unwrap();
        let v = scene_update(0, 1, &robot, Some(s));
        assert_eq!(v.entities.len(), 7);
        assert_eq!(v.entities[3].cubes.len(), 1); // the wrist (link 4)
        assert_eq!(v.entities[6].id, "surface");
        assert!(surface_of(&Scenario::load("fig4_4").unwrap(), &robot).is_none());
        let a = force_arrows(0, 0, [100.0, 0.0, 500.0], 0, [0.0, -3.0, -4.0], [0.0; 3]);
        let m = &a.entities[0].arrows[0];
        let p = m.pose.unwrap();
        let q = p.orientation.unwrap();
        let r = iso_of(&FrameTransform {
            translation: Some(v3([0.0; 3])),
            rotation: Some(q),
            ..Default::default()
        });
        // the arrow's +x is the force direction; its length 5 N · 0.01 m/N
        for (i, d) in [0.0, -0.6, -0.8].iter().enumerate() {
            assert!((r.r[i][0] - d).abs() < 1e-12);
        }
        assert!((m.shaft_length + m.head_length - 0.05).abs() < 1e-12);
        assert_eq!(p.position.unwrap().x, 0.1);
        assert!(
            a.entities[1].arrows.is_empty(),
            "a zero reference draws nothing"
        );
        let one_dof = force_in_base_n(firmware::Mode::ForceZ1Dof.code(), [0.0, 0.0, 10.0]);
        assert_eq!(one_dof, [0.0, 0.0, -10.0]);
    }

    /// The in-place setters give the message a fresh build gives, whatever the message held
    /// before (another time, other angles, an arrow drawn or not).
    #[test]
    fn messages_set_in_place_are_those_built_afresh() {
        let robot = firmware_robot();
        let o = urdf::joint_origins(&robot);
        let mut tf = frame_transforms(1, &frame_ids(2), &o, &[0.1; 5]);
        let mut arrows = force_arrows(1, 2, [1.0; 3], 0, [0.0, 0.0, 5.0], [0.0; 3]);
        let mut scene = scene_update(1, 2, &robot, None);
        let mode_1dof = firmware::Mode::ForceZ1Dof.code();
        let cases = [
            (
                7,
                [0.3, 0.1, -0.2, 0.4, 0.5],
                0,
                [0.0, -3.0, -4.0],
                [0.0; 3],
            ),
            (9, [f64::NAN; 5], mode_1dof, [0.0; 3], [1.0, 2.0, 3.0]),
            (11, [0.0; 5], 0, [f64::INFINITY; 3], [0.0, 0.0, -10.0]),
        ];
        for (t, q, mode, f, r) in cases {
            set_frame_transforms(&mut tf, t, &o, &q);
            assert_eq!(tf, frame_transforms(t, &frame_ids(2), &o, &q));
            set_force_arrows(&mut arrows, t, [4.0, 5.0, 6.0], mode, [f, r]);
            assert_eq!(arrows, force_arrows(t, 2, [4.0, 5.0, 6.0], mode, f, r));
            set_scene_time(&mut scene, t);
            assert_eq!(scene, scene_update(t, 2, &robot, None));
        }
    }
}
