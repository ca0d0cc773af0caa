//! Benchmarks: one emulated LM628 sample (PID + profile), word writes through the bus with the
//! busy handshake, and the A/D read of the four JR3 channels.
//!
//! Run: `cargo bench -p hal-isreg -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hal_isreg::adc::{AdcConfig, AdcDriver, DEFAULT_ADC_BASE, Jr3Scaling, read_jr3};
use hal_isreg::lm628::driver::{Lm628Driver, Load, Trajectory};
use hal_isreg::lm628::emu::{Lm628Config, Lm628Emu};
use hal_isreg::lm628::{FilterParams, opcode};
use hal_isreg::{XtBus, XtBusConfig};

fn moving_chip(velocity_mode: bool) -> Lm628Emu {
    let mut bus = XtBus::with_defaults();
    let drv = Lm628Driver::new(bus.channel_ports(0).unwrap());
    drv.reset(&mut bus).unwrap();
    drv.port12(&mut bus).unwrap();
    drv.lfil(
        &mut bus,
        &FilterParams {
            kp: 30,
            ki: 4,
            kd: 200,
            il: 2000,
            ds: 1,
        },
    )
    .unwrap();
    drv.udf(&mut bus).unwrap();
    let t = if velocity_mode {
        Trajectory {
            accel: Some(Load::absolute(500)),
            ..Trajectory::velocity(300_000, true)
        }
    } else {
        // a long move: stays in the trapezoid for the whole measurement
        Trajectory::position_move(500, 300_000, 1_000_000_000)
    };
    drv.ltrj(&mut bus, &t).unwrap();
    drv.stt(&mut bus).unwrap();
    bus.sample();
    bus.chip(0).unwrap().clone()
}

fn bench_sample(c: &mut Criterion) {
    let mut g = c.benchmark_group("lm628_sample");
    for (name, vel) in [("position_mode", false), ("velocity_mode", true)] {
        let mut chip = moving_chip(vel);
        g.bench_function(name, |b| {
            b.iter(|| {
                chip.add_counts(black_box(3));
                chip.sample();
                black_box(chip.output_code())
            });
        });
    }
    g.finish();
}

/// LTRJ 0x002A + 6 words = 7 data words + 1 command byte per iteration.
fn bench_word_write(c: &mut Criterion) {
    let mut g = c.benchmark_group("word_write");
    for (name, busy_ns) in [("busy_0ns_1_poll", 0u32), ("busy_20us_default", 20_000)] {
        let mut bus = XtBus::new(XtBusConfig {
            lm628: Lm628Config {
                busy_ns,
                ..Lm628Config::default()
            },
            ..XtBusConfig::default()
        })
        .unwrap();
        let drv = Lm628Driver::new(bus.channel_ports(0).unwrap());
        g.bench_function(format!("ltrj_7_words_{name}"), |b| {
            b.iter(|| {
                drv.command(&mut bus, opcode::LTRJ).unwrap();
                for w in [0x002Au16, 0, 500, 0x0004, 0x93E0, 0, 4096] {
                    drv.write_word(&mut bus, black_box(w)).unwrap();
                }
            });
        });
        g.bench_function(format!("single_word_{name}"), |b| {
            // MSKI + 1 word: one command byte and one word, both with handshake
            b.iter(|| {
                drv.command(&mut bus, opcode::MSKI).unwrap();
                drv.write_word(&mut bus, black_box(0)).unwrap();
            });
        });
    }
    g.finish();
}

fn bench_adc(c: &mut Criterion) {
    let mut g = c.benchmark_group("adc_read_4_channels");
    for (name, conv) in [("conv_0ns", 0u32), ("conv_20us_default", 20_000)] {
        let mut bus = XtBus::new(XtBusConfig {
            adc: AdcConfig {
                conversion_ns: conv,
            },
            ..XtBusConfig::default()
        })
        .unwrap();
        for ch in 0..4 {
            bus.adc_mut().set_input_v(ch, 0.5 * ch as f64).unwrap();
        }
        let adc = AdcDriver::new(DEFAULT_ADC_BASE);
        let s = Jr3Scaling::default();
        g.bench_function(name, |b| {
            b.iter(|| black_box(read_jr3(&mut bus, &adc, &s).unwrap()));
        });
    }
    g.finish();
}

criterion_group!(benches, bench_sample, bench_word_write, bench_adc);
criterion_main!(benches);
