//! The `ros2` recording profile (`sim run … --profile ros2`): `run.mcap` with `ros2msg`
//! schemas and `cdr` messages, readable by `ros2 bag`, RViz 2, PlotJuggler, `rosbags` and
//! `mcap-ros2-support` (topics and types: [`writer`]; the documentation:
//! `docs/ros2-profile.md`).
//!
//! | file | what |
//! |---|---|
//! | `cdr.rs` | the CDR encoder (little-endian, encapsulation header, alignment) |
//! | `msgs.rs` | the `.msg` definitions (the `ros2msg` schemas) and each message's encoder |
//! | `qos.rs` | the `offered_qos_profiles` channel metadata (rosbag2's QoS YAML) |
//! | `writer.rs` | the profile's writer: topics, frames, the URDF, `/rosout` |

pub mod cdr;
pub mod msgs;
pub mod qos;
pub mod writer;
