//! Exact byte sequences against a scripted, recording fake bus (no emulator): the start-up
//! sequence, and one 3-axis cycle = LTRJ velocity words on all five channels, then STT.

use firmware::{Command, Firmware, FirmwareConfig, Force3Axis};
use hal_isreg::IoBus;

/// Minimal scripted hardware: LM628 status is never busy, reads 0x84 after RESET until RSTI,
/// then 0x80 (motor off) until the first STT, then 0x00; data reads 0; the A/D is never busy and reads code 0; the PIT counter
/// counts down by 7 ticks per read; the DIO lines read 0; everything else is open bus.
#[derive(Default)]
struct Fake {
    writes: Vec<(u16, u8)>,
    reads: Vec<u16>,
    after_reset: [bool; 6],
    motor_on: [bool; 6],
    pit: u16,
    pit_lo: Option<u8>,
}

fn chip_of(port: u16) -> Option<(usize, bool)> {
    // boards at 0x300/0x304/0x308: chip = (port − 0x300)/2, even = command port
    (0x300..0x30C)
        .contains(&port)
        .then(|| (usize::from((port - 0x300) / 2), port % 2 == 0))
}

impl IoBus for Fake {
    fn read_u8(&mut self, port: u16) -> u8 {
        self.reads.push(port);
        if let Some((c, cmd)) = chip_of(port) {
            return match (cmd, self.after_reset[c], self.motor_on[c]) {
                (false, _, _) => 0,
                (true, true, _) => 0x84,
                (true, false, false) => 0x80,
                (true, false, true) => 0x00,
            };
        }
        match port {
            0x320..=0x323 => 0,
            0x324..=0x327 => 0,
            0x40 => {
                // latched counter: low byte then high byte
                match self.pit_lo.take() {
                    Some(hi) => hi,
                    None => {
                        self.pit = self.pit.wrapping_sub(7);
                        self.pit_lo = Some((self.pit >> 8) as u8);
                        self.pit as u8
                    }
                }
            }
            _ => 0xFF,
        }
    }

    fn write_u8(&mut self, port: u16, value: u8) {
        self.writes.push((port, value));
        if port == 0x30F && value == 0x01 {
            self.motor_on = [true; 6]; // the shared-CS STT reaches every chip
        }
        if let Some((c, true)) = chip_of(port) {
            if value == 0x00 {
                self.after_reset[c] = true;
                self.motor_on[c] = false;
            } else if value == 0x01 {
                self.motor_on[c] = true;
            } else if value == 0x1D {
                self.after_reset[c] = false;
            }
        }
    }
}

fn lm628_writes(w: &[(u16, u8)], ch: usize) -> Vec<(bool, u8)> {
    w.iter()
        .filter_map(|&(p, v)| {
            chip_of(p)
                .filter(|&(c, _)| c == ch)
                .map(|(_, cmd)| (cmd, v))
        })
        .collect()
}

#[test]
fn startup_sends_exactly_the_documented_bytes() {
    let mut bus = Fake::default();
    let mut fw = Firmware::new(FirmwareConfig::thesis_5_2()).unwrap();
    fw.startup(&mut bus).unwrap();
    // (command byte?, value) for channel 0; derived by hand from docs/reference/hardware.md §1.2:
    let c = |v| (true, v);
    let d = |v| (false, v);
    let expected = vec![
        c(0x00), // RESET (then status polled until 0x84)
        c(0x1D),
        d(0x00),
        d(0x00), // RSTI 0x0000
        c(0x06), // PORT12
        c(0x1C),
        d(0x00),
        d(0x00), // MSKI 0 (polled)
        c(0x1B),
        d(0x07),
        d(0xD0), // LPEI 2000 counts
        // LFIL: control 0x000F (ds 0, kp ki kd il), kp 40, ki 2, kd 200, il 1000
        c(0x1E),
        d(0x00),
        d(0x0F),
        d(0x00),
        d(0x28),
        d(0x00),
        d(0x02),
        d(0x00),
        d(0xC8),
        d(0x03),
        d(0xE8),
        c(0x04), // UDF
        c(0x02), // DFH
        // LTRJ 0x002A: accel + velocity + position, absolute;
        // accel 20000 deg/s² · 4096/360 / 640² · 65536 = 36408.9 → 0x00008E39,
        // velocity 3600 deg/s · 4096/360 / 640 · 65536 = 4 194 304 = 0x00400000, position 0
        c(0x1F),
        d(0x00),
        d(0x2A),
        d(0x00),
        d(0x00),
        d(0x8E),
        d(0x39),
        d(0x00),
        d(0x40),
        d(0x00),
        d(0x00),
        d(0x00),
        d(0x00),
        d(0x00),
        d(0x00),
        c(0x01), // STT (all channels, back to back)
        c(0x0A), // RDRP (home read-back)
    ];
    assert_eq!(lm628_writes(&bus.writes, 0), expected);
    // every used channel got the same sequence; channel 5 (unused) nothing
    for ch in 1..5 {
        assert_eq!(lm628_writes(&bus.writes, ch), expected, "channel {ch}");
    }
    assert!(lm628_writes(&bus.writes, 5).is_empty());
    // the channels are initialised one after another, then all LTRJs, then all STTs
    let cmds: Vec<u8> = bus
        .writes
        .iter()
        .filter(|&&(p, _)| chip_of(p).is_some_and(|(_, cmd)| cmd))
        .map(|&(_, v)| v)
        .collect();
    let n = cmds.len();
    assert_eq!(&cmds[n - 15..n - 10], &[0x1F; 5]);
    assert_eq!(&cmds[n - 10..n - 5], &[0x01; 5]);
    assert_eq!(&cmds[n - 5..], &[0x0A; 5]);
    // 8253: counter 0, LSB+MSB, mode 2, binary (0x34), reload 0 = 65536
    let pit: Vec<(u16, u8)> = bus
        .writes
        .iter()
        .copied()
        .filter(|&(p, _)| (0x40..0x44).contains(&p))
        .collect();
    assert_eq!(&pit[..3], &[(0x43, 0x34), (0x40, 0x00), (0x40, 0x00)]);
    // taring: 32 samples × 4 JR3 channels, each a channel-select write to the A/D base
    let adc: Vec<u8> = bus
        .writes
        .iter()
        .filter(|&&(p, _)| p == 0x320)
        .map(|&(_, v)| v)
        .collect();
    assert_eq!(adc.len(), 4 * 32);
    assert!(adc.chunks(4).all(|c| c == [0, 1, 2, 3]));
    assert_eq!(fw.sensor_bias(), [0.0; 4]);
}

/// Bytes written: (port, value).
type Writes = Vec<(u16, u8)>;

fn cycle_commands(cfg: FirmwareConfig) -> (Writes, Writes) {
    let mut bus = Fake::default();
    let mut fw = Firmware::new(cfg).unwrap();
    fw.startup(&mut bus).unwrap();
    let mut cmd = Force3Axis::thesis_5_2([0.0, 0.0, -40.0]);
    cmd.approach_velocity_mm_s = [0.0, 0.0, 0.0];
    fw.command(Command::Force3Axis(cmd)).unwrap();
    fw.cycle(&mut bus); // mode entry: force-mode gains, first velocity words
    let mark = bus.writes.len();
    let rec = *fw.cycle(&mut bus);
    assert_eq!(
        rec.mode,
        firmware::Mode::Force3Axis.code(),
        "{:?}",
        fw.fault_log().last()
    );
    let first = bus.writes[..mark].to_vec();
    (first, bus.writes[mark..].to_vec())
}

#[test]
fn a_3axis_cycle_loads_velocity_words_on_all_channels_then_starts_them() {
    let (entry, w) = cycle_commands(FirmwareConfig::thesis_5_2());
    let cmds: Vec<(usize, u8)> = w
        .iter()
        .filter_map(|&(p, v)| chip_of(p).filter(|&(_, cmd)| cmd).map(|(c, _)| (c, v)))
        .collect();
    let mut expected: Vec<(usize, u8)> = (0..5).map(|c| (c, 0x1F)).collect(); // LTRJ × 5
    expected.extend((0..5).map(|c| (c, 0x01))); // then STT × 5 (same sample)
    expected.extend((0..5).map(|c| (c, 0x0A))); // then RDRP × 5 (read back)
    assert_eq!(cmds, expected);
    // each LTRJ: velocity mode + load velocity (0x0808 or 0x1808 forward), then 2 words
    for ch in 0..5 {
        let d: Vec<(bool, u8)> = lm628_writes(&w, ch);
        assert_eq!(d[0], (true, 0x1F));
        let ctl = u16::from_be_bytes([d[1].1, d[2].1]);
        assert_eq!(
            ctl & !0x1000,
            0x0808,
            "channel {ch} control word {ctl:#06x}"
        );
        assert!(
            d[3..7].iter().all(|&(cmd, _)| !cmd),
            "two velocity words follow"
        );
        assert_eq!(d[7], (true, 0x01));
    }
    // the mode entry loaded the force gains (ki = 0) with LFIL 0x000F + UDF on every channel
    for ch in 0..5 {
        let e = lm628_writes(&entry, ch);
        let i = e
            .iter()
            .rposition(|&x| x == (true, 0x1E))
            .expect("LFIL at mode entry");
        assert_eq!(
            &e[i + 1..i + 11],
            &[
                (false, 0x00),
                (false, 0x0F),
                (false, 0x00),
                (false, 0x28),
                (false, 0x00),
                (false, 0x00),
                (false, 0x00),
                (false, 0xC8),
                (false, 0x00),
                (false, 0x00)
            ]
        );
        assert_eq!(e[i + 11], (true, 0x04));
    }
    // A/D: one JR3 read (4 channels) per cycle; PIT latched at start and end
    assert_eq!(w.iter().filter(|&&(p, _)| p == 0x320).count(), 4);
    assert_eq!(
        w.iter().filter(|&&(p, v)| p == 0x43 && v == 0x00).count(),
        2
    );
}

#[test]
fn with_a_shared_cs_port_one_stt_byte_starts_all_channels() {
    let mut cfg = FirmwareConfig::thesis_5_2();
    cfg.ports.broadcast_stt_port = Some(0x30F);
    let (_, w) = cycle_commands(cfg);
    assert_eq!(
        w.iter().filter(|&&(p, v)| p == 0x30F && v == 0x01).count(),
        1
    );
    let stt_on_chips = w
        .iter()
        .filter(|&&(p, v)| chip_of(p).is_some_and(|(_, c)| c) && v == 0x01)
        .count();
    assert_eq!(stt_on_chips, 0);
    // the broadcast STT comes after the fifth LTRJ's data
    let last_ltrj = w
        .iter()
        .rposition(|&(p, v)| p == 0x308 && v == 0x1F)
        .unwrap();
    let stt = w.iter().position(|&(p, _)| p == 0x30F).unwrap();
    assert!(stt > last_ltrj + 4);
}
