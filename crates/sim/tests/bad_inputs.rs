//! The bad-input corpus (`tests/bad_inputs/*.toml` at the repository root) run against the
//! `sim` binary: every case has its expected class — `usage` (exit 2 with a located
//! message), `fail` (exit 1 with a reason), `runs` (exit 0 with finite, non-frozen results) —
//! and every case, whatever its class, must never exit 101 (panic) or by a signal (abort),
//! never hang (a time limit per case), and never exit 0 with a frozen or non-finite result.
//!
//! A case is a base scenario with edits (`set` dotted paths to TOML values, `remove` paths,
//! `append` raw text) or a raw `text`, run with `args` (`{scenario}`, `{out}`, `{dir}`,
//! `{fifo}` substituted; default `run {scenario} --quiet --out {out}`). A `[[field]]` table
//! is a shorthand for one `usage` case per value in `bad` (and one `runs` case per value in
//! `good`) of one field.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use serde::Deserialize;
use toml::Value;

/// The most wall time a case may take (debug build, a loaded machine).
const CASE_LIMIT: Duration = Duration::from_secs(120);

#[derive(Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    #[serde(default)]
    base: Option<String>,
    #[serde(default)]
    text: Option<String>,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    remove: Vec<String>,
    #[serde(default)]
    append: Option<String>,
    #[serde(default)]
    args: Option<Vec<String>>,
    expect: String,
    #[serde(default)]
    contains: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Field {
    base: String,
    path: String,
    #[serde(default)]
    bad: Vec<Value>,
    #[serde(default)]
    good: Vec<Value>,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    contains: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Corpus {
    #[serde(default)]
    case: Vec<Case>,
    #[serde(default)]
    field: Vec<Field>,
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs")
}

fn load_cases() -> Vec<(String, Case)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let mut out = Vec::new();
    for f in files {
        let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
        let c: Corpus = toml::from_str(&std::fs::read_to_string(&f).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        for case in c.case {
            out.push((stem.clone(), case));
        }
        for fl in c.field {
            for (kind, values) in [("usage", &fl.bad), ("runs", &fl.good)] {
                for v in values {
                    let mut set = fl.set.clone();
                    set.insert(fl.path.clone(), v.clone());
                    out.push((
                        stem.clone(),
                        Case {
                            name: format!("{} {} = {v}", fl.base, fl.path),
                            base: Some(fl.base.clone()),
                            set,
                            expect: kind.into(),
                            contains: if kind == "usage" {
                                fl.contains.clone()
                            } else {
                                None
                            },
                            ..Case::default()
                        },
                    ));
                }
            }
        }
    }
    out
}

/// Sets `path` (dotted; numbers index arrays) in `t` to `v` (`None`: removes it), creating
/// tables as needed.
fn set_path(t: &mut Value, path: &str, v: Option<Value>) {
    let (k, rest) = match path.split_once('.') {
        Some((k, r)) => (k, Some(r)),
        None => (path, None),
    };
    match t {
        Value::Array(a) => {
            let n: usize = k.parse().unwrap_or_else(|_| panic!("{path}: index `{k}`"));
            match (rest, v) {
                (Some(r), v) => set_path(&mut a[n], r, v),
                (None, Some(v)) => a[n] = v,
                (None, None) => {
                    a.remove(n);
                }
            }
        }
        Value::Table(tab) => match (rest, v) {
            (Some(r), v) => set_path(
                tab.entry(k.to_owned())
                    .or_insert_with(|| Value::Table(toml::Table::new())),
                r,
                v,
            ),
            (None, Some(v)) => {
                tab.insert(k.to_owned(), v);
            }
            (None, None) => {
                tab.remove(k);
            }
        },
        _ => panic!("{path}: `{k}` is not in a table or array"),
    }
}

fn scenario_text(c: &Case) -> Option<String> {
    if let Some(t) = &c.text {
        return Some(t.clone());
    }
    let base = c.base.as_ref()?;
    let (_, text) = sim::scenario::BUILTIN
        .iter()
        .find(|(n, _)| n == base)
        .unwrap_or_else(|| panic!("{}: no built-in {base}", c.name));
    let mut v: Value = toml::from_str(text).unwrap();
    for (k, x) in &c.set {
        set_path(&mut v, k, Some(x.clone()));
    }
    for k in &c.remove {
        set_path(&mut v, k, None);
    }
    let mut s = toml::to_string(&v).unwrap();
    if let Some(a) = &c.append {
        s.push('\n');
        s.push_str(a);
    }
    Some(s)
}

/// The numbers of a JSON document, all of them.
fn numbers(v: &serde_json::Value, out: &mut Vec<f64>) {
    match v {
        serde_json::Value::Number(n) => out.push(n.as_f64().unwrap_or(f64::NAN)),
        serde_json::Value::Array(a) => a.iter().for_each(|x| numbers(x, out)),
        serde_json::Value::Object(o) => o.values().for_each(|x| numbers(x, out)),
        _ => {}
    }
}

/// A `runs` case's folder: `metrics.json` names only files that exist, its numbers are finite,
/// and no trace is frozen (the force column of each trace varies).
fn check_outputs(out: &Path) -> Result<(), String> {
    let Ok(text) = std::fs::read_to_string(out.join("metrics.json")) else {
        return Ok(()); // sweeps and other commands write no metrics.json
    };
    let j: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    let mut xs = Vec::new();
    numbers(&j, &mut xs);
    if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
        return Err(format!("metrics.json holds {x}"));
    }
    for v in j["variants"].as_array().into_iter().flatten() {
        let csv = v["csv"].as_str().unwrap_or_default();
        let t = std::fs::read_to_string(out.join(csv))
            .map_err(|e| format!("metrics.json names {csv}: {e}"))?;
        let head: Vec<&str> = t.lines().next().unwrap_or_default().split(',').collect();
        let col = head
            .iter()
            .position(|h| h.starts_with("force_n"))
            .unwrap_or(2);
        let vals: Vec<f64> = t
            .lines()
            .skip(1)
            .filter_map(|l| l.split(',').nth(col).and_then(|x| x.parse().ok()))
            .collect();
        if vals.iter().any(|x| !x.is_finite()) {
            return Err(format!("{csv}: non-finite force"));
        }
        if vals.windows(2).all(|w| w[0] == w[1]) {
            return Err(format!("{csv}: the force is frozen at {:?}", vals.first()));
        }
    }
    Ok(())
}

/// Runs one case; `Err` says what broke its contract.
fn run_case(i: usize, file: &str, c: &Case, root: &Path) -> Result<(), String> {
    let dir = root.join(format!("c{i}"));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("scenario.toml");
    if let Some(t) = scenario_text(c) {
        std::fs::write(&scenario, t).unwrap();
    }
    let fifo = root.join("fifo.toml");
    let out = dir.join("out");
    let default = ["run", "{scenario}", "--quiet", "--out", "{out}"];
    let args: Vec<String> = c
        .args
        .clone()
        .unwrap_or_else(|| default.iter().map(|s| (*s).to_owned()).collect())
        .iter()
        .map(|a| {
            a.replace("{scenario}", &scenario.display().to_string())
                .replace("{out}", &out.display().to_string())
                .replace("{dir}", &dir.display().to_string())
                .replace("{fifo}", &fifo.display().to_string())
        })
        .collect();
    let mut child = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(&args)
        .current_dir(&dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.join("stderr")).unwrap())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > CASE_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("{file}: `{}`: hung (> {CASE_LIMIT:?})", c.name));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let err = std::fs::read_to_string(dir.join("stderr")).unwrap_or_default();
    let bad = |what: String| Err(format!("{file}: `{}` ({args:?}): {what}\n{err}", c.name));
    let code = match status.code() {
        None => return bad(format!("killed by a signal ({status})")),
        Some(101) => return bad("panicked (exit 101)".into()),
        Some(134) => return bad("aborted (exit 134)".into()),
        Some(c) => c,
    };
    let want = match c.expect.as_str() {
        "usage" => 2,
        "fail" => 1,
        "runs" => 0,
        e => return bad(format!("unknown class `{e}`")),
    };
    if code != want {
        return bad(format!("exit {code}, expected {want} ({})", c.expect));
    }
    if let Some(s) = &c.contains
        && !err.contains(s.as_str())
    {
        return bad(format!("stderr lacks `{s}`"));
    }
    if want == 2 && (c.text.is_some() || c.base.is_some()) && c.contains.is_none() {
        // a scenario error is located: `<file>:<line>`
        let p = format!("{}:", scenario.display());
        let located = err.find(&p).is_some_and(|k| {
            err[k + p.len()..]
                .chars()
                .next()
                .is_some_and(|ch| ch.is_ascii_digit())
        });
        if !located {
            return bad("the message is not located (file:line)".into());
        }
    }
    if want != 0 && !err.contains("error:") {
        return bad("no error message".into());
    }
    if code == 0 {
        check_outputs(&out).or_else(bad)?;
    }
    Ok(())
}

#[test]
fn the_bad_input_corpus_meets_its_classes() {
    let cases = load_cases();
    assert!(cases.len() >= 200, "only {} cases", cases.len());
    let root = std::env::temp_dir().join(format!("sim-bad-inputs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    #[cfg(unix)]
    {
        let _ = Command::new("mkfifo").arg(root.join("fifo.toml")).status();
    }
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((file, c)) = cases.get(i) else { break };
                    if let Err(e) = run_case(i, file, c, &root) {
                        failures.lock().unwrap().push(e);
                    }
                }
            });
        }
    });
    let f = failures.into_inner().unwrap();
    assert!(
        f.is_empty(),
        "{} of {} cases failed:\n{}",
        f.len(),
        cases.len(),
        f.join("\n\n")
    );
    let _ = std::fs::remove_dir_all(&root);
}
