//! Every relative Markdown link in the repository resolves to a file or folder in it, and no
//! file points outside the repository at the former design notes: their copies are
//! `docs/reference/spec.md`, `docs/reference/hardware.md`, `docs/reference/stack.md`, and the
//! architecture is `docs/architecture.md`.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// References that leave the repository (written with `concat!` so that this file does not
/// contain them itself).
const OUTSIDE: [&str; 5] = [
    concat!("..", "/shared/"),
    concat!("shared", "/SPEC.md"),
    concat!("shared", "/HARDWARE.md"),
    concat!("shared", "/ARCHITECTURE.md"),
    concat!("shared", "/STACK.md"),
];

/// Folders never searched: build output, version control, generated runs, fuzz data.
fn skipped(rel: &Path) -> bool {
    let name = rel.file_name().and_then(|n| n.to_str()).unwrap_or("");
    name.starts_with("target")
        || [".git", ".venv", "__pycache__", "node_modules"].contains(&name)
        || ["out", "fuzz/corpus", "fuzz/artifacts", "fuzz/coverage"]
            .iter()
            .any(|d| rel == Path::new(d))
}

/// Every file under `dir` (relative to `root`) that `keep` accepts, sorted.
fn files(root: &Path, dir: &Path, keep: &dyn Fn(&Path) -> bool, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(root.join(dir)) else {
        return;
    };
    let mut entries: Vec<PathBuf> = rd.flatten().map(|e| dir.join(e.file_name())).collect();
    entries.sort();
    for rel in entries {
        if root.join(&rel).is_dir() {
            if !skipped(&rel) {
                files(root, &rel, keep, out);
            }
        } else if keep(&rel) {
            out.push(rel);
        }
    }
}

fn is_markdown(p: &Path) -> bool {
    p.extension().is_some_and(|x| x == "md")
}

/// `line` without its inline code spans (a link inside backticks is not a link).
fn without_code_spans(line: &str) -> String {
    line.split('`').step_by(2).collect::<Vec<_>>().join(" ")
}

/// The relative link targets of Markdown `text` as `(line number, path)`: every
/// `[text](path)` and `[text](path#anchor)` outside code, without the anchor or a title;
/// web and mail links and pure `#anchor` links are left out.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let line = without_code_spans(line);
        for (at, _) in line.match_indices("](") {
            let rest = &line[at + 2..];
            let end = rest.find([')', ' ']).unwrap_or(rest.len());
            let target = rest[..end].trim_matches(['<', '>']);
            let path = target.split('#').next().unwrap_or_default();
            let external = target.contains("://") || target.starts_with("mailto:");
            if !path.is_empty() && !external {
                out.push((i + 1, path.to_owned()));
            }
        }
    }
    out
}

/// `(line number, reference)` of every reference to a place outside the repository.
fn outside_references(text: &str) -> Vec<(usize, &'static str)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        for o in OUTSIDE.iter().filter(|o| line.contains(**o)) {
            out.push((i + 1, *o));
        }
    }
    out
}

#[test]
fn the_link_finders_find_links() {
    let md = "see [a](b.md#x), [c](https://e.org/f.md) and [g](#top)\n\
              `[h](in_code.md)` [i](<dir/> \"title\")\n```\n[j](fenced.md)\n```\n";
    assert_eq!(links(md), [(1, "b.md".to_owned()), (2, "dir/".to_owned())]);
    let rs = format!("// see {}\nfn f() {{}}\n", OUTSIDE[3]);
    assert_eq!(outside_references(&rs), [(1, OUTSIDE[3])]);
}

#[test]
fn every_relative_markdown_link_resolves() {
    let root = root();
    let mut md = Vec::new();
    files(&root, Path::new(""), &is_markdown, &mut md);
    assert!(md.len() > 10, "only {} Markdown files found", md.len());
    let mut broken = Vec::new();
    for rel in &md {
        let text = std::fs::read_to_string(root.join(rel)).unwrap_or_default();
        let dir = rel.parent().unwrap_or(Path::new(""));
        for (line, target) in links(&text) {
            let resolved = match target.strip_prefix('/') {
                Some(from_root) => root.join(from_root),
                None => root.join(dir).join(&target),
            };
            if !resolved.exists() {
                broken.push(format!("{}:{line}: {target}", rel.display()));
            }
        }
    }
    assert!(
        broken.is_empty(),
        "{} broken links:\n{}",
        broken.len(),
        broken.join("\n")
    );
}

#[test]
fn nothing_points_outside_the_repository() {
    let root = root();
    let keep = |p: &Path| {
        is_markdown(p) || p.extension().is_some_and(|x| x == "rs") || p.ends_with("Cargo.toml")
    };
    let mut all = Vec::new();
    files(&root, Path::new(""), &keep, &mut all);
    let mut found = Vec::new();
    for rel in &all {
        let text = std::fs::read_to_string(root.join(rel)).unwrap_or_default();
        for (line, o) in outside_references(&text) {
            found.push(format!("{}:{line}: {o}", rel.display()));
        }
    }
    assert!(
        found.is_empty(),
        "{} references outside the repository (use docs/reference/spec.md, \
         docs/reference/hardware.md, docs/reference/stack.md, docs/architecture.md):\n{}",
        found.len(),
        found.join("\n")
    );
}
