//! PNG plots in the spirit of the thesis figures (plotters, bitmap backend, DejaVu Sans shipped
//! in `assets/`): the shared style (font, width, palette, used by the studies' plots too), and
//! [`draw_all`] for a run's `plots`.
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | [`draw_all`] (file names) |
//! | `style.rs` | the font, the width, the palette |
//! | `figures.rs` | one function per [`Plot`] kind |
//! | `panel.rs` | the panels they are made of |
//!
//! A new plot: a [`Plot`] variant (scenario `plots`), its function in `figures.rs`, its file
//! name in [`draw_all`].

use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::experiments::RunResult;
use crate::scenario::Plot;

mod figures;
mod panel;
mod style;

pub use figures::{FORCE_1DOF_LABEL, POSITION_1DOF_LABEL, Z_PRESSING_NEGATIVE};
pub(crate) use style::{W, color, register_font};

/// Draws the scenario's plots into `dir`; returns the files.
///
/// # Errors
/// [`SimError::Output`] if drawing or encoding fails.
pub fn draw_all(run: &RunResult, dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    let mut files = Vec::new();
    for &p in &run.scenario.plots {
        let name = match p {
            Plot::Force => "force.png",
            Plot::Position => "position.png",
            Plot::Adaptive => "adaptive.png",
            Plot::Error => "error.png",
            Plot::Force3 => "force_xyz.png",
            Plot::Position3 => "position_xyz.png",
            Plot::PathXy => "path_xy.png",
        };
        let path = dir.join(name);
        figures::draw(run, p, &path).map_err(|message| SimError::Output {
            path: path.clone(),
            message,
        })?;
        files.push(path);
    }
    Ok(files)
}
