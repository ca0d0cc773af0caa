//! `sim run --no-record` (issue 16, item 5: the comparison run of `scripts/record_cpu.py`):
//! the same run and files as `sim run` but no `run.mcap`, byte for byte; the recorder's
//! options are refused beside it; a run the simulation stopped leaves the old folder as it
//! was (there is no recording to keep).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sim-norecord-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn sim(args: &[&str], out: &Path) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["run", "--quiet"])
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Every file of `dir`, names → bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect()
}

#[test]
fn no_record_writes_every_file_but_the_recording_byte_for_byte() {
    let d = tmp("same");
    let (a, b) = (d.join("recorded"), d.join("unrecorded"));
    let o = sim(&["fig5_2"], &a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = sim(&["fig5_2", "--no-record"], &b);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("no run.mcap (--no-record)"), "{stdout}");
    let mut recorded = files(&a);
    assert!(recorded.remove("run.mcap").is_some());
    let unrecorded = files(&b);
    assert!(unrecorded.contains_key("metrics.json") && unrecorded.len() > 2);
    assert_eq!(recorded, unrecorded);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn the_recorders_options_are_refused_beside_no_record() {
    let d = tmp("refused");
    for extra in [
        ["--record-bus", ""],
        ["--profile", "ros2"],
        ["--record-compression", "zstd"],
    ] {
        let mut args = vec!["fig5_2", "--no-record"];
        args.extend(extra.iter().filter(|s| !s.is_empty()));
        let o = sim(&args, &d.join("o"));
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("'--no-record' cannot be used with"), "{err}");
        assert!(!d.join("o").exists(), "{extra:?}");
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_stopped_unrecorded_run_leaves_the_old_folder_as_it_was() {
    let d = tmp("stopped");
    let out = d.join("o");
    assert!(sim(&["fig5_2", "--no-record"], &out).status.success());
    let before = files(&out);
    let text = include_str!("../scenarios/fig4_4.toml").replacen("zeta = 1.0", "zeta = 1e6", 1);
    let p = d.join("bad.toml");
    std::fs::write(&p, text).unwrap();
    let o = sim(&[p.to_str().unwrap(), "--no-record"], &out);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(files(&out), before);
    let left: Vec<_> = std::fs::read_dir(&d).unwrap().flatten().collect();
    assert_eq!(left.len(), 2, "a partial folder was left: {left:?}");
    std::fs::remove_dir_all(&d).ok();
}

/// A scenario with `[[faults]]` runs the fault campaign, which records every fault's run and
/// serves no live observer: `--no-record` (and the other options it would ignore) is refused
/// with the reason, and nothing is written.
#[test]
fn a_fault_campaign_refuses_the_options_it_would_ignore() {
    let d = tmp("campaign");
    let fault = "[[faults]]\ntime_s = 1.0\nkind = \"sensor_spike\"\nchannel = 2\nvolts = -6.0\n";
    let text = format!("{}\n{fault}", include_str!("../scenarios/fig5_8.toml"));
    let p = d.join("with_fault.toml");
    std::fs::write(&p, text).unwrap();
    for extra in [
        ["--no-record", ""],
        ["--profile", "ros2"],
        ["--record-bus", ""],
        ["--realtime", "2"],
    ] {
        let mut args = vec![p.to_str().unwrap()];
        args.extend(extra.iter().filter(|s| !s.is_empty()));
        let o = sim(&args, &d.join("o"));
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("{} does not apply", extra[0])),
            "{err}"
        );
        assert!(err.contains("[[faults]] runs the fault campaign"), "{err}");
        assert!(!d.join("o").exists(), "{extra:?}");
    }
    std::fs::remove_dir_all(&d).ok();
}
