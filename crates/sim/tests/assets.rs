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
        sim::urdf::urdf(&sim::scene3d::firmware_robot()),
        "the CLI prints the library's URDF"
    );
    let committed = std::fs::read_to_string(repo().join("assets/irb6.urdf")).unwrap();
    assert!(
        committed == generated,
        "assets/irb6.urdf is stale: regenerate it with `cargo run -p sim -- urdf > assets/irb6.urdf`"
    );
    assert!(generated.contains("<joint name=\"joint5\" type=\"revolute\">"));
}
