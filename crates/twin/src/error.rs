//! The error type of the twin (host side: `thiserror`).
//!
//! Its variants and texts are the simulator's (`sim::TwinError` has the same three and converts
//! from this one variant for variant, so a message reads the same whichever layer reports it).

/// Everything that can go wrong building or advancing the twin.
#[derive(Debug, thiserror::Error)]
pub enum TwinError {
    /// The robot file is invalid.
    #[error("robot file {origin}: {reason}")]
    Robot {
        /// File name.
        origin: String,
        /// Why.
        reason: String,
    },
    /// A core crate rejected a configuration (tick sizes, resolver, LM628 driver).
    #[error("configuration rejected by {component}: {message}")]
    Config {
        /// Which crate or component.
        component: &'static str,
        /// Its error message.
        message: String,
    },
    /// The simulation left the valid range (e.g. the arm left its kinematic ranges).
    #[error("simulation failed at t = {t_s:.4} s: {message}")]
    Diverged {
        /// Simulated time, s.
        t_s: f64,
        /// What happened.
        message: String,
    },
}
