//! `REPRODUCTION.md` is generated (`cargo run --release -p sim -- report`): regenerate its
//! Markdown from fresh runs of every thesis-figure scenario and compare with the committed file,
//! so it cannot go stale. Also pins that the verdicts are computed: the shipped scenarios give
//! 14 of 16 reproduced, Fig. 4.10 not and Fig. 5.10 partly (docs/errata/sim.md §3, §8).

use sim::studies::report::{FIGURES, Status};

#[test]
fn committed_reproduction_md_is_up_to_date_and_verdicts_are_computed() {
    let runs = sim::studies::report::run_all(2).unwrap();
    let fresh = sim::studies::report::markdown(&runs);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../REPRODUCTION.md");
    let committed = std::fs::read_to_string(path).unwrap_or_default();
    if committed != fresh {
        let first = committed
            .lines()
            .zip(fresh.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(0);
        panic!(
            "REPRODUCTION.md is stale (first differing line {}): run `cargo run --release -p sim -- report`\n\
             committed: {:?}\nfresh:     {:?}",
            first + 1,
            committed.lines().nth(first),
            fresh.lines().nth(first)
        );
    }
    // every figure and its plot are there
    for f in FIGURES {
        assert!(fresh.contains(&format!("docs/figures/{}_{}", f.scenario, f.plot)));
        let png = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/figures/");
        assert!(
            std::path::Path::new(&format!("{png}{}_{}", f.scenario, f.plot)).exists(),
            "{} missing: run `sim report`",
            f.plot
        );
    }
    let status = |fig: &str| {
        let f = FIGURES.iter().find(|f| f.figure == fig).unwrap();
        let r = runs.iter().find(|r| r.scenario.name == f.scenario).unwrap();
        (f.check)(r).status
    };
    assert_eq!(status("4.10"), Status::NotReproduced);
    assert_eq!(status("5.10"), Status::Partly);
    assert_eq!(status("5.4"), Status::Reproduced);
    // a check does fail on a run that contradicts its statement: fig5_4 with both approaches at
    // 20 mm/s has no larger impulse at "40 mm/s"
    let src = sim::scenario::edit::ScenarioSource::load("fig5_4").unwrap();
    let (sc, _) = src
        .with_changes(&[("variant.1.speed_mm_s".into(), toml::Value::Float(20.0))])
        .unwrap();
    let r = sim::experiments::run(&sc, sc.seed, &mut |_| {}).unwrap();
    let f54 = FIGURES.iter().find(|f| f.figure == "5.4").unwrap();
    assert_eq!((f54.check)(&r).status, Status::NotReproduced);
}

#[test]
fn cli_report_check_passes_on_the_repo_and_fails_on_a_stale_copy() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let ok = std::process::Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["report", "--check", "--root", root])
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let dir = std::env::temp_dir().join(format!("sim-report-stale-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("REPRODUCTION.md"), "# old\n").unwrap();
    let stale = std::process::Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["report", "--check", "--root"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(stale.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&stale.stderr).contains("stale"));
    let _ = std::fs::remove_dir_all(&dir);
}
