//! Prints the layout of a checkout, crate by crate: source files, lines, the largest file,
//! floors (the longest import chain between the files, a circle counted as one) and import
//! circles — the figures the restructuring reports before and after.
//!
//! `cargo run -p irb6-e2e --example layout_report [ROOT]` (default: this workspace).

use std::path::{Path, PathBuf};

use irb6_e2e::layout::{circles, file_graph, floors, module_files};

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

fn report(name: &str, src: &Path) {
    let files = module_files(src);
    let sizes: Vec<usize> = files.values().map(|p| lines(p)).collect();
    let g = file_graph(src);
    let found = circles(&g);
    let sizes_of: Vec<usize> = found.iter().map(Vec::len).collect();
    println!(
        "{name:12} files {:3}  lines {:6}  largest {:5}  floors {:2}  circles {} {sizes_of:?}",
        files.len(),
        sizes.iter().sum::<usize>(),
        sizes.iter().max().copied().unwrap_or(0),
        floors(&g),
        found.len(),
    );
}

fn main() {
    let root = std::env::args().nth(1).map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join(".."),
        PathBuf::from,
    );
    let Ok(dir) = std::fs::read_dir(root.join("crates")) else {
        eprintln!("layout_report: no crates/ folder under {}", root.display());
        std::process::exit(2);
    };
    let mut crates: Vec<PathBuf> = dir.flatten().map(|e| e.path()).collect();
    crates.sort();
    for c in crates {
        let src = c.join("src");
        if src.is_dir() {
            let name = c
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            report(&name, &src);
        }
    }
}
