//! The campaign table: one row per fault, as markdown (`faults.md`, printed) and CSV.

use super::outcome::FaultOutcome;

fn fmt_opt<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map_or_else(|| "—".to_owned(), |v| v.to_string())
}

/// The campaign table as markdown.
#[must_use]
pub fn report_markdown(outcomes: &[FaultOutcome], dt_s: f64) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "| fault | injected at s | detected at s | latency cycles | detected | expected | reaction | recorded | data lost before fault | max abs DAC V | after reaction V | energised after V | NaN | pass |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for o in outcomes {
        let _ = writeln!(
            s,
            "| {} | {:.4} | {} | {} | {} | {} | {} | {}/{} cycles{}{}{} | {} | {:.3} | {:.3} | {:.3} | {} | {} |",
            o.spec.injection.name(),
            o.injected_at_s,
            fmt_opt(o.detected_cycle.map(|c| format!("{:.4}", c as f64 * dt_s))),
            fmt_opt(o.latency_cycles()),
            o.rejection
                .clone()
                .map_or_else(|| o.detected_names(), |r| format!("rejected: {r}")),
            o.expected.text(),
            o.reaction_text(),
            o.recorded_cycles,
            o.cycles_total,
            if o.injection_logged {
                ", injection logged"
            } else {
                ""
            },
            if o.fault_logged { ", fault logged" } else { "" },
            if o.command_recorded && o.command_logged {
                ", command + log"
            } else {
                ""
            },
            if o.all_cycles_before_fault_recorded {
                "no"
            } else {
                "YES"
            },
            o.max_abs_dac_v,
            o.max_abs_dac_after_reaction_v,
            o.max_abs_energised_dac_after_v,
            if o.any_nan { "YES" } else { "no" },
            if o.pass {
                "yes".to_owned()
            } else {
                format!("NO: {}", o.notes)
            },
        );
    }
    s
}

/// The campaign table as CSV.
#[must_use]
pub fn report_csv(outcomes: &[FaultOutcome], dt_s: f64) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "fault,injected_at_s,detected_at_s,latency_cycles,detected,expected,reaction,recorded_cycles,cycles_total,injection_logged,fault_logged,data_lost_before_fault,max_abs_dac_v,max_abs_dac_after_reaction_v,max_abs_energised_dac_after_v,power_off_latency_cycles,command_recorded,any_nan,recording_error,pass,notes\n",
    );
    let q = |x: &str| format!("\"{}\"", x.replace('"', "'"));
    for o in outcomes {
        let _ = writeln!(
            s,
            "{},{:.6},{},{},{},{},{},{},{},{},{},{},{:.6},{:.6},{:.6},{},{},{},{},{},{}",
            o.spec.injection.name(),
            o.injected_at_s,
            o.detected_cycle
                .map_or(String::new(), |c| format!("{:.6}", c as f64 * dt_s)),
            o.latency_cycles().map_or(String::new(), |l| l.to_string()),
            q(&o.rejection.clone().unwrap_or_else(|| o.detected_names())),
            q(&o.expected.text()),
            q(&o.reaction_text()),
            o.recorded_cycles,
            o.cycles_total,
            o.injection_logged,
            o.fault_logged,
            !o.all_cycles_before_fault_recorded,
            o.max_abs_dac_v,
            o.max_abs_dac_after_reaction_v,
            o.max_abs_energised_dac_after_v,
            o.power_off_latency_cycles
                .map_or(String::new(), |l| l.to_string()),
            o.command_recorded && o.command_logged,
            o.any_nan,
            q(o.recording_error.as_deref().unwrap_or("")),
            o.pass,
            q(&o.notes),
        );
    }
    s
}
