//! The import structure is a promise (docs/architecture.md): arrows point one way. Fails on a
//! circle between crates or between the files of any crate, and on a forbidden direction.

use std::path::{Path, PathBuf};

use irb6_e2e::layout::{circles, crate_graph, file_graph};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The core crates: `no_std`, below every host crate.
const CORE: &[&str] = &["kinematics", "mrac", "hal-isreg", "resolver", "firmware"];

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
    }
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
