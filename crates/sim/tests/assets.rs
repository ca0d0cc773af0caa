//! Committed assets stay in step with their generators: `assets/irb6.urdf` is exactly what
//! `sim urdf` prints.

use std::path::Path;
use std::process::Command;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .parent()
        .unwrap()
}

#[test]
fn the_committed_urdf_is_the_generated_one() {
    let out = Command::new(env!("CARGO_BIN_EXE_sim"))
        .arg("urdf")
        .output()
        .unwrap();
    assert!(out.status.success());
    let generated = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        generated,
        sim::outputs::scene3d::robot_urdf().unwrap(),
        "the CLI prints the library's URDF"
    );
    let committed = std::fs::read_to_string(repo().join("assets/irb6.urdf")).unwrap();
    assert!(
        committed == generated,
        "assets/irb6.urdf is stale: regenerate it with `cargo run -p sim -- urdf > assets/irb6.urdf`"
    );
    assert!(generated.contains("<joint name=\"joint5\" type=\"revolute\">"));
}

/// Panel ids of a mosaic layout tree (leaves).
fn leaves(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::String(s) => out.push(s.clone()),
        serde_json::Value::Object(m) => {
            assert!(
                m.contains_key("first") && m.contains_key("second"),
                "a split has first and second: {v}"
            );
            let d = m["direction"].as_str().unwrap();
            assert!(d == "row" || d == "column", "{d}");
            leaves(&m["first"], out);
            leaves(&m["second"], out);
        }
        _ => panic!("not a layout node: {v}"),
    }
}

#[test]
fn the_foxglove_layout_shows_channels_and_fields_the_recording_has() {
    let text = std::fs::read_to_string(repo().join("foxglove/irb6-layout.json")).unwrap();
    let l: serde_json::Value = serde_json::from_str(&text).unwrap();
    let configs = l["configById"].as_object().unwrap();
    let mut panels = Vec::new();
    leaves(&l["layout"], &mut panels);
    assert_eq!(
        panels.len(),
        configs.len(),
        "every configured panel is laid out"
    );
    let kinds: Vec<&str> = panels
        .iter()
        .map(|p| p.split('!').next().unwrap())
        .collect();
    for k in ["3D", "Plot", "RosOut"] {
        assert!(kinds.contains(&k), "a {k} panel");
    }
    let fields = sim::outputs::record::state_fields();
    let topics = ["tf", "scene", "force", "log", "state"].map(|k| format!("/irb6/v0/{k}"));
    let mut n_paths = 0;
    for p in &panels {
        let c = &configs[p.as_str()];
        match p.split('!').next().unwrap() {
            "Plot" => {
                for path in c["paths"].as_array().unwrap() {
                    // "/irb6/v0/state.force_ref_n.z": a state field; a component of a vector,
                    // an index in range of an array, or a single value
                    let v = path["value"].as_str().unwrap();
                    let (topic, field) = v.split_once('.').unwrap();
                    let variants = ["/irb6/v0/state", "/irb6/v1/state", "/irb6/v2/state"];
                    assert!(variants.contains(&topic), "{v}");
                    // variants are told apart: every series is labelled with its variant
                    let label = path["label"].as_str().unwrap_or_default();
                    assert!(label.starts_with(&topic[6..8]), "{v}: label {label:?}");
                    let (name, component) = match field.split_once('.') {
                        Some((n, c)) => (n, Some(c)),
                        None => (field, None),
                    };
                    let (name, idx) = match name.split_once('[') {
                        Some((n, i)) => (n, Some(i.trim_end_matches(']').parse::<u64>().unwrap())),
                        None => (name, None),
                    };
                    let f = fields
                        .iter()
                        .find(|f| f.name == name)
                        .unwrap_or_else(|| panic!("{v}: no field {name}"));
                    match (f.composite, component, idx) {
                        (Some(c), Some(k), None) => {
                            assert!(c.components.contains(&k), "{v}: no component {k}");
                        }
                        (None, None, Some(i)) => assert!(i < f.len as u64, "{v}"),
                        (None, None, None) => assert_eq!(f.len, 0, "{v}: an array"),
                        _ => panic!("{v}: not a path of field {name}"),
                    }
                    n_paths += 1;
                }
            }
            "3D" => {
                assert_eq!(c["followTf"], "world");
                for (t, on) in c["topics"].as_object().unwrap() {
                    if on["visible"] == true {
                        assert!(topics.contains(t), "{t}");
                    }
                }
            }
            "RosOut" => assert_eq!(c["topicToRender"], "/irb6/v0/log"),
            other => panic!("unexpected panel {other}"),
        }
    }
    assert!(n_paths >= 6, "plots of forces, references and positions");
}
