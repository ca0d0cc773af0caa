//! The workspace's import structure, read from the sources: which crate depends on which
//! (`[dependencies]` of every `crates/*/Cargo.toml`, dev-dependencies excluded) and which
//! source file of a crate refers to which other file (`crate::…`, `super::…`, `self::…`
//! paths in code, comments and string literals removed; a module referring to its own
//! sub-modules is containment, not an arrow).
//!
//! `tests/tests/layout.rs` holds the rules: no circle between crates or between the files of a
//! crate, and the crate and wing directions of `docs/architecture.md`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A directed graph over names (crates or module paths).
pub type Graph = BTreeMap<String, BTreeSet<String>>;

/// The normal dependencies between the workspace's crates (by package name), from every
/// `crates/*/Cargo.toml` under `root`.
///
/// # Panics
/// On an unreadable or malformed manifest (a broken checkout).
#[must_use]
pub fn crate_graph(root: &Path) -> Graph {
    let mut manifests = Vec::new();
    for e in std::fs::read_dir(root.join("crates"))
        .expect("crates/")
        .flatten()
    {
        let m = e.path().join("Cargo.toml");
        if m.is_file() {
            manifests.push(m);
        }
    }
    let mut names = BTreeMap::new();
    let mut tables = Vec::new();
    for m in &manifests {
        let text = std::fs::read_to_string(m).expect("manifest");
        let doc: toml::Table = text.parse().expect("manifest parses");
        let name = doc["package"]["name"].as_str().expect("name").to_owned();
        names.insert(name.clone(), ());
        tables.push((name, doc));
    }
    let mut g = Graph::new();
    for (name, doc) in tables {
        let deps = doc.get("dependencies").and_then(|d| d.as_table());
        let set = deps
            .map(|d| {
                d.keys()
                    .filter(|k| names.contains_key(*k))
                    .cloned()
                    .collect()
            })
            .unwrap_or_default();
        g.insert(name, set);
    }
    g
}

/// Every `.rs` file under `src` with its module path (`crate`, `crate::a`, `crate::a::b`).
/// `main.rs` and `src/bin/*` are separate roots named `bin:<file>`.
#[must_use]
pub fn module_files(src: &Path) -> BTreeMap<String, PathBuf> {
    let mut out = BTreeMap::new();
    walk(src, src, &mut out);
    out
}

fn walk(src: &Path, dir: &Path, out: &mut BTreeMap<String, PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            walk(src, &p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.insert(module_path(src, &p), p);
        }
    }
}

fn module_path(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap_or(file);
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().trim_end_matches(".rs").to_owned())
        .collect();
    if parts == ["main"] || parts.first().is_some_and(|p| p == "bin") {
        return format!("bin:{}", rel.display());
    }
    if parts.last().is_some_and(|l| l == "mod" || l == "lib") {
        parts.pop();
    }
    let mut m = String::from("crate");
    for p in parts {
        m.push_str("::");
        m.push_str(&p);
    }
    m
}

/// `text` without comments, string and char literals (so doc links and messages do not count).
#[must_use]
pub fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                    i += 1;
                }
                i += 2;
            }
            b'r' if b.get(i + 1) == Some(&b'"') || b.get(i + 1) == Some(&b'#') => {
                // raw string r"…" / r#"…"#
                let mut j = i + 1;
                let mut hashes = 0;
                while b.get(j) == Some(&b'#') {
                    hashes += 1;
                    j += 1;
                }
                if b.get(j) != Some(&b'"') {
                    out.push('r');
                    i += 1;
                    continue;
                }
                j += 1;
                loop {
                    if j >= b.len() {
                        break;
                    }
                    if b[j] == b'"' && b[j + 1..].iter().take(hashes).all(|&c| c == b'#') {
                        j += 1 + hashes;
                        break;
                    }
                    j += 1;
                }
                out.push_str("\"\"");
                i = j;
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                i += 1;
                out.push_str("\"\"");
            }
            b'\'' if b.get(i + 2) == Some(&b'\'') || b.get(i + 1) == Some(&b'\\') => {
                // a char literal ('x', '\n', '\''); lifetimes ('a) pass through
                i += 1;
                while i < b.len() && b[i] != b'\'' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                i += 1;
            }
            c => {
                out.push(char::from(c));
                i += 1;
            }
        }
    }
    out
}

/// Module paths named in `code` of the module `me`: every `crate::a::b…`, `super::…` and
/// `self::…` path, including the items of `use x::{a, b::c}` groups, resolved to absolute
/// segments (`["crate", "a", "b"]`, item names included).
#[must_use]
pub fn referenced_paths(me: &str, code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let me_parts: Vec<&str> = me.split("::").collect();
    let chars: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let boundary = i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '_');
        if boundary {
            for head in ["crate::", "super::", "self::"] {
                if starts_with(&chars, i, head) && !(i >= 1 && chars[i - 1] == '$') {
                    let (paths, end) = parse_path(&chars, i);
                    for p in paths {
                        if let Some(abs) = absolute(&me_parts, &p) {
                            out.push(abs);
                        }
                    }
                    i = end;
                    break;
                }
            }
        }
        i += 1;
    }
    out
}

fn starts_with(chars: &[char], i: usize, s: &str) -> bool {
    s.chars()
        .enumerate()
        .all(|(k, c)| chars.get(i + k) == Some(&c))
}

/// Parses `a::b::{c, d::e}` at `i`; returns every full path and the index after it.
fn parse_path(chars: &[char], mut i: usize) -> (Vec<Vec<String>>, usize) {
    let mut prefix = Vec::new();
    loop {
        let start = i;
        while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
            i += 1;
        }
        if i > start {
            prefix.push(chars[start..i].iter().collect::<String>());
        }
        if starts_with(chars, i, "::") {
            i += 2;
            if chars.get(i) == Some(&'{') {
                let mut out = Vec::new();
                i += 1;
                loop {
                    while i < chars.len() && chars[i].is_whitespace() {
                        i += 1;
                    }
                    if i >= chars.len() || chars[i] == '}' {
                        return (out, i + 1);
                    }
                    let (subs, end) = parse_path(chars, i);
                    for s in subs {
                        let mut p = prefix.clone();
                        p.extend(s);
                        out.push(p);
                    }
                    i = end;
                    while i < chars.len() && (chars[i].is_whitespace() || chars[i] == ',') {
                        i += 1;
                    }
                }
            }
            continue;
        }
        return (vec![prefix], i);
    }
}

fn absolute(me: &[&str], p: &[String]) -> Option<Vec<String>> {
    let mut cur: Vec<String> = me.iter().map(|s| (*s).to_owned()).collect();
    let mut rest = p;
    match rest.first().map(String::as_str) {
        Some("crate") => {
            cur = vec!["crate".to_owned()];
            rest = &rest[1..];
        }
        Some("self") => rest = &rest[1..],
        Some("super") => {
            while rest.first().is_some_and(|s| s == "super") {
                cur.pop()?;
                rest = &rest[1..];
            }
        }
        _ => return None,
    }
    if cur.is_empty() {
        return None;
    }
    cur.extend(rest.iter().cloned());
    Some(cur)
}

/// The file-level import graph of the crate whose sources are in `src`: an arrow from a module
/// to the deepest module file each of its paths names (not to itself or its own descendants;
/// `bin:` roots name the library as `crate`).
#[must_use]
pub fn file_graph(src: &Path) -> Graph {
    let files = module_files(src);
    let mut g = Graph::new();
    for (m, path) in &files {
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let me = if m.starts_with("bin:") { "crate" } else { m };
        let mut set = BTreeSet::new();
        for p in referenced_paths(me, &without_test_modules(&code_only(&text))) {
            if let Some(t) = deepest_module(&files, &p) {
                let inside = t == *m || t.starts_with(&format!("{m}::"));
                if !inside && !m.starts_with("bin:") || m.starts_with("bin:") && t != "crate" {
                    set.insert(t);
                }
            }
        }
        g.insert(m.clone(), set);
    }
    g
}

/// `code` without its `#[cfg(test)] mod … { … }` blocks: a unit-test module may reach anywhere
/// in its crate (and its `super` is not the file's parent), so it draws no arrow.
#[must_use]
pub fn without_test_modules(code: &str) -> String {
    let mut out = String::with_capacity(code.len());
    let mut rest = code;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let after = &rest[at + "#[cfg(test)]".len()..];
        // an inline module only (`mod x;` is a file of its own, scanned as such)
        let inline = after
            .trim_start()
            .strip_prefix("mod ")
            .and_then(|m| m.find(['{', ';']).map(|b| (m, b)))
            .filter(|&(m, b)| m[b..].starts_with('{'));
        let Some(body) = inline else {
            out.push_str("#[cfg(test)]");
            rest = after;
            continue;
        };
        let (m, open) = body;
        let mut depth = 0usize;
        let mut end = m.len();
        for (i, c) in m[open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + i + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = &m[end..];
    }
    out.push_str(rest);
    out
}

fn deepest_module(files: &BTreeMap<String, PathBuf>, p: &[String]) -> Option<String> {
    (1..=p.len())
        .rev()
        .map(|n| p[..n].join("::"))
        .find(|m| files.contains_key(m))
}

/// Every circle of `g` (strongly connected components with more than one node, or a node with
/// an arrow to itself), each sorted.
#[must_use]
pub fn circles(g: &Graph) -> Vec<Vec<String>> {
    // Tarjan's algorithm, iterative enough for a few hundred nodes
    struct T<'a> {
        g: &'a Graph,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        next: usize,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        t.index.insert(v, t.next);
        t.low.insert(v, t.next);
        t.next += 1;
        t.stack.push(v);
        t.on.insert(v);
        if let Some(ws) = t.g.get(v) {
            for w in ws {
                let w = w.as_str();
                if !t.index.contains_key(w) {
                    visit(t, w);
                    let lw = t.low[w];
                    let lv = t.low[v];
                    t.low.insert(v, lv.min(lw));
                } else if t.on.contains(w) {
                    let iw = t.index[w];
                    let lv = t.low[v];
                    t.low.insert(v, lv.min(iw));
                }
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on.remove(w);
                comp.push(w.to_owned());
                if w == v {
                    break;
                }
            }
            let self_loop = t.g.get(v).is_some_and(|s| s.contains(v));
            if comp.len() > 1 || self_loop {
                comp.sort();
                t.out.push(comp);
            }
        }
    }
    let mut t = T {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in g.keys() {
        if !t.index.contains_key(v.as_str()) {
            visit(&mut t, v);
        }
    }
    t.out
}

/// The floors of `g`: the number of nodes on its longest import chain, the nodes of a circle
/// counted as one (a graph without arrows has one floor per node, i.e. 1).
#[must_use]
pub fn floors(g: &Graph) -> usize {
    let mut rep: BTreeMap<&str, String> = BTreeMap::new();
    for c in circles(g) {
        for n in &c {
            if let Some((k, _)) = g.get_key_value(n) {
                rep.insert(k.as_str(), c[0].clone());
            }
        }
    }
    let of = |n: &str| rep.get(n).cloned().unwrap_or_else(|| n.to_owned());
    let mut dag = Graph::new();
    for (a, bs) in g {
        let e = dag.entry(of(a)).or_default();
        e.extend(bs.iter().map(|b| of(b)).filter(|b| *b != of(a)));
    }
    fn height(dag: &Graph, n: &str, memo: &mut BTreeMap<String, usize>) -> usize {
        if let Some(&h) = memo.get(n) {
            return h;
        }
        let below = dag.get(n).map_or(0, |bs| {
            bs.iter().map(|b| height(dag, b, memo)).max().unwrap_or(0)
        });
        memo.insert(n.to_owned(), below + 1);
        below + 1
    }
    let mut memo = BTreeMap::new();
    dag.keys()
        .map(|n| height(&dag, n, &mut memo))
        .max()
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_resolve_through_groups_super_and_self() {
        let code = code_only(
            "use crate::a::{b, c::D};\n// use crate::zz::x;\nlet s = \"crate::yy\";\nuse super::e::F; self::g::h();",
        );
        let p = referenced_paths("crate::m::n", &code);
        let joined: Vec<String> = p.iter().map(|v| v.join("::")).collect();
        assert_eq!(
            joined,
            [
                "crate::a::b",
                "crate::a::c::D",
                "crate::m::e::F",
                "crate::m::n::g::h"
            ]
        );
    }

    #[test]
    fn test_modules_draw_no_arrow() {
        let code = "use crate::a::X;\n#[cfg(test)]\nmod tests {\n    use super::*;\n    fn f() { crate::b::g(); }\n}\nuse crate::c::Y;";
        let kept = without_test_modules(code);
        assert!(kept.contains("crate::a::X") && kept.contains("crate::c::Y"));
        assert!(
            !kept.contains("crate::b") && !kept.contains("super"),
            "{kept}"
        );
        // a `#[cfg(test)]` on anything else stays
        assert!(without_test_modules("#[cfg(test)]\nfn t() {}").contains("fn t()"));
        let file_module = "#[cfg(test)]\nmod tests;\nfn f() { crate::d::h(); }";
        assert!(without_test_modules(file_module).contains("crate::d::h"));
    }

    fn graph(edges: &[(&str, &[&str])]) -> Graph {
        edges
            .iter()
            .map(|(a, bs)| {
                (
                    (*a).to_owned(),
                    bs.iter().map(|b| (*b).to_owned()).collect(),
                )
            })
            .collect()
    }

    #[test]
    fn floors_count_the_longest_chain_and_a_circle_as_one() {
        let g = graph(&[("a", &["b"]), ("b", &["c"]), ("c", &[]), ("d", &[])]);
        assert_eq!(floors(&g), 3);
        let g = graph(&[("a", &["b"]), ("b", &["a", "c"]), ("c", &[])]);
        assert_eq!(floors(&g), 2);
        assert_eq!(floors(&Graph::new()), 0);
    }

    #[test]
    fn circles_are_found_and_a_chain_is_not_one() {
        let mut g = Graph::new();
        let e = |a: &str, b: &[&str]| (a.to_owned(), b.iter().map(|s| (*s).to_owned()).collect());
        g.extend([
            e("a", &["b"]),
            e("b", &["c"]),
            e("c", &["a"]),
            e("d", &["a"]),
        ]);
        assert_eq!(circles(&g), vec![vec!["a", "b", "c"]]);
        g.insert("c".to_owned(), BTreeSet::new());
        assert!(circles(&g).is_empty());
    }
}
