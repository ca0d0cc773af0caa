//! ARX identification of a joint's position or velocity loop (`sim identify`), as the thesis
//! identified its joint model (§4: "position + velocity regulator + motor, identified").
//!
//! Model (sample period `Ts`, delay `nk ≥ 0` samples):
//!
//! ```text
//! y[t] + a1 y[t−1] + … + a_na y[t−na] = b1 u[t−nk] + … + b_nb u[t−nk−nb+1] + e[t]
//! ```
//!
//! [`estimate`] forms the regressor matrix `Φ` (one row per `t ≥ max(na, nk + nb − 1)`:
//! `[−y[t−1] … −y[t−na], u[t−nk] … u[t−nk−nb+1]]`) and solves `min ‖Φ θ − y‖₂` with faer's
//! column-pivoted QR (`col_piv_qr().solve_lstsq`). Before solving it checks the conditioning
//! of the column-normalised `Φ` from its singular values: a zero column (no excitation) or a
//! condition number above [`MAX_CONDITION`] is a typed [`IdentifyError`], never a NaN model.
//!
//! [`identify`] splits the record into an estimation part and a validation part (the last
//! `validation_fraction`), estimates on the first and reports the **simulated** (not one-step
//! ahead) NRMSE fit `100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖)` % on the second: the model runs on the
//! measured input only, started from the measured outputs just before the validation part.
//!
//! [`ArxModel`] gives the poles (eigenvalues of the companion matrix of `A(z)`, faer), the DC
//! gain `B(1)/A(1)`, and per pole the equivalent continuous mode `s = ln(z)/Ts`: a time
//! constant `τ = −1/s` for a real pole in (0, 1), natural frequency and damping for a complex
//! pair.
//!
//! Data come from a CSV log ([`read_csv`]: `time_s, input, output` columns, uniform sampling;
//! errors name file, line and column) or from the twin ([`excite_twin`]): a step sequence or a
//! chirp into one LM628 of the emulated PC in position or velocity mode, through the power
//! stage, motor, transmission and resolver → encoder counts, sampled every `sample_s`.
//!
//! | file | what |
//! |---|---|
//! | `arx.rs` | [`ArxOrders`], [`ArxModel`] (poles, DC gain, simulation), [`estimate`], [`nrmse_fit_percent`] |
//! | `identification.rs` | [`identify`] → [`Identification`] (its JSON and summary) |
//! | `data.rs` | [`IoData`], [`read_csv`], [`write_csv`] |
//! | `experiment.rs` | [`Excitation`], [`excite_twin`]: the twin experiment |
//! | `plot.rs` | [`plot_comparison`] (`identify.png`) |
//! | `error.rs` | [`IdentifyError`] |
//!
//! The command line is `crate::cli` (`sim identify`).

use std::path::{Path, PathBuf};

use crate::error::SimError;

mod arx;
mod data;
mod error;
mod experiment;
mod identification;
mod plot;

pub use arx::{ArxModel, ArxOrders, Estimate, MAX_CONDITION, Pole, estimate, nrmse_fit_percent};
pub use data::{IoData, read_csv, write_csv};
pub use error::IdentifyError;
pub use experiment::{Excitation, LoopMode, Signal, excite_twin};
pub use identification::{Identification, ModelJson, identify};
pub use plot::plot_comparison;

/// Writes `identify.json` and `identify.png` (and `data.csv`, the record) into `dir`.
///
/// # Errors
/// [`SimError::Output`].
pub fn write_outputs(
    data: &IoData,
    id: &Identification,
    dir: &Path,
) -> Result<Vec<PathBuf>, SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::Output {
        path: dir.to_owned(),
        message: e.to_string(),
    })?;
    let json = dir.join("identify.json");
    let text = serde_json::to_string_pretty(&id.json(data)).map_err(|e| SimError::Output {
        path: json.clone(),
        message: e.to_string(),
    })?;
    std::fs::write(&json, text).map_err(|e| SimError::Output {
        path: json.clone(),
        message: e.to_string(),
    })?;
    let csv = dir.join("data.csv");
    write_csv(data, &csv)?;
    let png = dir.join("identify.png");
    plot_comparison(data, id, &png)?;
    Ok(vec![json, csv, png])
}
