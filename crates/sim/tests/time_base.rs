//! One time base and unambiguous names: the CSV traces, the plots and `run.mcap` (both
//! profiles) share the time axis — experiment time, s since the variant's first controller
//! cycle — while the record's `time_s` stays the firmware's own clock; the plant's tool point
//! and the firmware's forward kinematics never share a name.

use std::path::{Path, PathBuf};

use sim::outputs::record::{Profile, RecordConfig, state_fields, time_ns};
use sim::scenario::Scenario;

fn run(name: &str, seconds: f64, profile: Profile) -> PathBuf {
    let mut sc = Scenario::load(name).unwrap();
    sc.duration_s = sc.duration_s.min(seconds);
    let dir =
        std::env::temp_dir().join(format!("sim-tb-{name}-{profile:?}-{}", std::process::id()));
    let cfg = RecordConfig {
        profile,
        ..Default::default()
    };
    sim::outputs::run_to_dir_with(&sc, 1, &dir, &mut |_| {}, &mut (), false, cfg).unwrap();
    dir
}

/// The `t_s` column of `trace_0_*.csv`.
fn csv_times(dir: &Path) -> Vec<f64> {
    let p = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            let n = p.file_name().unwrap().to_string_lossy().into_owned();
            n.starts_with("trace_0_") && n.ends_with(".csv")
        })
        .unwrap();
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().starts_with("t_s,"));
    lines
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

/// (log time, `time_s` field) of every message on `topic`.
fn state_times(dir: &Path, topic: &str) -> Vec<(u64, f64)> {
    let bytes = std::fs::read(dir.join("run.mcap")).unwrap();
    let mut out = Vec::new();
    let mut cache = std::collections::HashMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != topic {
            continue;
        }
        let time_s = if m.channel.message_encoding == "cdr" {
            // header (stamp 8 bytes, frame id "base_link": 4 + 10 bytes), pad to 8, time_s
            let at = 4 + 8 + 4 + 10 + 2;
            f64::from_le_bytes(m.data[at..at + 8].try_into().unwrap())
        } else {
            let v = sim::outputs::record::decode::decode_message(&mut cache, &m).unwrap();
            v["time_s"].as_f64().unwrap()
        };
        out.push((m.log_time, time_s));
    }
    out
}

fn check(name: &str, profile: Profile, topic: &str) -> f64 {
    let dir = run(name, 1.0, profile);
    let csv = csv_times(&dir);
    let st = state_times(&dir, topic);
    assert_eq!(csv.len(), st.len(), "{name}: one CSV row per state message");
    assert_eq!(
        st[0].0,
        time_ns(csv[0]),
        "{name}: the first row's time is the first message's"
    );
    assert_eq!(csv[0], 0.0);
    let t0 = st[0].1;
    for (k, (&t, &(log, fw))) in csv.iter().zip(&st).enumerate() {
        assert!(
            log.abs_diff(time_ns(t)) <= 1,
            "{name} row {k}: log {log} ns vs CSV {t} s"
        );
        assert!(
            (fw - t0 - t).abs() < 1e-9,
            "{name} row {k}: firmware clock {fw} s"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
    t0
}

#[test]
fn csv_and_mcap_share_the_time_axis_in_both_profiles() {
    // fig5_8: the firmware clock starts the experiment after start-up and the set-up move
    let t0 = check("fig5_8", Profile::Foxglove, "/irb6/v0/state");
    assert!(
        t0 > 3.0,
        "fig5_8's firmware clock at the first cycle: {t0} s"
    );
    let t0 = check("fig5_8", Profile::Ros2, "/irb6/state");
    assert!(t0 > 3.0);
    // a chapter-4 scenario (its clock starts at the experiment)
    check("fig4_4", Profile::Foxglove, "/irb6/v0/state");
    check("fig4_4", Profile::Ros2, "/irb6/state");
}

#[test]
fn the_plant_tool_point_and_the_firmware_fk_have_different_names() {
    let cols: Vec<&str> = sim::experiments::trace::CSV3_HEADER.split(',').collect();
    for c in ["plant_x_mm", "plant_y_mm", "plant_z_mm"] {
        assert!(cols.contains(&c), "{c}");
    }
    let fields = state_fields();
    for c in &cols {
        assert!(
            !["x_mm", "y_mm", "z_mm"].contains(c),
            "ambiguous column {c}"
        );
        if c.starts_with("plant_") {
            assert!(
                fields.iter().all(|f| f.name != *c),
                "{c} is a state field too"
            );
        }
    }
    let x = fields.iter().find(|f| f.name == "x_mm").unwrap();
    assert!(x.description.contains("firmware FK"), "{}", x.description);
    // they are different quantities: on fig5_5 the plant's z and the firmware's FK z differ
    let dir = run("fig5_5", 1.0, Profile::Foxglove);
    let text = std::fs::read_to_string(dir.join("axes_0_run.csv")).unwrap();
    let k = cols.iter().position(|c| *c == "plant_z_mm").unwrap();
    let plant_z: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect();
    let bytes = std::fs::read(dir.join("run.mcap")).unwrap();
    let mut cache = std::collections::HashMap::new();
    let mut worst: f64 = 0.0;
    let mut i = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/irb6/v0/state" {
            let v = sim::outputs::record::decode::decode_message(&mut cache, &m).unwrap();
            worst = worst.max((v["x_mm"]["z"].as_f64().unwrap() - plant_z[i]).abs());
            i += 1;
        }
    }
    assert_eq!(i, plant_z.len());
    assert!(
        worst > 0.1,
        "plant and FK z agree to {worst} mm: the names would not matter"
    );
    std::fs::remove_dir_all(&dir).ok();
    // the layout says which one it plots
    let layout = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../foxglove/irb6-layout.json"),
    )
    .unwrap();
    assert!(layout.contains("X_z firmware FK"));
}

#[test]
fn the_plots_label_the_force_sign() {
    use sim::outputs::plot::{FORCE_1DOF_LABEL, POSITION_1DOF_LABEL, Z_PRESSING_NEGATIVE};
    assert!(FORCE_1DOF_LABEL.contains("pressing > 0"));
    assert!(Z_PRESSING_NEGATIVE.contains("pressing < 0"));
    assert!(POSITION_1DOF_LABEL.contains("down"));
}
