//! The import structure is a promise (docs/architecture.md): arrows point one way. Fails on a
//! circle between crates or between the files of any crate, and on a forbidden direction.

use std::path::{Path, PathBuf};

use irb6_e2e::layout::{circles, crate_graph, file_graph};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The core crates: `no_std`, below every host crate.
const CORE: &[&str] = &["kinematics", "mrac", "hal-isreg", "resolver", "firmware"];

/// The floor of each crate (docs/architecture.md): a crate depends only on lower floors.
const CRATE_FLOORS: &[(&str, u8)] = &[
    ("kinematics", 0),
    ("mrac", 0),
    ("hal-isreg", 0),
    ("resolver", 0),
    ("firmware", 1),
    ("testkit", 2),
    ("twin", 2),
    ("sim", 3),
    ("py-bindings", 4),
];

/// What the physical twin must never need: recording, plotting, live transport, the simulator.
const NOT_IN_TWIN: &[&str] = &[
    "sim",
    "mcap",
    "iceoryx2",
    "plotters",
    "png",
    "foxglove",
    "serde_json",
];

/// The floor of each wing of `crates/sim/src` (docs/architecture.md): a wing imports only
/// wings on lower floors (siblings on one floor do not import each other).
const SIM_WINGS: &[(&str, u8)] = &[
    ("error", 0),
    ("scenario", 1),
    ("command", 2),
    ("experiments", 3),
    ("outputs", 4),
    ("live", 4),
    ("studies", 5),
    ("replay", 5),
    ("cli", 6),
];

fn floor(table: &[(&str, u8)], name: &str) -> Option<u8> {
    table.iter().find(|(n, _)| *n == name).map(|&(_, f)| f)
}

#[test]
fn no_crate_depends_on_a_crate_above_it() {
    let g = crate_graph(&root());
    assert!(circles(&g).is_empty(), "crate circles: {:?}", circles(&g));
    for c in CORE {
        let deps = &g[*c];
        assert!(
            deps.iter().all(|d| CORE.contains(&d.as_str())),
            "core crate {c} depends on a host crate: {deps:?}"
        );
    }
    for (c, deps) in &g {
        assert!(
            !deps.contains("testkit"),
            "{c} depends on testkit outside its tests"
        );
        let Some(fc) = floor(CRATE_FLOORS, c) else {
            panic!("crate {c} has no floor in CRATE_FLOORS (add it, see docs/architecture.md)");
        };
        for d in deps {
            let fd = floor(CRATE_FLOORS, d).unwrap_or(u8::MAX);
            assert!(fd < fc, "{c} (floor {fc}) depends on {d} (floor {fd})");
        }
    }
}

#[test]
fn the_twin_needs_no_recorder_plotter_or_live_transport() {
    let text = std::fs::read_to_string(root().join("crates/twin/Cargo.toml")).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let deps = doc["dependencies"].as_table().unwrap();
    assert!(deps.contains_key("kinematics"), "read the wrong table");
    for name in deps.keys() {
        assert!(
            !NOT_IN_TWIN.contains(&name.as_str()),
            "twin depends on {name}"
        );
    }
}

#[test]
fn sim_wings_import_downwards_only() {
    let g = file_graph(&root().join("crates/sim/src"));
    let wing = |m: &str| m.split("::").nth(1).map(str::to_owned);
    let mut wrong = Vec::new();
    for (m, targets) in &g {
        let Some(w) = wing(m) else { continue }; // the crate root and bin:main see every wing
        let Some(fw) = floor(SIM_WINGS, &w) else {
            wrong.push(format!("{m}: wing {w} has no floor in SIM_WINGS"));
            continue;
        };
        for t in targets {
            let Some(tw) = wing(t).filter(|tw| *tw != w) else {
                continue;
            };
            let ft = floor(SIM_WINGS, &tw).unwrap_or(u8::MAX);
            if ft >= fw {
                wrong.push(format!(
                    "{m} (wing {w}, floor {fw}) imports {t} (floor {ft})"
                ));
            }
        }
    }
    assert!(g.len() > 50, "only {} files read", g.len());
    assert!(wrong.is_empty(), "wrong directions:\n{}", wrong.join("\n"));
}

#[test]
fn no_file_imports_in_a_circle() {
    let mut found = Vec::new();
    let mut files = 0;
    for e in std::fs::read_dir(root().join("crates")).unwrap().flatten() {
        let src = e.path().join("src");
        if src.is_dir() {
            let g = file_graph(&src);
            files += g.len();
            for c in circles(&g) {
                found.push(format!(
                    "{}: {}",
                    e.file_name().to_string_lossy(),
                    c.join(" ⇄ ")
                ));
            }
        }
    }
    assert!(files > 100, "only {files} files read");
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
}
