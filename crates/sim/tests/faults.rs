//! The fault campaign as tests: one assertion set per fault kind (detection, reaction,
//! record) on clones of one fig5_8 state (the circle running on the tilted table).
//! Each test runs ≈ 1 s simulated after the injection; the base state is built once per
//! test process.

use std::path::PathBuf;
use std::sync::OnceLock;

use firmware::{FaultKind, Mode, Reaction};
use sim::scenario::Scenario;
use sim::scenario::faults::{Expected, Injection};
use sim::studies::faults::{
    Base, CAMPAIGN_FAULT_S, CAMPAIGN_POST_S, FaultOutcome, RunOptions, STUCK_CYCLES, campaign,
    run_faults,
};

fn base() -> &'static Base {
    static B: OnceLock<Base> = OnceLock::new();
    B.get_or_init(|| {
        let sc = Scenario::load("fig5_8").unwrap();
        Base::new(&sc, 1, CAMPAIGN_FAULT_S).unwrap()
    })
}

fn tmp(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    std::env::temp_dir().join(format!("sim-faults-{name}-{}-{nanos}", std::process::id()))
}

/// Runs the campaign's spec of `kind` and checks what every kind must satisfy: no NaN,
/// every cycle before the fault in the MCAP, the injection logged, the specified outcome.
fn run(kind: &str) -> FaultOutcome {
    let spec = campaign()
        .into_iter()
        .find(|s| s.injection.name() == kind)
        .unwrap();
    let dir = tmp(kind);
    let opts = RunOptions {
        post_s: CAMPAIGN_POST_S,
        monitor_exe: Some(PathBuf::from(env!("CARGO_BIN_EXE_sim"))),
    };
    let mut out = run_faults(base(), &[spec], &dir, &opts).unwrap();
    let o = out.pop().unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let b = base();
    assert_eq!(o.injected_cycle, b.history().len(), "{kind}");
    assert!(!o.any_nan, "{kind}: NaN");
    assert!(
        o.max_abs_dac_v.is_finite() && o.max_abs_dac_v <= 10.0,
        "{kind}"
    );
    assert!(
        o.all_cycles_before_fault_recorded,
        "{kind}: data lost: {o:?}"
    );
    assert!(o.injection_logged, "{kind}: injection not logged");
    assert!(o.pass, "{kind}: {}\n{o:?}", o.notes);
    o
}

/// A firmware fault: detected as `kind` within `max_latency` cycles, its reaction applied,
/// logged in the fault log (with `value`) and the MCAP, the mode latched in Fault.
fn firmware_fault(o: &FaultOutcome, kind: FaultKind, max_latency: usize, value: Option<f64>) {
    assert_eq!(o.expected, Expected::Fault(kind));
    let lat = o.latency_cycles().unwrap();
    assert!(lat <= max_latency, "latency {lat}");
    assert!(o.detected_bits & kind.bit() != 0, "{}", o.detected_names());
    assert!(o.reaction.unwrap() >= kind.reaction());
    let e = o.fault_log.iter().find(|e| e.1 == kind).unwrap();
    assert_eq!(
        e.0 as usize,
        o.detected_cycle.unwrap(),
        "logged in the detection cycle"
    );
    assert_eq!(e.3, kind.reaction());
    if let Some(v) = value {
        assert_eq!(e.2, v);
    }
    assert!(o.fault_logged);
    assert_eq!(o.final_mode, Mode::Fault.code());
    if kind.reaction() == Reaction::MotorOff {
        assert!(o.motors_off_after);
    }
    // abrupt stop / motor off: the servo-power enable drops in the detecting cycle, so every
    // power stage is de-energised at the next cycle and nothing drives a motor any more
    if o.reaction.unwrap() >= Reaction::AbruptStop {
        assert_eq!(o.power_off_latency_cycles, Some(1), "{kind}: {o:?}");
        assert_eq!(o.max_abs_energised_dac_after_v, 0.0, "{kind}");
    } else {
        assert_eq!(
            o.power_off_latency_cycles, None,
            "{kind}: a smooth stop keeps the power"
        );
    }
}

fn continued(o: &FaultOutcome) {
    assert_eq!(o.final_mode, Mode::Force3Axis.code(), "{o:?}");
    assert!(o.fault_log.is_empty(), "{:?}", o.fault_log);
    assert_eq!(o.recorded_cycles, o.cycles_total);
}

#[test]
fn sensor_nan_reads_as_an_open_input_and_stops_abruptly() {
    // the emulated card refuses a non-finite voltage: no A/D code can carry NaN
    let mut bus = hal_isreg::XtBus::with_defaults();
    assert!(bus.adc_mut().set_input_v(2, f64::NAN).is_err());
    let o = run("sensor_nan");
    firmware_fault(&o, FaultKind::SensorSaturated, 0, Some(2.0));
    // the servo power is off one cycle later: the chips' DACs (abrupt stop, holding the
    // position the coasting motor leaves) drive nothing
    assert!(o.max_abs_dac_after_reaction_v <= 10.0);
    assert_eq!(o.max_abs_energised_dac_after_v, 0.0);
}

#[test]
fn a_force_spike_beyond_the_limit_is_a_protective_stop() {
    let o = run("sensor_spike");
    firmware_fault(&o, FaultKind::ForceLimit, 0, None);
    let e = o
        .fault_log
        .iter()
        .find(|e| e.1 == FaultKind::ForceLimit)
        .unwrap();
    assert!(
        e.2 < -150.0,
        "pressing force beyond the 150 N limit: {}",
        e.2
    );
}

#[test]
fn a_saturated_channel_stops_abruptly() {
    firmware_fault(
        &run("sensor_saturation"),
        FaultKind::SensorSaturated,
        0,
        Some(2.0),
    );
}

#[test]
fn a_stuck_sensor_is_found_after_the_stuck_window() {
    let o = run("sensor_stuck");
    firmware_fault(&o, FaultKind::SensorStuck, STUCK_CYCLES as usize, None);
    assert_eq!(o.latency_cycles(), Some(STUCK_CYCLES as usize));
}

#[test]
fn a_hung_ad_converter_times_out_in_the_same_cycle() {
    firmware_fault(
        &run("adc_busy_stuck"),
        FaultKind::SensorTimeout,
        0,
        Some(-1.0),
    );
}

#[test]
fn a_bias_drift_is_not_a_fault_and_the_run_continues() {
    let o = run("sensor_bias_drift");
    assert_eq!(o.expected, Expected::Continue);
    continued(&o);
}

#[test]
fn resolver_faults_trip_the_loss_of_track_line_and_switch_the_motors_off() {
    for kind in [
        "resolver_signal_loss",
        "resolver_excitation_loss",
        "resolver_amplitude_mismatch",
    ] {
        let o = run(kind);
        // the loss of track builds up with the motor's motion: a few cycles at most here
        firmware_fault(&o, FaultKind::LossOfTrack, 10, Some(1.0));
        assert_eq!(
            o.max_abs_dac_after_reaction_v, 0.0,
            "{kind}: DACs at zero code"
        );
    }
}

#[test]
fn lost_edges_beyond_the_error_threshold_are_an_lm628_position_error() {
    let o = run("encoder_lost_edges");
    firmware_fault(&o, FaultKind::PositionError, 1, Some(1.0));
    assert_eq!(o.max_abs_dac_after_reaction_v, 0.0);
}

#[test]
fn a_few_duplicated_edges_go_unnoticed() {
    let o = run("encoder_duplicated_edges");
    assert!(matches!(
        o.spec.injection,
        Injection::EncoderDuplicatedEdges { edges: 40, .. }
    ));
    continued(&o);
}

#[test]
fn a_blocked_joint_ends_in_an_excessive_position_error() {
    let o = run("joint_blocked");
    let lat = o.latency_cycles().unwrap();
    assert!(lat > 1, "the following error needs time to build up: {lat}");
    firmware_fault(&o, FaultKind::PositionError, 120, Some(1.0));
    assert_eq!(o.max_abs_dac_after_reaction_v, 0.0);
}

#[test]
fn an_lm628_command_error_stops_abruptly_in_the_same_cycle() {
    firmware_fault(
        &run("lm628_command_error"),
        FaultKind::CommandError,
        0,
        Some(1.0),
    );
}

#[test]
fn an_lm628_reset_mid_run_is_caught_in_the_same_cycle() {
    let o = run("lm628_reset");
    assert_eq!(o.latency_cycles(), Some(0));
    assert!(o.motors_off_after);
    // the garbage position read during the reset trips first (abrupt stop), the chip's
    // motor-off status escalates to motor off in the next cycle
    let first = o.fault_log.first().unwrap();
    assert_eq!(
        (first.0 as usize, first.3),
        (o.injected_cycle, Reaction::AbruptStop)
    );
    let off = o
        .fault_log
        .iter()
        .find(|e| e.1 == FaultKind::UnexpectedMotorOff)
        .unwrap();
    assert_eq!(
        (off.0 as usize, off.2, off.3),
        (o.injected_cycle + 1, 1.0, Reaction::MotorOff)
    );
    assert_eq!(o.max_abs_dac_after_reaction_v, 0.0);
}

#[test]
fn a_hung_lm628_times_out_and_the_others_are_switched_off() {
    let o = run("lm628_busy_stuck");
    firmware_fault(&o, FaultKind::BusTimeout, 0, Some(0.0));
    // the hung chip cannot take the motor-off command: its DAC keeps its last output
    // (bounded by what it was; docs/errata/firmware.md §14) …
    assert!(o.max_abs_dac_after_reaction_v > 0.0, "{o:?}");
    assert!(o.max_abs_dac_after_reaction_v <= o.max_abs_dac_v);
    // … but the servo-power enable does not go through the chip: every stage is off one
    // cycle after the detection, so that DAC drives nothing
    assert_eq!(o.power_off_latency_cycles, Some(1));
    assert_eq!(o.max_abs_energised_dac_after_v, 0.0);
    assert!(
        o.reaction_text().contains("servo power off +1"),
        "{}",
        o.reaction_text()
    );
}

#[test]
fn a_cycle_overrun_is_a_smooth_stop() {
    firmware_fault(&run("cycle_overrun"), FaultKind::CycleOverrun, 0, None);
}

#[test]
fn bad_setpoints_from_the_command_api_are_rejected_with_a_reason() {
    // through the command service's `handle`: its rejection text, and the request recorded
    // in /irb6/v0/commands (accepted = false, the same reason) + a foxglove.Log line
    let o = run("setpoint_nan");
    assert_eq!(
        o.rejection.as_deref(),
        Some("`fr_z_n` = NaN is not finite"),
        "{o:?}"
    );
    assert!(o.command_recorded && o.command_logged, "{o:?}");
    continued(&o);
    let o = run("setpoint_out_of_range");
    assert_eq!(
        o.rejection.as_deref(),
        Some("`fr_z_n` = -1000 is outside [-150, 150]")
    );
    assert!(o.command_recorded && o.command_logged, "{o:?}");
    continued(&o);
}

#[test]
fn sliding_off_the_table_edge_is_a_detected_contact_loss() {
    let o = run("surface_edge");
    // the Butterworth-filtered force decays first, then the 30-cycle window
    firmware_fault(&o, FaultKind::ContactLost, 60, None);
    assert!(o.latency_cycles().unwrap() >= sim::studies::faults::CONTACT_LOSS_CYCLES as usize);
    assert!(o.contact_lost_logged || o.fault_logged);
}

#[test]
fn a_sudden_stiffness_change_is_absorbed() {
    continued(&run("stiffness_change"));
}

#[test]
fn a_full_disk_stops_the_recording_not_the_robot() {
    for (kind, text) in [
        ("recording_disk_full", "No space left"),
        ("recording_write_error", "Input/output error"),
    ] {
        let o = run(kind);
        assert!(
            o.recording_error.as_deref().unwrap().contains(text),
            "{o:?}"
        );
        assert_eq!(o.final_mode, Mode::Force3Axis.code());
        // everything before the fault is readable, nothing after it
        assert!(o.recorded_cycles >= o.injected_cycle && o.recorded_cycles < o.cycles_total);
    }
}

#[test]
fn a_killed_subscriber_does_not_disturb_the_run() {
    continued(&run("subscriber_killed"));
}

#[test]
fn every_kind_is_in_the_campaign_once() {
    let c = campaign();
    assert_eq!(c.len(), sim::scenario::faults::KINDS.len());
    for (k, _) in sim::scenario::faults::KINDS {
        assert_eq!(
            c.iter().filter(|s| s.injection.name() == *k).count(),
            1,
            "{k}"
        );
    }
}

#[test]
fn fault_tables_in_scenarios_give_typed_located_errors() {
    let text = sim::scenario::BUILTIN
        .iter()
        .find(|(n, _)| *n == "fig5_8")
        .unwrap()
        .1;
    let with = |extra: &str| format!("{text}\n{extra}");
    let ok = Scenario::parse(
        &with("[[faults]]\ntime_s = 1.0\nkind = \"sensor_spike\"\nchannel = 2\nvolts = -6.0\n"),
        "t.toml",
        "t",
    )
    .unwrap();
    assert_eq!(ok.faults.len(), 1);
    assert!(matches!(
        ok.faults[0].injection,
        Injection::SensorSpike {
            channel: 2,
            cycles: 1,
            ..
        }
    ));
    let lines = text.lines().count();
    for (extra, field, line) in [
        (
            "[[faults]]\ntime_s = 1.0\nkind = \"sensor_melted\"\n",
            "faults[0].kind",
            lines + 4,
        ),
        (
            "[[faults]]\ntime_s = 99.0\nkind = \"sensor_stuck\"\n",
            "faults[0].time_s",
            lines + 3,
        ),
        (
            "[[faults]]\ntime_s = 1.0\nkind = \"joint_blocked\"\nmotor = 7\n",
            "faults[0].motor",
            lines + 5,
        ),
        (
            "[[faults]]\ntime_s = 1.0\nkind = \"sensor_stuck\"\nmotor = 1\n",
            "faults[0].motor",
            lines + 5,
        ),
    ] {
        let e = Scenario::parse(&with(extra), "t.toml", "t").unwrap_err();
        let m = e.to_string();
        assert!(m.starts_with(&format!("t.toml:{line}:")), "{m}");
        assert!(m.contains(field), "{m}");
    }
    // an unknown parameter name is a schema error with its line
    let e = Scenario::parse(
        &with("[[faults]]\ntime_s = 1.0\nkind = \"sensor_stuck\"\nvolume = 3\n"),
        "t.toml",
        "t",
    )
    .unwrap_err();
    assert!(matches!(e, sim::SimError::Parse { .. }), "{e}");
}

#[test]
fn a_scenario_with_two_faults_judges_each_in_its_own_window() {
    let text = sim::scenario::BUILTIN
        .iter()
        .find(|(n, _)| *n == "fig5_8")
        .unwrap()
        .1;
    let text = format!(
        "{text}\n[[faults]]\ntime_s = 2.75\nkind = \"sensor_spike\"\nvolts = -6.0\n\n[[faults]]\ntime_s = 2.5\nkind = \"setpoint_out_of_range\"\nforce_n = 400.0\n"
    );
    let sc = Scenario::parse(&text, "two.toml", "two").unwrap();
    let dir = tmp("two");
    let opts = RunOptions {
        post_s: 0.5,
        monitor_exe: None,
    };
    // the base state of the other tests is at 2.5 s of the same scenario and seed
    let out = run_faults(base(), &sc.faults, &dir, &opts).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(out.len(), 2);
    let (a, b) = (&out[0], &out[1]);
    assert_eq!(a.spec.injection.name(), "setpoint_out_of_range");
    assert!(
        a.pass && a.rejection.as_deref().unwrap().contains("400"),
        "{a:?}"
    );
    assert_eq!(
        a.final_mode,
        Mode::Force3Axis.code(),
        "still force control before the spike"
    );
    assert_eq!(a.window_end_cycle, b.injected_cycle);
    assert_eq!(
        b.injected_cycle,
        a.injected_cycle + 30,
        "0.25 s later at 120 Hz"
    );
    assert!(b.pass, "{b:?}");
    assert_eq!(b.detected_kind, Some(FaultKind::ForceLimit));
    assert_eq!(b.recorded_cycles, b.cycles_total);
}

#[test]
fn the_command_service_and_the_firmware_agree_on_the_reference_force_range() {
    // one source of truth: the service's default limit is the firmware supervisor's
    let fw_default = firmware::SupervisorLimits::default().force_limit_n;
    assert_eq!(
        sim::command::CommandLimits::default().force_limit_n,
        fw_default
    );
    let mut fw = base().firmware().clone();
    assert_eq!(fw.mode(), Mode::Force3Axis);
    let limits = sim::command::CommandLimits::from_firmware(fw.config());
    assert_eq!(limits.force_limit_n, fw.config().limits.force_limit_n);
    let lim = limits.force_limit_n;
    for fz in [
        0.0,
        -40.0,
        lim,
        -lim,
        lim * (1.0 + 1e-12),
        -lim * (1.0 + 1e-12),
        -1000.0,
        f64::NAN,
        f64::INFINITY,
    ] {
        let req = sim::studies::faults::setpoint_request(1, fz);
        let service = sim::command::validate(&req, &limits).is_ok();
        let firmware = fw.set_force_reference_n([0.0, 0.0, fz]).is_ok();
        assert_eq!(
            service, firmware,
            "fz = {fz} N: service {service}, firmware {firmware}"
        );
    }
}
