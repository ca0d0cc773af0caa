//! The impact-compensation approach-speed series (beyond the thesis): calibrates the impact
//! model from plain runs at 10 and 20 mm/s, then runs the first variant of `fig5_2` (the §5.1
//! firmware 1-DOF scheme) plain and compensated at each speed; prints the table and writes
//! `out/impact/impact_series.png`, `impact_series.json` and `impact_model.json`.
//!
//! `cargo run --release -p sim --example impact_series -- [WINDOW_S] [SURFACE_MM] [GAIN]`
//! (defaults 0.5 s, the scenario's 187 mm, gain 1).

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let window_s: f64 = args.next().map_or(Ok(0.5), |s| s.parse())?;
    let mut sc = sim::scenario::Scenario::load("fig5_2")?;
    if let Some(s) = args.next() {
        sc.surface_mm = s.parse()?;
    }
    let gain: f64 = args.next().map_or(Ok(1.0), |s| s.parse())?;
    let robot = twin::robot::RobotFile::irb6()?;
    let cal = sim::studies::impact::calibrate(&sc, 10.0, 20.0, 0.5, &robot, 1)?;
    println!(
        "impact model (N per mm/s): b = {:?}, a = {:?}",
        cal.model.b, cal.model.a
    );
    let cfg = mrac::ImpactConfig::new(cal.model, window_s, 0.4 * window_s, gain)?;
    let speeds = [15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 50.0, 60.0];
    let series = sim::studies::impact::speed_series(&sc, &speeds, cfg, &robot, 1)?;
    println!(
        "{:>8} | {:>9} {:>9} {:>8} | {:>9} {:>9} {:>8}",
        "v mm/s", "peak N", "lost s", "|e| N", "peak N", "lost s", "|e| N"
    );
    for (p, c) in &series {
        println!(
            "{:8.1} | {:9.2} {:9.4} {:8.3} | {:9.2} {:9.4} {:8.3}",
            p.speed_mm_s,
            p.peak_force_n,
            p.lost_s,
            p.final_error_n,
            c.peak_force_n,
            c.lost_s,
            c.final_error_n
        );
    }
    let dir = Path::new("out/impact");
    std::fs::create_dir_all(dir)?;
    sim::studies::impact::plot_series(&series, &dir.join("impact_series.png"))?;
    std::fs::write(
        dir.join("impact_series.json"),
        serde_json::to_string_pretty(&series)?,
    )?;
    std::fs::write(
        dir.join("impact_model.json"),
        serde_json::to_string_pretty(&serde_json::json!({
            "b": cal.model.b, "a": cal.model.a, "window_s": window_s,
            "fade_s": 0.4 * window_s, "gain": gain, "calibration_speeds_mm_s": cal.speeds_mm_s,
            "measured_per_mm_s": cal.measured_per_mm_s, "model_per_mm_s": cal.model_per_mm_s,
        }))?,
    )?;
    println!("wrote {}", dir.display());
    Ok(())
}
