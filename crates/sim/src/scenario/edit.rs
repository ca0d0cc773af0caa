//! Changing scenario fields by dotted TOML path (`controller.zeta`, `surface.stiffness_n_per_mm`,
//! `controller.impedance.1`, `variant.1.speed_mm_s`), as `sim sweep` and the Python
//! `irb6.Scenario.set/replace` do.
//!
//! A change works on the scenario's TOML *text* at [`toml::Value`] level: the path is walked
//! through tables (by key) and arrays (by index), the last key is inserted or replaced, and the
//! changed document is re-serialised and parsed again by [`Scenario::parse`], so every changed
//! value is validated exactly like a hand-written file (unknown keys are rejected there, a bad
//! value names its field, value and unit). A path through a missing section or an out-of-range
//! index fails here with [`SimError::Change`].
//!
//! ```
//! use sim::scenario::edit::ScenarioSource;
//! let src = ScenarioSource::load("fig4_4").unwrap();
//! let (sc, _text) = src
//!     .with_changes(&[("surface.stiffness_n_per_mm".into(), toml::Value::Float(32.0))])
//!     .unwrap();
//! assert_eq!(sc.surface_stiffness_n_per_mm, 32.0);
//! let e = src.with_changes(&[("nowhere.zeta".into(), toml::Value::Float(1.0))]).unwrap_err();
//! assert!(e.to_string().contains("no section `nowhere`"));
//! ```

use std::path::Path;

use super::{BUILTIN, Scenario};
use crate::error::SimError;

/// A scenario's TOML text with the names [`Scenario::parse`] needs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenarioSource {
    /// The TOML text.
    pub text: String,
    /// What errors call it (`scenarios/fig5_4.toml` or the file path).
    pub file: String,
    /// The scenario name (built-in name or file stem).
    pub name: String,
}

impl ScenarioSource {
    /// The text of a built-in scenario by name, or of a TOML file by path (as
    /// [`Scenario::load`]).
    ///
    /// # Errors
    /// [`SimError::UnknownScenario`] or [`SimError::Io`].
    pub fn load(name_or_path: &str) -> Result<Self, SimError> {
        if let Some((n, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return Ok(Self {
                text: (*text).to_owned(),
                file: format!("scenarios/{n}.toml"),
                name: (*n).to_owned(),
            });
        }
        let path = Path::new(name_or_path);
        if path.symlink_metadata().is_ok() {
            let text = super::file::read_scenario_file(path)?;
            let name = path.file_stem().map_or_else(
                || "scenario".to_owned(),
                |s| s.to_string_lossy().into_owned(),
            );
            return Ok(Self {
                text,
                file: path.display().to_string(),
                name,
            });
        }
        // the same error as Scenario::load
        Err(Scenario::load(name_or_path)
            .err()
            .unwrap_or_else(|| SimError::UnknownScenario {
                name: name_or_path.to_owned(),
                available: String::new(),
            }))
    }

    /// Parses the unchanged text.
    ///
    /// # Errors
    /// The parse/validation errors of [`Scenario::parse`].
    pub fn parse(&self) -> Result<Scenario, SimError> {
        Scenario::parse(&self.text, &self.file, &self.name)
    }

    /// The scenario with `changes` applied (in order) and its changed TOML text. Errors of the
    /// re-parse name the file as `<file> (modified)`.
    ///
    /// # Errors
    /// [`SimError::Change`] for a path that leads nowhere, else the errors of
    /// [`Scenario::parse`] for the changed text (unknown field, bad value).
    pub fn with_changes(
        &self,
        changes: &[(String, toml::Value)],
    ) -> Result<(Scenario, String), SimError> {
        let text = apply_changes(&self.text, &self.file, changes)?;
        let sc = Scenario::parse(&text, &format!("{} (modified)", self.file), &self.name)?;
        Ok((sc, text))
    }

    /// The value at a dotted path (`None`: the last key is not set).
    ///
    /// # Errors
    /// [`SimError::Change`] if the path leads through a missing section.
    pub fn get(&self, path: &str) -> Result<Option<toml::Value>, SimError> {
        let mut root = parse_table(&self.text, &self.file)?;
        let (parent, key) = slot(&mut root, &self.file, path)?;
        Ok(match parent {
            toml::Value::Table(t) => t.get(&key).cloned(),
            toml::Value::Array(a) => key.parse::<usize>().ok().and_then(|i| a.get(i).cloned()),
            _ => None,
        })
    }
}

fn change_err(file: &str, path: &str, reason: String) -> SimError {
    SimError::Change {
        file: file.to_owned(),
        path: path.to_owned(),
        reason,
    }
}

fn parse_table(text: &str, file: &str) -> Result<toml::Value, SimError> {
    text.parse::<toml::Table>()
        .map(toml::Value::Table)
        .map_err(|e| SimError::Parse {
            file: file.to_owned(),
            line: 1,
            column: 1,
            message: e.to_string(),
        })
}

/// Walks a dotted path to the parent table/array and returns it with the last key.
fn slot<'a>(
    root: &'a mut toml::Value,
    file: &str,
    path: &str,
) -> Result<(&'a mut toml::Value, String), SimError> {
    let parts: Vec<&str> = path.split('.').collect();
    let Some((last, head)) = parts.split_last() else {
        return Err(change_err(file, path, "empty field path".into()));
    };
    if parts.iter().any(|p| p.is_empty()) {
        return Err(change_err(file, path, "empty component in the path".into()));
    }
    let mut cur = root;
    for p in head {
        cur = match cur {
            toml::Value::Table(t) => t
                .get_mut(*p)
                .ok_or_else(|| change_err(file, path, format!("no section `{p}` in `{path}`")))?,
            toml::Value::Array(a) => {
                let i: usize = p.parse().map_err(|_| {
                    change_err(file, path, format!("`{p}` in `{path}` must be an index"))
                })?;
                let n = a.len();
                a.get_mut(i).ok_or_else(|| {
                    change_err(
                        file,
                        path,
                        format!("index {i} in `{path}` out of range (len {n})"),
                    )
                })?
            }
            _ => {
                return Err(change_err(
                    file,
                    path,
                    format!("`{p}` in `{path}` is not a section"),
                ));
            }
        };
    }
    Ok((cur, (*last).to_owned()))
}

/// Applies dotted-path `changes` (in order) to scenario TOML `text` and returns the changed
/// TOML text (not validated: parse it with [`Scenario::parse`]). A new key may be added to an
/// existing table (optional fields); the parser rejects keys the schema does not know.
///
/// # Errors
/// [`SimError::Parse`] if `text` is not TOML, [`SimError::Change`] for a path through a
/// missing section, a non-index into an array or an out-of-range index.
pub fn apply_changes(
    text: &str,
    file: &str,
    changes: &[(String, toml::Value)],
) -> Result<String, SimError> {
    let mut root = parse_table(text, file)?;
    for (path, value) in changes {
        let (parent, key) = slot(&mut root, file, path)?;
        match parent {
            toml::Value::Table(t) => {
                t.insert(key, value.clone());
            }
            toml::Value::Array(a) => {
                let i: usize = key.parse().map_err(|_| {
                    change_err(file, path, format!("`{key}` in `{path}` must be an index"))
                })?;
                let n = a.len();
                *a.get_mut(i).ok_or_else(|| {
                    change_err(
                        file,
                        path,
                        format!("index {i} in `{path}` out of range (len {n})"),
                    )
                })? = value.clone();
            }
            _ => return Err(change_err(file, path, format!("`{path}` is not a field"))),
        }
    }
    toml::to_string(&root).map_err(|e| change_err(file, "", e.to_string()))
}

/// Parses a command-line value as a TOML value: `2.5`, `16`, `true`, `[1.0, 5.0, 3.0]`,
/// `"designed"`; anything else that is not TOML is taken as a bare string (`designed`).
#[must_use]
pub fn parse_value(s: &str) -> toml::Value {
    let s = s.trim();
    format!("v = {s}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(s.to_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(x: f64) -> toml::Value {
        toml::Value::Float(x)
    }

    #[test]
    fn changes_fields_array_elements_and_variants() {
        let src = ScenarioSource::load("fig5_4").unwrap();
        let (sc, _) = src
            .with_changes(&[
                ("controller.impedance.2".into(), f(7.0)),
                ("variant.1.speed_mm_s".into(), f(30.0)),
                ("seed".into(), toml::Value::Integer(7)), // optional key not in the file
                ("firmware.lm628_kp".into(), toml::Value::Integer(12)),
            ])
            .unwrap();
        assert_eq!(sc.variants[0].impedance, [1.0, 6.32, 7.0]);
        assert_eq!(sc.variants[1].speed_mm_s, 30.0);
        assert_eq!(sc.seed, 7);
        assert_eq!(sc.firmware.unwrap().lm628_kp, 12);
        // the unchanged rest parses identically
        let (same, _) = src.with_changes(&[]).unwrap();
        assert_eq!(same, src.parse().unwrap());
        assert_eq!(
            src.get("controller.impedance.1").unwrap(),
            Some(toml::Value::Float(6.32))
        );
    }

    #[test]
    fn bad_paths_and_values_are_typed_and_located() {
        let src = ScenarioSource::load("fig5_4").unwrap();
        let err = |p: &str, v: toml::Value| src.with_changes(&[(p.into(), v)]).unwrap_err();
        match err("nowhere.zeta", f(1.0)) {
            SimError::Change { file, path, reason } => {
                assert_eq!(file, "scenarios/fig5_4.toml");
                assert_eq!(path, "nowhere.zeta");
                assert!(reason.contains("no section `nowhere`"), "{reason}");
            }
            e => panic!("{e}"),
        }
        assert!(matches!(
            err("variant.9.speed_mm_s", f(1.0)),
            SimError::Change { reason, .. } if reason.contains("out of range (len 2)")
        ));
        assert!(matches!(
            err("variant.x.speed_mm_s", f(1.0)),
            SimError::Change { reason, .. } if reason.contains("must be an index")
        ));
        // an unknown key is rejected by the schema, naming it
        let e = err("surface.colour", toml::Value::String("red".into()));
        assert!(
            matches!(&e, SimError::Parse { message, .. } if message.contains("colour")),
            "{e}"
        );
        // a bad value: field, value and unit
        match err("surface.stiffness_n_per_mm", f(-5.0)) {
            SimError::Invalid {
                file,
                field,
                value,
                unit,
                ..
            } => {
                assert_eq!(file, "scenarios/fig5_4.toml (modified)");
                assert_eq!(field, "surface.stiffness_n_per_mm");
                assert_eq!(value, "-5");
                assert_eq!(unit, "N/mm");
            }
            e => panic!("{e}"),
        }
        // a string where a number belongs
        let e = err("controller.zeta", toml::Value::String("fast".into()));
        assert!(matches!(&e, SimError::Parse { .. }), "{e}");
    }

    #[test]
    fn command_line_values() {
        assert_eq!(parse_value("2.5"), f(2.5));
        assert_eq!(parse_value(" 16 "), toml::Value::Integer(16));
        assert_eq!(parse_value("true"), toml::Value::Boolean(true));
        assert_eq!(
            parse_value("designed"),
            toml::Value::String("designed".into())
        );
        assert_eq!(
            parse_value("[1.0, 5.0]"),
            toml::Value::Array(vec![f(1.0), f(5.0)])
        );
    }
}
