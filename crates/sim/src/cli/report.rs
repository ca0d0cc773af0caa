//! `sim report`: the command-line front of [`crate::studies::report`].

use crate::error::SimError;

/// Runs `sim report`.
pub(super) fn report(root: &std::path::Path, check: bool) -> Result<(), (SimError, u8)> {
    let jobs = std::thread::available_parallelism().map_or(1, usize::from);
    let t0 = std::time::Instant::now();
    let runs = crate::studies::report::run_all(jobs).map_err(|e| (e, 1))?;
    let md_path = root.join("REPRODUCTION.md");
    if check {
        let fresh = crate::studies::report::markdown(&runs);
        let old = std::fs::read_to_string(&md_path).unwrap_or_default();
        if old != fresh {
            return Err((
                SimError::Output {
                    path: md_path,
                    message: "stale: regenerate with `sim report`".into(),
                },
                1,
            ));
        }
        println!("{} is up to date", md_path.display());
        return Ok(());
    }
    let files = crate::studies::report::write(&runs, root).map_err(|e| (e, 1))?;
    println!(
        "sim report: {} scenarios in {:.2} s; wrote {} files ({})",
        runs.len(),
        t0.elapsed().as_secs_f64(),
        files.len(),
        md_path.display()
    );
    Ok(())
}
