//! `sim monitor SERVICE`: prints the live records of a running `sim run --live`, each with
//! its latency from the publisher's send to this process's receive (the sample's wall-clock
//! user header), and a latency summary at the end.

use crate::error::SimError;

/// Subscribes to `service` and prints ~5 records per second (or every one with `all`) until
/// `count` records or `idle_exit` s without one.
pub(super) fn monitor(
    service: &str,
    count: Option<u64>,
    idle_exit: Option<f64>,
    all: bool,
) -> Result<(), (SimError, u8)> {
    let idle = idle_exit
        .map(|s| super::args::seconds("--idle-exit", s, 0.0, super::args::MAX_WAIT_S))
        .transpose()?;
    let sub = crate::live::LiveSubscriber::new(service).map_err(|e| (e, 1))?;
    eprintln!("sim monitor: listening on `{service}`");
    println!(
        "{:>6} {:>9} {:>2} {:>4} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10} {:>8}",
        "var",
        "t_s",
        "md",
        "cont",
        "Fz_n",
        "Fr_n",
        "e_n",
        "em_n",
        "f_mm",
        "kp_mm/N",
        "kd_mm_s/N",
        "lat_ms"
    );
    let mut latencies_ms = Vec::new();
    let (mut n, mut gaps, mut last_seq, mut last_print) =
        (0_u64, 0_u64, None::<u64>, None::<std::time::Instant>);
    let mut each = |r: &crate::live::Irb6StateRecordV1, h: &crate::live::Irb6LiveHeaderV1| {
        n += 1;
        let lat_ms = latency_ms(h.publish_wall_ns, crate::live::wall_clock_ns());
        latencies_ms.push(lat_ms);
        if last_seq.is_some_and(|s| r.run_seq != s + 1) {
            gaps += 1;
        }
        last_seq = Some(r.run_seq);
        let due = last_print.is_none_or(|t| t.elapsed().as_secs_f64() >= 0.2);
        if all || due {
            last_print = Some(std::time::Instant::now());
            println!(
                "{:>6} {:>9.4} {:>2} {:>4} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>10.3e} {:>10.3e} {:>8.3}",
                r.variant,
                r.record.time_s,
                r.record.mode,
                u8::from(r.record.flags & firmware::flags::CONTACT_Z != 0),
                r.record.force_filtered_n[2],
                r.record.force_ref_n[2],
                r.record.e_n[2],
                r.record.em_n[2],
                r.record.f_mm[2],
                r.record.kp_mm_per_n[2],
                r.record.kd_mm_s_per_n[2],
                lat_ms
            );
        }
        count.is_some_and(|c| n >= c)
    };
    sub.run(idle, std::time::Duration::from_millis(1), &mut each)
        .map_err(|e| (e, 1))?;
    println!("received {n} records ({gaps} sequence gaps)");
    if let Some(s) = LatencySummary::of(&mut latencies_ms) {
        println!("{s}");
    }
    if n == 0 {
        return Err((
            SimError::Config {
                component: "monitor",
                message: format!(
                    "no record received on `{service}` (is a `sim run --live` publishing there?)"
                ),
            },
            1,
        ));
    }
    Ok(())
}

/// Publish-to-receive latency, ms: receive wall time minus the publisher's stamp (both Unix
/// ns of this machine's clock; negative only if the clock was stepped between them).
fn latency_ms(publish_wall_ns: u64, receive_wall_ns: u64) -> f64 {
    (receive_wall_ns as f64 - publish_wall_ns as f64) * 1e-6
}

/// Median, 99th percentile and maximum of the latencies of a monitoring session.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LatencySummary {
    median_ms: f64,
    p99_ms: f64,
    max_ms: f64,
}

impl LatencySummary {
    /// `None` for no records (sorts `ms` in place).
    fn of(ms: &mut [f64]) -> Option<Self> {
        ms.sort_by(f64::total_cmp);
        let at = |q: f64| ms[((ms.len() - 1) as f64 * q).round() as usize];
        (!ms.is_empty()).then(|| Self {
            median_ms: at(0.5),
            p99_ms: at(0.99),
            max_ms: at(1.0),
        })
    }
}

impl std::fmt::Display for LatencySummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "latency publish -> receive: median {:.3} ms, p99 {:.3} ms, max {:.3} ms \
             (includes this monitor's 1 ms poll)",
            self.median_ms, self.p99_ms, self.max_ms
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_latency_summary_takes_order_statistics() {
        assert_eq!(LatencySummary::of(&mut []), None);
        let mut ms: Vec<f64> = (0..=100).rev().map(f64::from).collect();
        let s = LatencySummary::of(&mut ms).unwrap();
        assert_eq!((s.median_ms, s.p99_ms, s.max_ms), (50.0, 99.0, 100.0));
        assert!((latency_ms(1_000_000, 3_500_000) - 2.5).abs() < 1e-12);
        assert!(
            s.to_string()
                .contains("median 50.000 ms, p99 99.000 ms, max 100.000 ms")
        );
    }
}
