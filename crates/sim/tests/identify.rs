//! `sim identify`: ARX least squares (faer) against known discrete systems, exactly
//! discretised continuous first/second-order loops, an independent normal-equation solve, the
//! twin's LM628 position loop against its analytic closed loop, typed errors, and the CLI.
#![allow(clippy::needless_range_loop)] // the normal-equation reference mirrors the formula

use sim::studies::identify::{
    ArxOrders, Excitation, IdentifyError, IoData, Signal, estimate, excite_twin, identify,
    nrmse_fit_percent, read_csv, write_csv,
};
use twin::prng::Prng;

/// A random-level input held for `hold` samples (persistently exciting).
fn prbs(n: usize, hold: usize, seed: u64) -> Vec<f64> {
    let mut r = Prng::new(seed);
    let mut v = 0.0;
    (0..n)
        .map(|k| {
            if k % hold == 0 {
                v = 2.0 * r.uniform() - 1.0;
            }
            v
        })
        .collect()
}

/// y[t] = −a·y[t−1..] + b·u[t−nk..] + σ e[t] (equation noise: the ARX model is exact).
fn arx_sim(a: &[f64], b: &[f64], nk: usize, u: &[f64], sigma: f64, seed: u64) -> Vec<f64> {
    let mut r = Prng::new(seed);
    let mut y = vec![0.0; u.len()];
    for t in 0..u.len() {
        let mut v = sigma * r.normal();
        for (i, ai) in a.iter().enumerate() {
            if t > i {
                v -= ai * y[t - 1 - i];
            }
        }
        for (j, bj) in b.iter().enumerate() {
            if t >= nk + j {
                v += bj * u[t - nk - j];
            }
        }
        y[t] = v;
    }
    y
}

const A2: [f64; 2] = [-1.5, 0.7];
const B2: [f64; 2] = [1.0, 0.5];

#[test]
fn recovers_a_known_discrete_arx_exactly_without_noise() {
    let u = prbs(600, 3, 7);
    let y = arx_sim(&A2, &B2, 1, &u, 0.0, 1);
    let e = estimate(
        &u,
        &y,
        0.01,
        ArxOrders {
            na: 2,
            nb: 2,
            nk: 1,
        },
    )
    .unwrap();
    for (g, w) in e.model.a.iter().zip(A2).chain(e.model.b.iter().zip(B2)) {
        assert!((g - w).abs() < 1e-10, "{g} vs {w}");
    }
    assert!(e.residual_rms < 1e-10);
    // delay 3, third-order B
    let (a, b) = ([-0.9], [0.2, -0.1, 0.05]);
    let y = arx_sim(&a, &b, 3, &u, 0.0, 1);
    let e = estimate(
        &u,
        &y,
        0.01,
        ArxOrders {
            na: 1,
            nb: 3,
            nk: 3,
        },
    )
    .unwrap();
    assert!((e.model.a[0] + 0.9).abs() < 1e-10);
    for (g, w) in e.model.b.iter().zip(b) {
        assert!((g - w).abs() < 1e-10);
    }
}

/// With equation noise σ = 0.01 (signal RMS ≈ 1.5) and 4000 samples, every coefficient is
/// within 0.02 of the truth (the LS standard error here is ≈ 0.002).
#[test]
fn recovers_a_known_discrete_arx_with_small_noise() {
    let u = prbs(4000, 3, 11);
    let y = arx_sim(&A2, &B2, 1, &u, 0.01, 5);
    let e = estimate(
        &u,
        &y,
        0.01,
        ArxOrders {
            na: 2,
            nb: 2,
            nk: 1,
        },
    )
    .unwrap();
    for (g, w) in e.model.a.iter().zip(A2).chain(e.model.b.iter().zip(B2)) {
        assert!((g - w).abs() < 0.02, "{g} vs {w}");
    }
    assert!((e.residual_rms - 0.01).abs() < 0.002, "{}", e.residual_rms);
    // and the model's DC gain B(1)/A(1) = 1.5/0.2
    assert!((e.model.dc_gain().unwrap() - 7.5).abs() < 0.1);
}

/// Independent reference: the normal equations ΦᵀΦ θ = Φᵀ y solved by Gaussian elimination
/// with partial pivoting (no faer), on noisy data, agree with faer's QR solve.
#[test]
fn agrees_with_a_normal_equation_solve() {
    let u = prbs(1500, 2, 3);
    let y = arx_sim(&[-1.2, 0.5, -0.1], &[0.3, 0.2], 2, &u, 0.05, 9);
    let o = ArxOrders {
        na: 3,
        nb: 2,
        nk: 2,
    };
    let e = estimate(&u, &y, 0.01, o).unwrap();
    let p = 5;
    let t0 = o.start();
    let mut g = vec![vec![0.0; p + 1]; p];
    for t in t0..y.len() {
        let phi = [-y[t - 1], -y[t - 2], -y[t - 3], u[t - 2], u[t - 3]];
        for i in 0..p {
            for j in 0..p {
                g[i][j] += phi[i] * phi[j];
            }
            g[i][p] += phi[i] * y[t];
        }
    }
    for c in 0..p {
        let piv = (c..p)
            .max_by(|&a, &b| g[a][c].abs().total_cmp(&g[b][c].abs()))
            .unwrap();
        g.swap(c, piv);
        for r in 0..p {
            if r != c {
                let f = g[r][c] / g[c][c];
                for k in c..=p {
                    g[r][k] -= f * g[c][k];
                }
            }
        }
    }
    let theta: Vec<f64> = (0..p).map(|i| g[i][p] / g[i][i]).collect();
    let got: Vec<f64> = e.model.a.iter().chain(&e.model.b).copied().collect();
    for (a, b) in got.iter().zip(&theta) {
        assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "{a} vs {b}");
    }
}

/// Independent reference: `numpy.linalg.lstsq` on the same regressor (fixture written by
/// `tools/arx_lstsq_reference.py`; output noise makes it a biased estimate, which both must
/// reproduce).
#[test]
fn agrees_with_numpy_lstsq() {
    let text = include_str!("data/arx_lstsq_reference.txt");
    let mut lines = text.lines();
    let head: Vec<usize> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let theta: Vec<f64> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let (mut u, mut y) = (Vec::new(), Vec::new());
    for l in lines {
        let v: Vec<f64> = l.split_whitespace().map(|v| v.parse().unwrap()).collect();
        u.push(v[0]);
        y.push(v[1]);
    }
    assert_eq!(u.len(), head[3]);
    let o = ArxOrders {
        na: head[0],
        nb: head[1],
        nk: head[2],
    };
    let e = estimate(&u, &y, 0.01, o).unwrap();
    let got: Vec<f64> = e.model.a.iter().chain(&e.model.b).copied().collect();
    assert_eq!(got.len(), theta.len());
    for (g, w) in got.iter().zip(&theta) {
        assert!((g - w).abs() < 1e-10 * (1.0 + w.abs()), "{g} vs numpy {w}");
    }
}

/// Integrates `ẋ = A x + B u` with RK4 (200 substeps per sample, ZOH input) and returns C x.
fn continuous(a: [[f64; 2]; 2], b: [f64; 2], c: [f64; 2], u: &[f64], ts: f64) -> Vec<f64> {
    let f = |x: [f64; 2], u: f64| {
        [
            a[0][0] * x[0] + a[0][1] * x[1] + b[0] * u,
            a[1][0] * x[0] + a[1][1] * x[1] + b[1] * u,
        ]
    };
    let (mut x, h) = ([0.0; 2], ts / 200.0);
    let mut y = Vec::with_capacity(u.len());
    for &uk in u {
        y.push(c[0] * x[0] + c[1] * x[1]);
        for _ in 0..200 {
            let k1 = f(x, uk);
            let k2 = f([x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]], uk);
            let k3 = f([x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]], uk);
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]], uk);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    y
}

/// A first-order velocity loop `K/(τ s + 1)` (K = 2, τ = 50 ms) sampled at 5 ms with a held
/// input is exactly ARX(1, 1, 1): τ and K are recovered within 0.1 %.
#[test]
fn recovers_time_constant_and_gain_of_a_first_order_loop() {
    let (k, tau, ts) = (2.0, 0.05, 0.005);
    let u = prbs(800, 10, 21);
    let y = continuous(
        [[-1.0 / tau, 0.0], [0.0, -1.0]],
        [k / tau, 0.0],
        [1.0, 0.0],
        &u,
        ts,
    );
    let data = IoData {
        sample_s: ts,
        u,
        y,
        input_label: "u".into(),
        output_label: "y".into(),
    };
    let id = identify(
        &data,
        ArxOrders {
            na: 1,
            nb: 1,
            nk: 1,
        },
        0.3,
    )
    .unwrap();
    let tc = id.poles[0].time_constant_s.unwrap();
    assert!((tc - tau).abs() / tau < 1e-3, "τ = {tc}");
    let g = id.estimate.model.dc_gain().unwrap();
    assert!((g - k).abs() / k < 1e-3, "K = {g}");
    assert!(id.fit_validation_percent.unwrap() > 99.9);
}

/// A second-order loop `ωn²/(s² + 2ζωn s + ωn²)` (ωn = 40 rad/s, ζ = 0.3) at 5 ms: ARX(2, 2, 1)
/// gives ωn and ζ within 0.2 % and unit DC gain.
#[test]
fn recovers_natural_frequency_and_damping_of_a_second_order_loop() {
    let (wn, z, ts) = (40.0_f64, 0.3, 0.005);
    let u = prbs(1000, 15, 4);
    let y = continuous(
        [[0.0, 1.0], [-wn * wn, -2.0 * z * wn]],
        [0.0, wn * wn],
        [1.0, 0.0],
        &u,
        ts,
    );
    let data = IoData {
        sample_s: ts,
        u,
        y,
        input_label: "u".into(),
        output_label: "y".into(),
    };
    let id = identify(
        &data,
        ArxOrders {
            na: 2,
            nb: 2,
            nk: 1,
        },
        0.3,
    )
    .unwrap();
    let p = id.poles[0];
    let (w, zz) = (p.natural_frequency_rad_s.unwrap(), p.damping_ratio.unwrap());
    assert!((w - wn).abs() / wn < 2e-3, "ωn = {w}");
    assert!((zz - z).abs() / z < 2e-3, "ζ = {zz}");
    assert!((id.estimate.model.dc_gain().unwrap() - 1.0).abs() < 1e-3);
}

/// The twin's joint-3 LM628 position loop (P gain kp = 8, no derivative) closes around the
/// analog velocity loop. Analytic closed loop from the robot file: position gain
/// `K = kp·(10/2048/16)·velocity_per_volt·4096/2π` 1/s, velocity-loop time constant
/// `Tv = (J_rotor + J_load)/(kv·kt)`; `K/(Tv s² + s + K)` gives `ωn = √(K/Tv)`,
/// `ζ = 1/(2 ωn Tv)`. The identified ARX(2, 2, 1) must be within 10 % (the model neglects the
/// transmission elasticity, the PI integral, the current loop and the 1.56 ms LM628 sampling).
#[test]
fn twin_position_loop_matches_its_analytic_closed_loop() {
    let robot = twin::robot::RobotFile::irb6().unwrap();
    let ax = &robot.axes[2];
    let k =
        8.0 * (10.0 / 2048.0 / 16.0) * ax.velocity_per_volt_rad_s * 4096.0 / std::f64::consts::TAU;
    let tv = (ax.rotor_inertia_kg_m2 + ax.load_inertia_kg_m2)
        / (ax.velocity_kp_a_per_rad_s * ax.kt_nm_per_a);
    let (wn, zeta) = ((k / tv).sqrt(), 1.0 / (2.0 * (k / tv).sqrt() * tv));
    let data = excite_twin(&Excitation::default_position()).unwrap();
    let id = identify(
        &data,
        ArxOrders {
            na: 2,
            nb: 2,
            nk: 1,
        },
        0.35,
    )
    .unwrap();
    let p = id.poles[0];
    let (w, z) = (p.natural_frequency_rad_s.unwrap(), p.damping_ratio.unwrap());
    assert!((w - wn).abs() / wn < 0.10, "ωn {w} vs analytic {wn}");
    assert!((z - zeta).abs() / zeta < 0.10, "ζ {z} vs analytic {zeta}");
    assert!((id.estimate.model.dc_gain().unwrap() - 1.0).abs() < 0.05);
    assert!(id.fit_validation_percent.unwrap() > 85.0);
}

#[test]
fn bad_data_gives_typed_errors_never_nan() {
    let o = ArxOrders {
        na: 2,
        nb: 2,
        nk: 1,
    };
    let u = prbs(200, 3, 1);
    let y = arx_sim(&A2, &B2, 1, &u, 0.0, 1);
    // too short
    assert!(matches!(
        estimate(&u[..6], &y[..6], 0.01, o),
        Err(IdentifyError::TooShort { .. })
    ));
    // no excitation
    let zero = vec![0.0; 200];
    assert!(matches!(
        estimate(&zero, &y, 0.01, o),
        Err(IdentifyError::ZeroColumn { .. })
    ));
    // a constant input makes u[t−1] and u[t−2] identical columns
    let one = vec![1.0; 200];
    let y1 = arx_sim(&A2, &B2, 1, &one, 0.0, 1);
    match estimate(&one[50..], &y1[50..], 0.01, o) {
        Err(IdentifyError::IllConditioned { condition, .. }) => assert!(condition > 1e8),
        other => panic!("{other:?}"),
    }
    let mut bad = y.clone();
    bad[17] = f64::NAN;
    assert!(matches!(
        estimate(&u, &bad, 0.01, o),
        Err(IdentifyError::NonFinite {
            signal: "output",
            index: 17,
            ..
        })
    ));
    assert!(matches!(
        estimate(&u, &y[..150], 0.01, o),
        Err(IdentifyError::LengthMismatch { .. })
    ));
    assert!(matches!(
        estimate(&u, &y, 0.0, o),
        Err(IdentifyError::SamplePeriod { .. })
    ));
    assert!(matches!(
        estimate(
            &u,
            &y,
            0.01,
            ArxOrders {
                na: 2,
                nb: 0,
                nk: 1
            }
        ),
        Err(IdentifyError::Orders { .. })
    ));
    let data = IoData {
        sample_s: 0.01,
        u: u.clone(),
        y: y.clone(),
        input_label: "u".into(),
        output_label: "y".into(),
    };
    assert!(matches!(
        identify(&data, o, 1.0),
        Err(IdentifyError::ValidationFraction { .. })
    ));
    assert!(matches!(
        identify(&data, o, 0.99),
        Err(IdentifyError::TooShort { .. })
    ));
    assert_eq!(nrmse_fit_percent(&[1.0, 1.0], &[1.0, 1.0]), None);
    assert_eq!(nrmse_fit_percent(&[0.0, 2.0], &[0.0, 2.0]), Some(100.0));
}

#[test]
fn csv_errors_name_file_line_and_column() {
    let dir = std::env::temp_dir().join(format!("irb6-identify-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let w = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let ok = w(
        "ok.csv",
        "time_s,u_deg,y_deg\n0,1,0\n0.01,1,0.5\n0.02,0,0.7\n",
    );
    let d = read_csv(&ok).unwrap();
    assert!((d.sample_s - 0.01).abs() < 1e-12);
    assert_eq!(d.input_label, "u_deg");
    assert_eq!(d.y, vec![0.0, 0.5, 0.7]);
    let p = w("bad.csv", "time_s,u,y\n0,1,0\n0.01,abc,0.5\n0.02,0,0.7\n");
    match read_csv(&p) {
        Err(IdentifyError::Csv {
            line,
            column,
            message,
            ..
        }) => {
            assert_eq!((line, column), (3, 2));
            assert!(message.contains("abc"));
        }
        other => panic!("{other:?}"),
    }
    let p = w("short.csv", "0,1,0\n0.01,1\n");
    assert!(matches!(
        read_csv(&p),
        Err(IdentifyError::Csv { line: 2, .. })
    ));
    let p = w("jitter.csv", "0,1,0\n0.01,1,0\n0.03,1,0\n0.04,1,0\n");
    assert!(matches!(
        read_csv(&p),
        Err(IdentifyError::Csv {
            line: 3,
            column: 1,
            ..
        })
    ));
    assert!(matches!(
        read_csv(&dir.join("missing.csv")),
        Err(IdentifyError::Io { .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn excitation_parameters_are_checked() {
    let mut ex = Excitation::default_position();
    ex.signal = Signal::Chirp {
        amplitude: 10.0,
        f0_hz: 0.0,
        f1_hz: 100.0, // above Nyquist (80 Hz)
    };
    assert!(excite_twin(&ex).is_err());
    let mut ex = Excitation::default_position();
    ex.channel = 7;
    assert!(excite_twin(&ex).is_err());
    let mut ex = Excitation::default_position();
    ex.sample_s = f64::NAN;
    assert!(excite_twin(&ex).is_err());
}

/// End to end: `sim identify` on the twin writes the JSON/PNG/CSV, and re-identifying its own
/// CSV through `--csv` gives the same coefficients.
#[test]
fn cli_identify_end_to_end() {
    let dir = std::env::temp_dir().join(format!("irb6-identify-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let bin = env!("CARGO_BIN_EXE_sim");
    let out = std::process::Command::new(bin)
        .args([
            "identify",
            "--mode",
            "velocity",
            "--signal",
            "step",
            "--duration-s",
            "1.5",
        ])
        .args(["--na", "2", "--nb", "2", "--nk", "1", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("fit (simulated NRMSE): validation"),
        "{stdout}"
    );
    for f in ["identify.json", "identify.png", "data.csv"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("identify.json")).unwrap()).unwrap();
    assert_eq!(j["a"].as_array().unwrap().len(), 2);
    let fit = j["fit_validation_percent"].as_f64().unwrap();
    assert!(fit > 70.0, "velocity-loop step fit {fit} %");
    let dir2 = dir.join("again");
    let out2 = std::process::Command::new(bin)
        .arg("identify")
        .arg("--csv")
        .arg(dir.join("data.csv"))
        .args(["--na", "2", "--nb", "2", "--nk", "1", "--out"])
        .arg(&dir2)
        .output()
        .unwrap();
    assert!(
        out2.status.success(),
        "{}",
        String::from_utf8_lossy(&out2.stderr)
    );
    let j2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir2.join("identify.json")).unwrap())
            .unwrap();
    for k in 0..2 {
        let (a, b) = (j["a"][k].as_f64().unwrap(), j2["a"][k].as_f64().unwrap());
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
    // a bad CSV is a usage error (exit 2) naming the line
    std::fs::write(dir.join("bad.csv"), "0,1,0\n0.01,x,0\n").unwrap();
    let out3 = std::process::Command::new(bin)
        .args(["identify", "--csv"])
        .arg(dir.join("bad.csv"))
        .output()
        .unwrap();
    assert_eq!(out3.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out3.stderr).contains("bad.csv:2: column 2"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A twin record written by `write_csv` (what `sim identify` leaves as `data.csv`) reads back
/// as the same record: samples, period and both labels (which once held commas and came back
/// split).
#[test]
fn twin_record_round_trips_through_csv() {
    let mut ex = Excitation::default_position();
    ex.duration_s = 0.5;
    let data = excite_twin(&ex).unwrap();
    let dir = std::env::temp_dir().join(format!("irb6-identify-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("data.csv");
    write_csv(&data, &p).unwrap();
    let back = read_csv(&p).unwrap();
    assert_eq!(back.input_label, data.input_label);
    assert_eq!(back.output_label, data.output_label);
    assert!(
        data.input_label.contains("motor deg"),
        "{}",
        data.input_label
    );
    assert_eq!(back.u, data.u);
    assert_eq!(back.y, data.y);
    assert!((back.sample_s - data.sample_s).abs() < 1e-12);
    // a label with a comma still leaves a three-field header
    let mut odd = data.clone();
    odd.input_label = "u, deg".into();
    write_csv(&odd, &p).unwrap();
    assert_eq!(read_csv(&p).unwrap().input_label, "u; deg");
    let _ = std::fs::remove_dir_all(&dir);
}
