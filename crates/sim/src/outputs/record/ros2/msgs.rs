//! The ROS 2 messages of the `ros2` profile: their `.msg` definitions (MCAP schema encoding
//! `ros2msg`: the top type's text, then one `MSG: pkg/Type` section per type it uses, as
//! rosbag2 writes them) and their CDR encoders ([`super::cdr`]).
//!
//! The standard types are the ROS 2 definitions (comments trimmed); `irb6_msgs/msg/State` is
//! built from the `irb6.State` field list ([`crate::outputs::record::state_fields`]: every
//! `firmware::StateRecord` field, then the recorder's), after a `std_msgs/Header`.

use std::fmt::Write as _;

use firmware::{FieldInfo, FieldValue, FieldVisitor, StateRecord};
use foxglove::schemas::FrameTransforms;

use super::super::proto::ProtoType;
use super::super::schema::{Extra, extra_fields, state_fields};
use super::cdr::Cdr;

/// Schema name of the controller state (`/irb6/state`).
pub const STATE_TYPE: &str = "irb6_msgs/msg/State";

/// The line between two sections of a `ros2msg` schema.
pub const SECTION_RULE: &str =
    "================================================================================";

/// The `.msg` text of a standard type (`pkg/Type`), `None` for another.
fn standard(name: &str) -> Option<&'static str> {
    Some(match name {
        "builtin_interfaces/Time" => "int32 sec\nuint32 nanosec\n",
        "std_msgs/Header" => "builtin_interfaces/Time stamp\nstring frame_id\n",
        "std_msgs/String" => "string data\n",
        "geometry_msgs/Vector3" => "float64 x\nfloat64 y\nfloat64 z\n",
        "geometry_msgs/Quaternion" => "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
        "geometry_msgs/Transform" => {
            "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"
        }
        "geometry_msgs/TransformStamped" => {
            "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n"
        }
        "geometry_msgs/Wrench" => "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
        "geometry_msgs/WrenchStamped" => "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
        "tf2_msgs/TFMessage" => "geometry_msgs/TransformStamped[] transforms\n",
        "sensor_msgs/JointState" => {
            "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
        }
        "rcl_interfaces/Log" => concat!(
            "byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\n",
            "builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\n",
            "string file\nstring function\nuint32 line\n"
        ),
        _ => return None,
    })
}

/// The `.msg` text of `irb6_msgs/State`: a header, then the `irb6.State` fields with their
/// descriptions (fixed arrays `float64[N]` where the record has an array).
#[must_use]
pub fn state_msg() -> String {
    let mut s = String::from(
        "# One controller cycle of the IRb 6 twin (firmware StateRecord, then the recorder's fields).\n\
         # header.stamp = experiment time (the CSV t_s: time_s minus its value at the first cycle); frame_id = the base frame of the axis arrays.\n\
         std_msgs/Header header\n",
    );
    for f in state_fields() {
        let ty = match f.ty {
            ProtoType::Double => "float64",
            ProtoType::Uint64 => "uint64",
            ProtoType::Uint32 => "uint32",
            ProtoType::Bool => "bool",
            ProtoType::String => "string",
        };
        let arr = if f.len > 0 {
            format!("[{}]", f.len)
        } else {
            String::new()
        };
        let _ = writeln!(s, "{ty}{arr} {}  # {}", f.name, f.description);
    }
    s
}

/// The types a `.msg` text uses (`pkg/Type` of each field, arrays stripped).
fn uses(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.split('#').next())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|t| t.contains('/'))
        .map(|t| t.split('[').next().unwrap_or(t).to_owned())
        .collect()
}

/// The `ros2msg` schema data of `name` (`pkg/msg/Type`): its text, then every type it uses,
/// depth first, each once, after a [`SECTION_RULE`] and `MSG: pkg/Type`.
#[must_use]
pub fn schema(name: &str) -> String {
    let short = name.replace("/msg/", "/");
    let top = if name == STATE_TYPE {
        state_msg()
    } else {
        standard(&short).unwrap_or_default().to_owned()
    };
    let mut out = top.clone();
    let mut seen: Vec<String> = Vec::new();
    let mut stack: Vec<String> = uses(&top).into_iter().rev().collect();
    while let Some(t) = stack.pop() {
        if seen.contains(&t) {
            continue;
        }
        let text = standard(&t).unwrap_or_default();
        let _ = write!(out, "{SECTION_RULE}\nMSG: {t}\n{text}");
        seen.push(t);
        stack.extend(uses(text).into_iter().rev());
    }
    out
}

/// A `tf2_msgs/msg/TFMessage` of the SDK's transforms (the same transforms as the `foxglove`
/// profile's `/tf`), stamped `t_ns`.
pub fn tf_message(buf: &mut Vec<u8>, t_ns: u64, tf: &FrameTransforms) {
    let mut c = Cdr::new(buf);
    c.seq_len(tf.transforms.len());
    for x in &tf.transforms {
        c.header(t_ns, &x.parent_frame_id);
        c.string(&x.child_frame_id);
        let t = x.translation.as_ref().map_or([0.0; 3], |v| [v.x, v.y, v.z]);
        c.vector3(t);
        let q = x
            .rotation
            .as_ref()
            .map_or([0.0, 0.0, 0.0, 1.0], |q| [q.x, q.y, q.z, q.w]);
        q.iter().for_each(|&v| c.f64(v));
    }
}

/// A `sensor_msgs/msg/JointState` with positions only.
pub fn joint_state(buf: &mut Vec<u8>, t_ns: u64, names: &[&str], q_rad: &[f64]) {
    let mut c = Cdr::new(buf);
    c.header(t_ns, "");
    c.seq_len(names.len());
    names.iter().for_each(|n| c.string(n));
    c.f64_seq(q_rad);
    c.f64_seq(&[]);
    c.f64_seq(&[]);
}

/// A `geometry_msgs/msg/WrenchStamped` (force N, torque N m).
pub fn wrench_stamped(
    buf: &mut Vec<u8>,
    t_ns: u64,
    frame_id: &str,
    force_n: [f64; 3],
    torque_n_m: [f64; 3],
) {
    let mut c = Cdr::new(buf);
    c.header(t_ns, frame_id);
    c.vector3(force_n);
    c.vector3(torque_n_m);
}

/// An `rcl_interfaces/msg/Log` (`level`: 10 DEBUG … 50 FATAL).
pub fn log(buf: &mut Vec<u8>, t_ns: u64, level: u8, name: &str, msg: &str) {
    let mut c = Cdr::new(buf);
    c.time(t_ns);
    c.u8(level);
    c.string(name);
    c.string(msg);
    c.string("");
    c.string("");
    c.u32(0);
}

/// A `std_msgs/msg/String`.
pub fn string(buf: &mut Vec<u8>, data: &str) {
    Cdr::new(buf).string(data);
}

/// Writes each record field as it is visited (the field table is the one source).
struct CdrFields<'a, 'b>(&'a mut Cdr<'b>);

impl FieldVisitor for CdrFields<'_, '_> {
    fn field(&mut self, _info: &FieldInfo, value: FieldValue<'_>) {
        match value {
            FieldValue::F64(v) => v.iter().for_each(|&x| self.0.f64(x)),
            FieldValue::U64(v) => v.iter().for_each(|&x| self.0.u64(x)),
            FieldValue::U32(v) => v.iter().for_each(|&x| self.0.u32(x)),
        }
    }
}

/// An `irb6_msgs/msg/State` of one cycle ([`state_msg`]).
pub fn state(
    buf: &mut Vec<u8>,
    t_ns: u64,
    frame_id: &str,
    rec: &StateRecord,
    (variant, run_seq, contact_n): (usize, u64, f64),
) {
    let mut c = Cdr::new(buf);
    c.header(t_ns, frame_id);
    rec.visit(&mut CdrFields(&mut c));
    for (_, value, _) in extra_fields(rec, variant, run_seq, contact_n) {
        match value {
            Extra::U(x) => c.u64(x),
            Extra::F(x) => c.f64(x),
        }
    }
}
