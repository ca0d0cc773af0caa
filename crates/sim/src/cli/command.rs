//! `sim command SERVICE WORDS…`: one request to a running `sim run --live`, its reply printed.

use crate::error::SimError;

/// Sends the command of `words` with sequence number `seq` to `service` and waits up to
/// `timeout` s for the reply; exit code 2 for bad words, 1 without a reply, 3 if rejected.
pub(super) fn send_command(
    service: &str,
    timeout: f64,
    seq: u64,
    words: &[String],
) -> Result<(), (SimError, u8)> {
    let cmd = crate::command::parse_command(words, seq).map_err(|e| (e, 2))?;
    let timeout = super::args::seconds("--timeout", timeout, 1e-3, super::args::MAX_WAIT_S)?;
    let name = crate::live::command_service_name(service);
    let client = crate::live::CommandClient::new(&name).map_err(|e| (e, 1))?;
    let r = client.send(cmd, timeout).map_err(|e| (e, 1))?;
    println!("{}", r.message_str());
    println!(
        "status={} reason={} seq={} variant={} received_run_seq={} effective_run_seq={} effective_index={} value={} min={} max={}",
        if r.status == 0 {
            "accepted"
        } else {
            "rejected"
        },
        r.reason,
        r.seq,
        r.variant,
        r.received_run_seq,
        r.effective_run_seq,
        r.effective_index,
        r.value,
        r.min,
        r.max
    );
    drop(client);
    if r.status == 0 {
        Ok(())
    } else {
        let message = format!("rejected (reason {}): {}", r.reason, r.message_str());
        Err((
            SimError::Config {
                component: "command",
                message,
            },
            3,
        ))
    }
}
