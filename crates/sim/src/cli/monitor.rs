//! `sim monitor SERVICE`: prints the live records of a running `sim run --live`.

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
        "{:>6} {:>9} {:>2} {:>4} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10}",
        "var", "t_s", "md", "cont", "Fz_n", "Fr_n", "e_n", "em_n", "f_mm", "kp_mm/N", "kd_mm_s/N"
    );
    let (mut n, mut gaps, mut last_seq, mut last_print) =
        (0_u64, 0_u64, None::<u64>, None::<std::time::Instant>);
    let mut each = |r: &crate::live::Irb6StateRecordV1| {
        n += 1;
        if last_seq.is_some_and(|s| r.run_seq != s + 1) {
            gaps += 1;
        }
        last_seq = Some(r.run_seq);
        let due = last_print.is_none_or(|t| t.elapsed().as_secs_f64() >= 0.2);
        if all || due {
            last_print = Some(std::time::Instant::now());
            println!(
                "{:>6} {:>9.4} {:>2} {:>4} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>10.3e} {:>10.3e}",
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
                r.record.kd_mm_s_per_n[2]
            );
        }
        count.is_some_and(|c| n >= c)
    };
    sub.run(idle, std::time::Duration::from_millis(1), &mut each)
        .map_err(|e| (e, 1))?;
    println!("received {n} records ({gaps} sequence gaps)");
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
