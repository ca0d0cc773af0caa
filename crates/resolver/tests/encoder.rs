//! Encoder emulation: exact counting over many revolutions in both directions up to 50 rev/s,
//! quadrature edges, the north marker and its widths.

use core::f64::consts::TAU;
use resolver::{Ad2s90, Ad2s90Params, EncoderConfig, EncoderPhasing, LSB_PER_RAD, NmWidth};

const DT: f64 = 50e-6;

/// Independent 4× quadrature decoder for the B-leads-A convention (00→01→11→10 = up).
fn decode(prev: (bool, bool), next: (bool, bool), b_leads: bool) -> i64 {
    let idx = |(a, b): (bool, bool)| -> i64 {
        match (a, b, b_leads) {
            (false, false, _) => 0,
            (false, true, true) | (true, false, false) => 1,
            (true, true, _) => 2,
            _ => 3,
        }
    };
    match (idx(next) - idx(prev)).rem_euclid(4) {
        0 => 0,
        1 => 1,
        3 => -1,
        _ => panic!("illegal quadrature transition {prev:?} -> {next:?}"),
    }
}

/// A motion profile: trapezoidal moves of `revs` revolutions at up to `vmax_rps` alternating
/// direction; returns θ(t) samples at 20 kHz.
fn profile(moves: &[(f64, f64)], accel_rps2: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut th = 0.0;
    for &(revs, vmax) in moves {
        let dir = revs.signum();
        let dist = revs.abs();
        let mut v = 0.0f64;
        let mut done = 0.0;
        while done < dist {
            let remaining = dist - done;
            let braking = v * v / (2.0 * accel_rps2);
            if remaining <= braking {
                v = (v - accel_rps2 * DT).max(0.02);
            } else {
                v = (v + accel_rps2 * DT).min(vmax);
            }
            let step = (v * DT).min(remaining);
            done += step;
            th += dir * step * TAU;
            out.push(th);
        }
        // dwell 20 ms
        out.extend(std::iter::repeat_n(th, 400));
    }
    out
}

#[test]
fn counts_exact_over_many_revolutions_both_directions_up_to_50_rps() {
    let mut c = Ad2s90::locked_at(Ad2s90Params::default(), 0.0).unwrap();
    let start = c.counter();
    let mut sum = 0i64;
    let mut levels = {
        let l = c.encoder_levels();
        (l.a, l.b)
    };
    let mut decoded = start;
    let mut edges = 0i64;
    let th = profile(
        &[(25.3, 50.0), (-40.7, 50.0), (12.1, 30.0), (3.2, 50.0)],
        1500.0,
    );
    for &t in &th {
        let out = c.step(t, DT).unwrap();
        sum += i64::from(out.counts_delta);
        assert_eq!(out.counter, start + sum);
        assert_eq!(out.counter, c.phi_lsb().floor() as i64);
        let mut last_t = 0.0;
        for e in c.last_edges() {
            assert!(e.t_offset_s >= last_t && e.t_offset_s <= DT);
            last_t = e.t_offset_s;
            let next = (e.levels.a, e.levels.b);
            let d = decode(levels, next, true);
            assert_eq!(d, if e.up { 1 } else { -1 });
            decoded += d;
            levels = next;
            edges += 1;
            assert_eq!(decoded, e.count);
        }
        assert_eq!(decoded, out.counter, "decoder lost or gained counts");
    }
    // Final position (at rest): the count equals floor(angle·4096/2π) of the shaft.
    let final_theta = *th.last().unwrap();
    assert_eq!(c.counter(), (final_theta * LSB_PER_RAD).floor() as i64);
    assert!(edges > 4096 * 80, "edges {edges}");
}

#[test]
fn at_constant_speed_counter_is_floor_of_shaft_angle() {
    // Type-II loop: at constant speed φ = θ exactly, so the counter is floor(θ·4096/2π).
    for &rps in &[50.0, -50.0, 7.3] {
        let mut c = Ad2s90::locked_at(Ad2s90Params::ideal(), 0.0).unwrap();
        let mut checked = 0;
        for k in 1..=40_000u32 {
            let th = TAU * rps * f64::from(k) * DT + 0.123;
            let out = c.step(th, DT).unwrap();
            if k > 1000 {
                let x = th * LSB_PER_RAD;
                if (x - x.round()).abs() > 1e-6 {
                    assert_eq!(out.counter, x.floor() as i64, "{rps} rev/s, step {k}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 38_000);
    }
}

#[test]
fn north_marker_once_per_revolution_at_angle_zero() {
    for (width, counts) in [
        (NmWidth::Deg90, 1),
        (NmWidth::Deg180, 2),
        (NmWidth::Deg360, 4),
    ] {
        for dir in [1.0, -1.0] {
            let p = Ad2s90Params {
                encoder: EncoderConfig {
                    phasing: EncoderPhasing::BLeadsA,
                    nm_width: width,
                },
                ..Ad2s90Params::default()
            };
            let mut c = Ad2s90::locked_at(p, 0.5).unwrap();
            let mut nm = c.encoder_levels().nm;
            let mut rises = 0;
            let mut high_counts = 0;
            for k in 1..=10_000u32 {
                // 10 revolutions at 20 rev/s.
                let th = 0.5 + dir * TAU * 20.0 * f64::from(k) * DT;
                c.step(th, DT).unwrap();
                for e in c.last_edges() {
                    if e.levels.nm {
                        high_counts += 1;
                        if !nm {
                            rises += 1;
                            // The pulse begins at angle 0 and contains A = B = 0 (LM628 index).
                            let first = if dir > 0.0 { 0 } else { counts - 1 };
                            assert_eq!(e.count.rem_euclid(4096), first);
                        }
                        if e.count.rem_euclid(4096) == 0 {
                            assert!(!e.levels.a && !e.levels.b);
                        }
                    }
                    nm = e.levels.nm;
                }
            }
            assert_eq!(rises, 10, "{width:?} dir {dir}");
            assert_eq!(high_counts, 10 * counts, "{width:?} dir {dir}");
        }
    }
}

#[test]
fn phasing_b_leads_a_by_default_and_selectable() {
    let seq = |phasing| {
        let cfg = EncoderConfig {
            phasing,
            nm_width: NmWidth::Deg90,
        };
        (0..5)
            .map(|k| {
                let l = cfg.levels(k);
                (l.a, l.b)
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(EncoderConfig::default().phasing, EncoderPhasing::BLeadsA);
    let f = false;
    let t = true;
    assert_eq!(
        seq(EncoderPhasing::BLeadsA),
        vec![(f, f), (f, t), (t, t), (t, f), (f, f)]
    );
    assert_eq!(
        seq(EncoderPhasing::ALeadsB),
        vec![(f, f), (t, f), (t, t), (f, t), (f, f)]
    );
}

#[test]
fn encoder_edges_for_a_lead_configuration_decode_upwards() {
    let p = Ad2s90Params {
        encoder: EncoderConfig {
            phasing: EncoderPhasing::ALeadsB,
            nm_width: NmWidth::Deg90,
        },
        ..Ad2s90Params::default()
    };
    let mut c = Ad2s90::locked_at(p, 0.0).unwrap();
    let l0 = c.encoder_levels();
    let mut lv = (l0.a, l0.b);
    let mut pos = c.counter();
    for k in 1..=2000u32 {
        c.step(TAU * 10.0 * f64::from(k) * DT, DT).unwrap();
        for e in c.last_edges() {
            let n = (e.levels.a, e.levels.b);
            pos += decode(lv, n, false);
            lv = n;
        }
    }
    assert_eq!(pos, c.counter());
    assert!(pos > 4000);
}

#[test]
fn edge_times_follow_the_vco_phase_within_the_step() {
    // At constant speed the VCO phase is linear in time, so each edge lies where φ crosses
    // the LSB boundary: t = (k − φ0)/φ'.
    let mut c = Ad2s90::locked_at(Ad2s90Params::ideal(), 0.0).unwrap();
    let rps = 37.0;
    for k in 1..=4000u32 {
        let phi0 = c.phi_lsb();
        c.step(TAU * rps * f64::from(k) * DT, DT).unwrap();
        if k > 2000 {
            let v = rps * 4096.0;
            let mut n = 0;
            for e in c.last_edges() {
                let t_expected = (e.count as f64 - phi0) / v;
                assert!(
                    (e.t_offset_s - t_expected).abs() < 1e-10,
                    "edge at {}",
                    e.count
                );
                n += 1;
            }
            assert!((7..=8).contains(&n), "{n} edges in 50 µs at 37 rev/s");
        }
    }
}

#[test]
fn power_up_acquires_the_shaft_angle() {
    // Started at φ = 0 (power-up), the loop slews to the shaft angle through the large-signal
    // (sin nonlinearity, VCO limit) regime and then tracks it exactly.
    for &theta in &[0.3, 2.0, -3.0, 100.0] {
        let mut c = Ad2s90::new(Ad2s90Params::ideal()).unwrap();
        for _ in 0..400 {
            c.step(theta, DT).unwrap();
        }
        // Locked modulo one turn (the converter is absolute only within a revolution).
        let d = (theta * LSB_PER_RAD - c.phi_lsb()).rem_euclid(4096.0);
        let d = d.min(4096.0 - d);
        assert!(d < 0.5, "θ = {theta}: residual {d} LSB after 20 ms");
    }
}
