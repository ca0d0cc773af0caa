//! Whatever the sensor and the DIO lines read, the cycle never panics, never sends a
//! non-finite value, and every fault it raises is logged with its defined reaction.

use firmware::{Command, FaultKind, Firmware, FirmwareConfig, Force3Axis, Mode, Path};
use proptest::prelude::*;
use testkit::Plant;
use testkit::plant::SAMPLE_NS;

fn force_mode_firmware() -> (Firmware, Plant) {
    let mut plant = Plant::new();
    let mut fw = Firmware::new(FirmwareConfig::thesis_5_2()).unwrap();
    fw.startup(&mut plant.bus).unwrap();
    plant.advance(SAMPLE_NS);
    let mut cmd = Force3Axis::thesis_5_2([5.0, -5.0, -40.0]);
    cmd.path = Some(Path::Line {
        delta_mm: [0.0, 30.0, 0.0],
        speed_mm_s: 50.0,
    });
    cmd.path_delay_s = 0.0;
    fw.command(Command::Force3Axis(cmd)).unwrap();
    (fw, plant)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn arbitrary_sensor_and_dio_inputs_are_handled(
        steps in prop::collection::vec(
            (prop::array::uniform4(-12.0f64..12.0), prop::bits::u32::masked(0x1F), 0u8..4),
            1..60,
        )
    ) {
        let (mut fw, mut plant) = force_mode_firmware();
        for (volts, lines, dio_mode) in steps {
            for (ch, v) in volts.iter().enumerate() {
                plant.bus.adc_mut().set_input_v(ch, *v).unwrap();
            }
            // mostly healthy lines, sometimes a module trips
            plant.bus.dio_mut().set_inputs(if dio_mode == 0 { lines } else { 0 });
            let r = *fw.cycle(&mut plant.bus);
            for v in r.xc_mm.iter().chain(r.motor_rate_cmd_deg_s.iter()).chain(r.motor_target_deg.iter()) {
                prop_assert!(v.is_finite());
            }
            for (w, rate) in r.velocity_word.iter().zip(r.motor_rate_cmd_deg_s.iter()) {
                prop_assert!(*w <= 0x3FFF_FFFF);
                prop_assert!(rate.abs() <= 18_000.0);
            }
            if r.new_fault_bits != 0 {
                prop_assert_eq!(r.mode, Mode::Fault.code());
                let last = fw.fault_log().last().unwrap();
                prop_assert_eq!(last.reaction, last.kind.reaction());
                prop_assert!(last.value.is_finite());
                prop_assert!(FaultKind::ALL.iter().any(|k| r.new_fault_bits & k.bit() != 0));
            }
            plant.bus.sample();
            plant.advance(8_333_333);
        }
    }
}
