//! Reading a scenario (or sweep spec) file: only a regular file below
//! [`MAX_SCENARIO_BYTES`] is read. A FIFO would block the open forever, `/dev/zero` would be
//! read until memory runs out, a folder is no scenario: each is refused with a message.

use std::io::Read;
use std::path::Path;

use crate::error::SimError;

/// The largest scenario or sweep-spec file read, bytes (the built-ins are ~2 kB).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// The largest recording (`run.mcap`) `sim replay` reads, bytes.
pub const MAX_RECORDING_BYTES: u64 = 4 << 30;

fn io_err(what: &'static str, path: &Path, kind: std::io::ErrorKind, msg: String) -> SimError {
    SimError::Io {
        what,
        path: path.to_path_buf(),
        source: std::io::Error::new(kind, msg),
    }
}

/// The text of the regular file `path` (at most [`MAX_SCENARIO_BYTES`], UTF-8).
///
/// # Errors
/// [`SimError::Io`]: missing, not a regular file (FIFO, device, folder), too large, not
/// UTF-8, or unreadable.
pub fn read_scenario_file(path: &Path) -> Result<String, SimError> {
    read_text_file(path, "scenario", MAX_SCENARIO_BYTES)
}

/// The text of the regular file `path`, a `what` (named in the error: "scenario", "bus trace",
/// …) of at most `max_bytes`, UTF-8.
///
/// # Errors
/// As [`read_bounded_file`]; not UTF-8.
pub fn read_text_file(path: &Path, what: &'static str, max_bytes: u64) -> Result<String, SimError> {
    let bytes = read_bounded_file(path, what, max_bytes)?;
    String::from_utf8(bytes).map_err(|e| {
        io_err(
            what,
            path,
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })
}

/// The bytes of the regular file `path`, a `what` of at most `max_bytes`. It is checked with
/// `stat` before it is opened, so a FIFO is refused instead of blocking forever, and a device
/// such as `/dev/zero` is never read.
///
/// # Errors
/// [`SimError::Io`] naming `what`: missing, not a regular file, larger than `max_bytes`, or
/// unreadable.
pub fn read_bounded_file(
    path: &Path,
    what: &'static str,
    max_bytes: u64,
) -> Result<Vec<u8>, SimError> {
    let io = |source| SimError::Io {
        what,
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(io_err(
            what,
            path,
            std::io::ErrorKind::InvalidInput,
            format!("not a regular file (a folder, FIFO or device); give a {what} file"),
        ));
    }
    let too_large = || {
        io_err(
            what,
            path,
            std::io::ErrorKind::InvalidData,
            format!("larger than the limit of {max_bytes} bytes for a {what} file"),
        )
    };
    if meta.len() > max_bytes {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(io)?
        .take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large());
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_small_regular_files_are_read() {
        let dir = std::env::temp_dir().join(format!("sim-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = read_scenario_file(&dir).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
        let big = dir.join("big.toml");
        std::fs::write(&big, vec![b'#'; (MAX_SCENARIO_BYTES + 1) as usize]).unwrap();
        let e = read_scenario_file(&big).unwrap_err().to_string();
        assert!(e.contains("larger than the limit"), "{e}");
        let ok = dir.join("ok.toml");
        std::fs::write(&ok, "title = \"x\"").unwrap();
        assert_eq!(read_scenario_file(&ok).unwrap(), "title = \"x\"");
        #[cfg(unix)]
        {
            let e = read_scenario_file(Path::new("/dev/zero"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("not a regular file"), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
