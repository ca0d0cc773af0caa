//! The atomic output folder of a run ([`super::run_to_dir`]): everything is written into a
//! partial folder beside the target, `.<name>.partial-<pid>`, which replaces the target only
//! once every file is complete ([`Staging::commit`]: the old folder renamed aside to
//! `.<name>.old-<pid>`, the new one renamed in, the old one removed). So under the final
//! names there is never a stale file of an earlier run, nor a file cut short by a failure, a
//! kill or a full disk.
//!
//! - An error before the commit removes the partial folder ([`Drop`]); the target is as it was.
//! - A killed process leaves its partial folder; the next run into the same target removes
//!   it (the leftovers of processes that no longer run: `/proc/<pid>` is gone), and puts back
//!   an old folder that a kill caught between the two renames.
//! - The target must be a folder of run outputs (or absent, or empty): a folder holding
//!   anything else (`--out ~`) is refused, never replaced ([`is_run_output`]).

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use crate::error::SimError;

/// A run's partial output folder; removed on drop unless committed.
#[derive(Debug)]
pub(super) struct Staging {
    target: PathBuf,
    partial: PathBuf,
    committed: bool,
}

fn out_err(path: &Path, message: impl std::fmt::Display) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// Whether `name` is a file a run (or a what-if replay of it) writes into its folder:
/// `metrics.json`, `run.mcap`, `trace_*.csv`, `axes_*.csv`, `*.png`, `what_if.*`.
#[must_use]
pub fn is_run_output(name: &str) -> bool {
    name == "metrics.json"
        || name == "run.mcap"
        || ((name.starts_with("trace_") || name.starts_with("axes_")) && name.ends_with(".csv"))
        || name.ends_with(".png")
        || name.starts_with("what_if.")
}

/// `(parent, name)` of the target folder; the name must be a plain folder name.
fn split(target: &Path) -> Result<(PathBuf, String), SimError> {
    let name = target
        .file_name()
        .and_then(OsStr::to_str)
        .filter(|n| !n.is_empty())
        .ok_or_else(|| {
            out_err(
                target,
                "the output folder must end in a folder name (not `.`, `..` or `/`)",
            )
        })?;
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name.to_owned()))
}

/// Checks that the nearest existing ancestor of `parent` is a folder (not a file).
fn check_parent(parent: &Path) -> Result<(), SimError> {
    for a in parent.ancestors() {
        if let Ok(m) = std::fs::metadata(a) {
            if m.is_dir() {
                return Ok(());
            }
            return Err(out_err(
                a,
                "is a file, not a folder: the output folder cannot be created in it",
            ));
        }
    }
    Ok(())
}

/// Checks that `target` may be replaced: absent, or a real folder holding only run outputs.
fn check_target(target: &Path) -> Result<(), SimError> {
    let Ok(meta) = std::fs::symlink_metadata(target) else {
        return Ok(());
    };
    if meta.file_type().is_symlink() {
        return Err(out_err(
            target,
            "is a symbolic link; name the folder itself (the run replaces its output folder)",
        ));
    }
    if !meta.is_dir() {
        return Err(out_err(target, "exists and is not a folder"));
    }
    let entries = std::fs::read_dir(target).map_err(|e| out_err(target, e))?;
    for e in entries {
        let e = e.map_err(|e| out_err(target, e))?;
        let name = e.file_name();
        let ok =
            name.to_str().is_some_and(is_run_output) && e.file_type().is_ok_and(|t| t.is_file());
        if !ok {
            return Err(out_err(
                target,
                format!(
                    "holds `{}`, which is not an output of a run: the run replaces its whole output folder, so choose a new or empty folder (or one a run wrote)",
                    name.to_string_lossy()
                ),
            ));
        }
    }
    Ok(())
}

/// Checks, before a run starts, that `target` can be its output folder: a plain folder name,
/// absent, empty or holding only run outputs ([`is_run_output`]).
///
/// # Errors
/// [`SimError::Output`] saying what is wrong with `target`.
pub fn check_output_folder(target: &Path) -> Result<(), SimError> {
    let (parent, _) = split(target)?;
    check_parent(&parent)?;
    check_target(target)
}

/// The pid of a leftover `.<name>.<kind>-<pid>` entry, if `file` is one.
fn leftover_pid(file: &str, name: &str, kind: &str) -> Option<u32> {
    file.strip_prefix(&format!(".{name}.{kind}-"))?.parse().ok()
}

/// Removes the partial folders of `name` left by processes that no longer run; puts back an
/// old folder a kill caught between the two renames of a commit (if the target is missing).
fn clean_leftovers(parent: &Path, name: &str, target: &Path) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    let alive = |pid: u32| Path::new("/proc").join(pid.to_string()).exists();
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(file) = file.to_str() else { continue };
        if let Some(pid) = leftover_pid(file, name, "partial")
            && !alive(pid)
        {
            let _ = std::fs::remove_dir_all(e.path());
        } else if let Some(pid) = leftover_pid(file, name, "old")
            && !alive(pid)
        {
            if std::fs::symlink_metadata(target).is_err() {
                let _ = std::fs::rename(e.path(), target);
            } else {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
    }
}

impl Staging {
    /// Checks `target`, cleans the leftovers of killed runs beside it and creates the partial
    /// folder (and the target's parent folders).
    ///
    /// # Errors
    /// [`SimError::Output`] if `target` is not a plain folder name, is a file, a symbolic
    /// link or a folder holding other files than run outputs, or a folder cannot be created.
    pub(super) fn begin(target: &Path) -> Result<Self, SimError> {
        let (parent, name) = split(target)?;
        check_parent(&parent)?;
        std::fs::create_dir_all(&parent).map_err(|e| out_err(&parent, e))?;
        clean_leftovers(&parent, &name, target);
        check_target(target)?;
        let partial = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if partial.exists() {
            std::fs::remove_dir_all(&partial).map_err(|e| out_err(&partial, e))?;
        }
        std::fs::create_dir(&partial).map_err(|e| out_err(&partial, e))?;
        Ok(Self {
            target: target.to_path_buf(),
            partial,
            committed: false,
        })
    }

    /// The partial folder to write into.
    pub(super) fn path(&self) -> &Path {
        &self.partial
    }

    /// Replaces the target with the partial folder: the old folder aside, the new one in,
    /// the old one removed.
    ///
    /// # Errors
    /// [`SimError::Output`] if a rename fails (the old folder is then put back).
    pub(super) fn commit(mut self) -> Result<(), SimError> {
        let (parent, name) = split(&self.target)?;
        let old = parent.join(format!(".{name}.old-{}", std::process::id()));
        let had_old = std::fs::symlink_metadata(&self.target).is_ok();
        if had_old {
            if old.exists() {
                std::fs::remove_dir_all(&old).map_err(|e| out_err(&old, e))?;
            }
            std::fs::rename(&self.target, &old).map_err(|e| out_err(&self.target, e))?;
        }
        if let Err(e) = std::fs::rename(&self.partial, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(out_err(&self.target, e));
        }
        self.committed = true;
        if had_old {
            std::fs::remove_dir_all(&old).map_err(|e| out_err(&old, e))?;
        }
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.partial);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_outputs_are_recognised() {
        for n in [
            "metrics.json",
            "run.mcap",
            "trace_0_run.csv",
            "axes_1_x.csv",
            "force.png",
            "what_if.md",
        ] {
            assert!(is_run_output(n), "{n}");
        }
        for n in ["notes.txt", "trace.txt", ".bashrc", "data.csv"] {
            assert!(!is_run_output(n), "{n}");
        }
    }

    #[test]
    fn a_folder_with_other_files_or_a_bad_name_is_refused() {
        let d = std::env::temp_dir().join(format!("sim-staging-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("home")).unwrap();
        std::fs::write(d.join("home/notes.txt"), "mine").unwrap();
        let e = Staging::begin(&d.join("home")).unwrap_err().to_string();
        assert!(
            e.contains("notes.txt") && e.contains("not an output"),
            "{e}"
        );
        assert!(d.join("home/notes.txt").exists());
        let e = Staging::begin(Path::new("..")).unwrap_err().to_string();
        assert!(e.contains("folder name"), "{e}");
        // a partial folder is removed when dropped uncommitted
        let s = Staging::begin(&d.join("new")).unwrap();
        let p = s.path().to_path_buf();
        assert!(p.is_dir());
        drop(s);
        assert!(!p.exists() && !d.join("new").exists());
        std::fs::remove_dir_all(&d).ok();
    }
}
