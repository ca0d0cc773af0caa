//! Record and replay at the bus (issue 17): `sim run --record-bus` records every firmware port
//! access; `sim::replay` re-runs the firmware against the recorded reads, without the plant,
//! and checks its writes and state records bit for bit.
//!
//! - a changed read (a flipped A/D bit) and a changed write are reported at their cycle,
//!   with the port, the expected and actual values and the state fields that differ;
//! - the determinism matrix over every built-in firmware scenario: two recordings are
//!   byte-identical, the replay of one reproduces it, and its state-stream hash is the one
//!   `REPRODUCTION.md` lists.

use std::path::{Path, PathBuf};

use hal_isreg::adc::DEFAULT_ADC_BASE;
use hal_isreg::trace::{Dir, SegmentKind};
use sim::replay::{Recording, read_recording, replay};
use sim::scenario::edit::ScenarioSource;
use sim::scenario::{BUILTIN, Scenario};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sim-replay-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

fn record(sc: &Scenario, dir: &Path) -> sim::experiments::RunResult {
    sim::outputs::run_to_dir_bus(sc, sc.seed, dir, &mut |_| {}, &mut (), true)
        .unwrap()
        .result
}

/// fig5_2 cut to `duration_s` (free approach; contact is at ≈ 9.4 s).
fn short_fig5_2(duration_s: f64) -> Scenario {
    ScenarioSource::load("fig5_2")
        .unwrap()
        .with_changes(&[("duration_s".into(), toml::Value::Float(duration_s))])
        .unwrap()
        .0
}

/// Index of the read of the Fz result low byte (after selecting channel 2) in a segment.
fn fz_low_read(rec: &Recording, cycle: usize) -> usize {
    let seg = &rec.variants[0].segments[1 + cycle];
    assert_eq!(seg.header.kind, SegmentKind::Cycle);
    let acc = &seg.accesses;
    let sel = acc
        .iter()
        .position(|a| a.dir == Dir::Write && a.port == DEFAULT_ADC_BASE && a.value == 2)
        .expect("the firmware selects the Fz channel");
    sel + acc[sel..]
        .iter()
        .position(|a| a.dir == Dir::Read && a.port == DEFAULT_ADC_BASE + 1)
        .expect("and reads its result")
}

#[test]
fn a_flipped_ad_bit_and_a_changed_write_are_reported_at_their_cycle() {
    let sc = short_fig5_2(0.5);
    let dir = tmp("flip");
    let res = record(&sc, &dir);
    let rec = read_recording(&dir.join("run.mcap")).unwrap();
    assert_eq!(rec.scenario, "fig5_2");
    let v = replay(&rec, &sc).unwrap();
    assert!(v.identical(), "{:?}", v.divergence);
    assert_eq!(v.records, (res.variants[0].rows.len() * 2) as u64);
    let hex: String = res.variants[0]
        .state_digest
        .hex()
        .iter()
        .map(|&b| char::from(b))
        .collect();
    assert_eq!(
        v.digests[0].0, hex,
        "the replay's state stream is the run's"
    );

    // one A/D bit flipped in cycle 40: the replay says where it took effect
    let n = 40;
    let mut bad = rec.clone();
    let k = fz_low_read(&bad, n);
    bad.variants[0].segments[1 + n].accesses[k].value ^= 0x10;
    let d = replay(&bad, &sc).unwrap().divergence.expect("a divergence");
    assert_eq!(
        (d.variant, d.kind, d.cycle),
        (0, SegmentKind::Cycle, n as u32)
    );
    assert!((d.time_s - n as f64 * sc.controller_dt_s).abs() < 1e-12);
    assert!(
        d.fields.iter().any(|f| f.starts_with("force_raw_n:")),
        "{d}"
    );
    // the writes all matched: the read the recorded state contradicts is named
    assert!(d.access.is_none(), "{d}");
    let r = d.read.as_ref().expect("the contradicted read");
    let flipped = bad.variants[0].segments[1 + n].accesses[k];
    assert_eq!((r.index, r.port), (k, flipped.port), "{d}");
    assert_eq!(r.actual, format!("recorded read {:#04x}", flipped.value));
    assert!(
        r.expected
            .starts_with(&format!("read {:#04x}", flipped.value ^ 0x10)),
        "{}",
        r.expected
    );
    let text = d.to_string();
    assert!(
        text.contains("cycle 40")
            && text.contains(&format!("port {:#06x}", flipped.port))
            && text.contains("force_raw_n"),
        "{text}"
    );
    println!("flipped A/D bit: {text}");

    // a changed recorded write: cycle, index, port, expected and actual
    let mut bad = rec.clone();
    let seg = &mut bad.variants[1].segments[1 + 7];
    let w = seg
        .accesses
        .iter()
        .position(|a| a.dir == Dir::Write)
        .unwrap();
    let port = seg.accesses[w].port;
    let was = seg.accesses[w].value;
    seg.accesses[w].value ^= 0x01;
    let d = replay(&bad, &sc).unwrap().divergence.expect("a divergence");
    assert_eq!((d.variant, d.cycle), (1, 7));
    let a = d.access.expect("an access diff");
    assert_eq!((a.index, a.port), (w, port));
    assert_eq!(a.actual, format!("write port {port:#06x} = {was:#04x}"));
    assert_eq!(
        a.expected,
        format!("write port {port:#06x} = {:#04x}", was ^ 1)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_recording_without_bus_trace_and_a_chapter4_scenario_are_refused() {
    let sc = short_fig5_2(0.1);
    let dir = tmp("nobus");
    sim::outputs::run_to_dir(&sc, 1, &dir, &mut |_| {}, &mut ()).unwrap();
    let rec = read_recording(&dir.join("run.mcap")).unwrap();
    let e = replay(&rec, &sc).unwrap_err().to_string();
    assert!(e.contains("--record-bus"), "{e}");
    let ch4 = Scenario::load("fig4_4").unwrap();
    let e = replay(&rec, &ch4).unwrap_err().to_string();
    assert!(e.contains("chapter-4"), "{e}");
    let e = read_recording(&dir.join("nope.mcap"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.mcap"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The state digests `REPRODUCTION.md` lists: (scenario, variant) → hex.
fn listed_digests() -> Vec<(String, usize, String)> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../REPRODUCTION.md");
    let text = std::fs::read_to_string(path).unwrap();
    let section = text
        .split("## State-stream hashes")
        .nth(1)
        .expect("REPRODUCTION.md lists the state-stream hashes");
    section
        .lines()
        .filter_map(|l| {
            let c: Vec<&str> = l.split(" | ").collect();
            let name = c.first()?.strip_prefix("| `")?.strip_suffix('`')?;
            let variant = c.get(1)?.split(' ').next()?.parse().ok()?;
            let hex = c.get(3)?.trim_end_matches(" |").trim_matches('`');
            Some((name.to_owned(), variant, hex.to_owned()))
        })
        .collect()
}

#[test]
fn every_firmware_scenario_records_identically_and_replays_to_its_listed_hash() {
    let listed = listed_digests();
    let mut checked = 0;
    for (name, _) in BUILTIN {
        let sc = Scenario::load(name).unwrap();
        if sc.firmware.is_none() {
            continue; // chapter 4: a model without the firmware, nothing on a bus
        }
        let (a, b) = (tmp(&format!("{name}-a")), tmp(&format!("{name}-b")));
        let res = record(&sc, &a);
        record(&sc, &b);
        let (ma, mb) = (
            std::fs::read(a.join("run.mcap")).unwrap(),
            std::fs::read(b.join("run.mcap")).unwrap(),
        );
        assert!(ma == mb, "{name}: two recordings differ");
        let rec = read_recording(&a.join("run.mcap")).unwrap();
        let v = replay(&rec, &sc).unwrap();
        assert!(v.identical(), "{name}: {:?}", v.divergence);
        for (i, (hex, n)) in v.digests.iter().enumerate() {
            let run: String = res.variants[i]
                .state_digest
                .hex()
                .iter()
                .map(|&c| char::from(c))
                .collect();
            assert_eq!(*hex, run, "{name} variant {i}: replay vs run");
            assert_eq!(*n, res.variants[i].rows.len() as u64);
            let l = listed
                .iter()
                .find(|(s, j, _)| s == name && *j == i)
                .unwrap_or_else(|| panic!("{name} variant {i} not in REPRODUCTION.md"));
            assert_eq!(
                l.2, *hex,
                "{name} variant {i}: REPRODUCTION.md lists another hash"
            );
        }
        checked += 1;
        std::fs::remove_dir_all(&a).ok();
        std::fs::remove_dir_all(&b).ok();
    }
    assert_eq!(checked, 8, "every built-in firmware scenario");
}

#[test]
fn a_what_if_with_changed_gains_first_differs_at_the_first_force_control_cycle() {
    let near = [
        ("surface.position_mm".to_owned(), toml::Value::Float(30.0)),
        ("duration_s".to_owned(), toml::Value::Float(2.5)),
    ];
    let src = ScenarioSource::load("fig5_2").unwrap();
    let (sc, _) = src.with_changes(&near).unwrap();
    let dir = tmp("whatif");
    record(&sc, &dir);
    let rec = read_recording(&dir.join("run.mcap")).unwrap();
    // variant 0 takes the scenario's impedance; variant 1 sets its own (unchanged)
    let mut changes = near.to_vec();
    changes.push((
        "controller.impedance".into(),
        sim::scenario::edit::parse_value("[1.0, 5.0, 3.0]"),
    ));
    let (changed, _) = src.with_changes(&changes).unwrap();
    let w = sim::replay::what_if(&rec, &changed).unwrap();
    assert!(w.misaligned.is_empty(), "{:?}", w.misaligned);
    let v0: Vec<_> = w.cycles.iter().filter(|c| c.variant == 0).collect();
    assert_eq!(v0.len(), rec.variants[0].states.len());
    let contact = v0
        .iter()
        .position(|c| c.contact_z)
        .expect("the arm reaches the table");
    assert!(contact > 100, "free motion first ({contact} cycles)");
    let firsts = w.first_differences();
    assert_eq!(firsts.len(), 1, "only variant 0 changed: {firsts:?}");
    assert_eq!(firsts[0].0, 0);
    // the cycle that detects contact still commands the approach; the force law's first
    // setpoint, where the gains act, is the next cycle: the first cycle in contact control
    assert_eq!(
        firsts[0].1,
        contact + 1,
        "first difference at the first cycle under force control"
    );
    assert!(
        v0[..=contact].iter().all(|c| !c.differs()),
        "free motion identical"
    );
    assert!(v0[contact..].iter().filter(|c| c.differs()).count() > 10);
    let files =
        sim::replay::write_what_if(&w, "controller.impedance=[1,5,3]", &dir.join("wi")).unwrap();
    assert_eq!(files.len(), 3);
    // what_if.png: three stacked panels, the x, y and z setpoints (IHDR width, height)
    let png = std::fs::read(dir.join("wi/what_if.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let be = |i: usize| u32::from_be_bytes(png[i..i + 4].try_into().unwrap());
    assert_eq!(
        (be(16), be(20)),
        (
            sim::replay::PLOT_WIDTH_PX,
            3 * sim::replay::PLOT_PANEL_HEIGHT_PX
        )
    );
    let csv = std::fs::read_to_string(dir.join("wi/what_if.csv")).unwrap();
    assert!(csv.starts_with("# OPEN-LOOP"));
    assert_eq!(csv.lines().count(), 2 + w.cycles.len());
    let md = std::fs::read_to_string(dir.join("wi/what_if.md")).unwrap();
    assert!(md.contains("OPEN LOOP"), "{md}");
    assert!(
        md.contains(&format!(
            "variant 0: {} cycles; commands first differ at cycle {}",
            v0.len(),
            contact + 1
        )),
        "{md}"
    );
    assert!(
        md.contains("variant 1:") && md.contains("commands identical"),
        "{md}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_trace_round_trips_mcap_csv_replay() {
    let sc = short_fig5_2(0.3);
    let dir = tmp("csv");
    record(&sc, &dir);
    let rec = read_recording(&dir.join("run.mcap")).unwrap();
    let csv = sim::replay::trace_to_csv(&rec);
    let back = sim::replay::trace_from_csv(&csv, "t.csv").unwrap();
    assert_eq!(back.scenario, "fig5_2");
    assert_eq!(back.variants.len(), rec.variants.len());
    for (a, b) in back.variants.iter().zip(&rec.variants) {
        assert_eq!(a.segments, b.segments, "every segment, header and access");
        assert!(a.states.is_empty());
    }
    let v = replay(&back, &sc).unwrap();
    assert!(v.identical(), "{:?}", v.divergence);
    assert_eq!(
        v.records, 0,
        "a CSV trace has no state records: writes are checked"
    );
    let (full, _) = (replay(&rec, &sc).unwrap(), ());
    assert_eq!(v.digests, full.digests, "the same state stream");
    // a changed write in the CSV is found
    let line = csv
        .lines()
        .position(|l| l.starts_with("0,cycle,3,") && l.contains(",w,"))
        .unwrap();
    let mut lines: Vec<String> = csv.lines().map(str::to_owned).collect();
    let cols: Vec<&str> = lines[line].split(',').collect();
    let changed = format!(
        "{:#04x}",
        u8::from_str_radix(&cols[6][2..], 16).unwrap() ^ 0x80
    );
    let mut c2: Vec<String> = cols.iter().map(|s| (*s).to_owned()).collect();
    c2[6] = changed;
    lines[line] = c2.join(",");
    let bad = sim::replay::trace_from_csv(&lines.join("\n"), "t.csv").unwrap();
    let d = replay(&bad, &sc).unwrap().divergence.unwrap();
    assert_eq!((d.variant, d.cycle), (0, 3));
    // a malformed line names the file, line, column and value
    lines[line] = lines[line].replace(",w,", ",x,");
    let e = sim::replay::trace_from_csv(&lines.join("\n"), "t.csv").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("t.csv:{}", line + 1)) && msg.contains("`dir` = x"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sim_replay_exits_0_when_identical_and_1_at_a_divergence() {
    let sc = short_fig5_2(0.2);
    let dir = tmp("cli");
    record(&sc, &dir);
    let mcap = dir.join("run.mcap");
    let csv = dir.join("trace.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sim"))
        .arg("replay")
        .arg(&mcap)
        .arg("--export-csv")
        .arg(&csv)
        .arg("--scenario")
        .arg("fig5_2")
        .output()
        .unwrap();
    // the recording is fig5_2 cut to 0.2 s; the built-in fig5_2 drives the same firmware
    // (same variants, commands and Fr steps within 0.2 s), so every recorded cycle replays
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(text.contains("identical"), "{text}");
    // the first recorded write (in the start-up) with its top bit flipped
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let k = lines.iter().position(|l| l.contains(",w,")).unwrap();
    let mut cols: Vec<String> = lines[k].split(',').map(str::to_owned).collect();
    let v = u8::from_str_radix(cols[6].trim_start_matches("0x"), 16).unwrap() ^ 0x80;
    cols[6] = format!("{v:#04x}");
    lines[k] = cols.join(",");
    std::fs::write(&csv, lines.join("\n")).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sim"))
        .arg("replay")
        .arg("--trace")
        .arg(&csv)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("replay diverged") && err.contains("port"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
