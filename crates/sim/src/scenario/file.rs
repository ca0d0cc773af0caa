//! Reading a scenario (or sweep spec) file: only a regular file below
//! [`MAX_SCENARIO_BYTES`] is read. A FIFO would block the open forever, `/dev/zero` would be
//! read until memory runs out, a folder is no scenario: each is refused with a message.

use std::io::Read;
use std::path::Path;

use crate::error::SimError;

/// The largest scenario or sweep-spec file read, bytes (the built-ins are ~2 kB).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

fn io_err(path: &Path, kind: std::io::ErrorKind, msg: String) -> SimError {
    SimError::Io {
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
    let io = |source| SimError::Io {
        path: path.to_path_buf(),
        source,
    };
    // stat first: opening a FIFO would block until a writer comes
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(io_err(
            path,
            std::io::ErrorKind::InvalidInput,
            "not a regular file (a folder, FIFO or device); give a scenario TOML file".into(),
        ));
    }
    let too_large = || {
        io_err(
            path,
            std::io::ErrorKind::InvalidData,
            format!("larger than the limit of {MAX_SCENARIO_BYTES} bytes for a scenario file"),
        )
    };
    if meta.len() > MAX_SCENARIO_BYTES {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(io)?
        .take(MAX_SCENARIO_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_SCENARIO_BYTES {
        return Err(too_large());
    }
    String::from_utf8(bytes).map_err(|e| {
        io_err(
            path,
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })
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
