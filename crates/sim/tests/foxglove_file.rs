//! `run.mcap` as Foxglove and Lichtblick read it: every schema is protobuf or a JSON schema
//! without type arrays, every message decodes with its schema, every `foxglove.*` message is an
//! SDK message (decodes with the SDK's own type and re-encodes to the same bytes), the robot is
//! in the file (URDF attachment, `/robot_description`, joint states, force arrows, wrench), and
//! two recordings of the same run are byte-identical.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde_json::Value;
use sim::outputs::record::{Recorder, decode::decode_message};
use sim::scenario::Scenario;

fn record(name: &str, seconds: f64, tag: &str) -> (PathBuf, Vec<u8>) {
    let mut sc = Scenario::load(name).unwrap();
    sc.duration_s = sc.duration_s.min(seconds);
    let dir = std::env::temp_dir().join(format!("sim-fox-{tag}-{name}-{}", std::process::id()));
    let path = dir.join("run.mcap");
    let mut rec = Recorder::start(&path, &sc, 1, Default::default()).unwrap();
    sim::experiments::run_observed(&sc, 1, &mut |_| {}, &mut rec).unwrap();
    rec.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    (dir, bytes)
}

/// The Foxglove/Lichtblick JSON-schema parser rule: `type` is one string, every property has
/// a type (or is an enum of consts), array items likewise.
fn rule(v: &Value, at: &str, bad: &mut Vec<String>) {
    match &v["type"] {
        Value::String(t) if t == "object" => {
            if let Some(p) = v["properties"].as_object() {
                for (k, x) in p {
                    rule(x, &format!("{at}.{k}"), bad);
                }
            }
        }
        Value::String(t) if t == "array" => rule(&v["items"], &format!("{at}[]"), bad),
        Value::String(_) => {}
        Value::Null if v["oneOf"].is_array() => {}
        other => bad.push(format!("{at}: type {other}")),
    }
}

/// Decodes `data` with the SDK's type `T` and re-encodes it: the same bytes.
fn sdk_roundtrip<T: foxglove::Decode + foxglove::Encode>(data: &[u8]) -> bool {
    let Ok(m) = T::decode(data) else { return false };
    let mut out = Vec::new();
    m.encode(&mut out).is_ok() && out == data
}

fn is_sdk_message(schema: &str, data: &[u8]) -> bool {
    use foxglove::schemas::{FrameTransforms, JointStates, Log, SceneUpdate};
    match schema {
        "foxglove.Log" => sdk_roundtrip::<Log>(data),
        "foxglove.FrameTransforms" => sdk_roundtrip::<FrameTransforms>(data),
        "foxglove.SceneUpdate" => sdk_roundtrip::<SceneUpdate>(data),
        "foxglove.JointStates" => sdk_roundtrip::<JointStates>(data),
        _ => false,
    }
}

fn check_file(bytes: &[u8]) -> HashMap<String, Vec<Value>> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    for s in summary.schemas.values() {
        match s.encoding.as_str() {
            "protobuf" => {}
            "jsonschema" => {
                let v: Value = serde_json::from_slice(&s.data).unwrap();
                let mut bad = Vec::new();
                rule(&v, &s.name, &mut bad);
                assert!(bad.is_empty(), "{bad:?}");
            }
            other => panic!("{}: schema encoding {other}", s.name),
        }
    }
    let mut cache = HashMap::new();
    let mut by_topic: HashMap<String, Vec<Value>> = HashMap::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let v = decode_message(&mut cache, &m).unwrap();
        let schema = &m.channel.schema.as_ref().unwrap().name;
        if schema.starts_with("foxglove.") {
            assert!(
                is_sdk_message(schema, &m.data),
                "{schema} on {}",
                m.channel.topic
            );
        }
        by_topic.entry(m.channel.topic.clone()).or_default().push(v);
    }
    by_topic
}

fn urdf_attachment(bytes: &[u8]) -> String {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    let idx = summary
        .attachment_indexes
        .iter()
        .find(|a| a.name == sim::outputs::record::URDF_ATTACHMENT)
        .expect("the URDF is attached");
    let a = mcap::read::attachment(bytes, idx).unwrap();
    assert_eq!(a.media_type, "application/xml");
    String::from_utf8(a.data.into_owned()).unwrap()
}

#[test]
fn a_firmware_run_carries_the_robot_and_official_messages() {
    let (dir, bytes) = record("fig5_5", 1.5, "fw");
    let t = check_file(&bytes);
    let urdf = urdf_attachment(&bytes);
    assert_eq!(urdf, sim::outputs::scene3d::robot_urdf().unwrap());
    assert!(urdf.contains("<robot name=\"irb6\">"));
    assert_eq!(t["/robot_description"].len(), 1);
    assert_eq!(t["/robot_description"][0]["data"], urdf.as_str());
    let state = &t["/irb6/v0/state"];
    let joints = &t["/irb6/v0/joints"];
    let wrench = &t["/irb6/v0/wrench"];
    assert_eq!(joints.len(), state.len(), "joint states every cycle");
    assert_eq!(wrench.len(), state.len(), "a wrench every cycle");
    for (k, (s, j)) in state.iter().zip(joints).enumerate().step_by(37) {
        for a in 0..5 {
            assert_eq!(j["joints"][a]["position"], s["q_rad"][a], "cycle {k}");
        }
        let w = &wrench[k];
        assert_eq!(w["fz_n"], s["force_n"]["fz"]);
        assert_eq!(w["fx_ref_n"], s["force_ref_n"]["x"]);
        assert_eq!(w["fy_filtered_n"], s["force_filtered_n"]["y"]);
        assert_eq!(w["frame_id"], "v0/base_link");
    }
    // force arrows with the transforms: measured and reference, from the tool point
    let force = &t["/irb6/v0/force"];
    assert_eq!(force.len(), t["/irb6/v0/tf"].len());
    let n = sim::outputs::scene3d::decimation(0.0083);
    let last = force.len() - 1;
    let ids: Vec<&str> = force[last]["entities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["force", "force_ref"]);
    let s = &state[last * n as usize];
    let arrow = &force[last]["entities"][1]["arrows"][0];
    let p = &arrow["pose"]["position"];
    for k in ["x", "y", "z"] {
        let x = p[k].as_f64().unwrap() * 1e3;
        assert!((x - s["x_mm"][k].as_f64().unwrap()).abs() < 1e-6, "{k}");
    }
    let fr = &s["force_ref_n"];
    let fr_n = ["x", "y", "z"]
        .iter()
        .map(|k| fr[k].as_f64().unwrap().powi(2))
        .sum::<f64>()
        .sqrt();
    let len = arrow["shaft_length"].as_f64().unwrap() + arrow["head_length"].as_f64().unwrap();
    assert!((len - fr_n * sim::outputs::scene3d::FORCE_ARROW_M_PER_N).abs() < 1e-12);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_chapter4_run_has_state_wrench_and_log_and_the_same_bytes_twice() {
    let (d1, a) = record("fig4_5", 0.2, "a");
    let (d2, b) = record("fig4_5", 0.2, "b");
    assert!(a == b, "two recordings of the same run differ");
    let t = check_file(&a);
    let n = Scenario::load("fig4_5").unwrap().variants.len();
    let mut topics: Vec<&str> = t.keys().map(String::as_str).collect();
    topics.sort_unstable();
    let mut expected: Vec<String> = (0..n)
        .flat_map(|i| ["log", "state", "wrench"].map(|k| format!("/irb6/v{i}/{k}")))
        .collect();
    expected.sort_unstable();
    assert_eq!(topics, expected, "no 3-D channels without an arm");
    assert!(
        mcap::Summary::read(&a)
            .unwrap()
            .unwrap()
            .attachment_indexes
            .is_empty()
    );
    for p in [d1, d2] {
        std::fs::remove_dir_all(p).ok();
    }
}

#[test]
fn the_builtin_schemas_pass_the_rule_and_decode() {
    for entry in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")).unwrap()
    {
        let p = entry.unwrap().path();
        let name = p.file_stem().unwrap().to_str().unwrap().to_owned();
        let (dir, bytes) = record(&name, 0.05, "all");
        check_file(&bytes);
        std::fs::remove_dir_all(dir).ok();
    }
}
