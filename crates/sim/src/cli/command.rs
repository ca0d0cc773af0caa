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
    let (words, timeout, seq) = options_after_words(words, timeout, seq)?;
    let cmd = crate::command::parse_command(&words, seq).map_err(|e| (e, 2))?;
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
        let text = r.message_str();
        let text = text.strip_prefix("rejected: ").unwrap_or(text);
        let message = format!("rejected (reason {}): {text}", r.reason);
        Err((
            SimError::Config {
                component: "command",
                message,
            },
            3,
        ))
    }
}

/// `--timeout S` / `--seq N` (also `--opt=value`) among the command words (clap hands every
/// word after the first command word over as a value, negative numbers included): taken out
/// and applied; the other words stay in order.
fn options_after_words(
    words: &[String],
    mut timeout: f64,
    mut seq: u64,
) -> Result<(Vec<String>, f64, u64), (SimError, u8)> {
    let bad = |message: String| {
        (
            SimError::Config {
                component: "command",
                message,
            },
            2,
        )
    };
    let mut rest = Vec::with_capacity(words.len());
    let mut it = words.iter();
    while let Some(w) = it.next() {
        let (opt, inline) = match w.split_once('=') {
            Some((o, v)) if o.starts_with("--") => (o, Some(v.to_owned())),
            _ => (w.as_str(), None),
        };
        if opt != "--timeout" && opt != "--seq" {
            rest.push(w.clone());
            continue;
        }
        let value = inline
            .or_else(|| it.next().cloned())
            .ok_or_else(|| bad(format!("`{opt}` needs a value")))?;
        if opt == "--timeout" {
            timeout = value
                .parse()
                .map_err(|e| bad(format!("`--timeout` = `{value}`: {e} (seconds)")))?;
        } else {
            seq = value
                .parse()
                .map_err(|e| bad(format!("`--seq` = `{value}`: {e}")))?;
        }
    }
    Ok((rest, timeout, seq))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_owned).collect()
    }

    #[test]
    fn options_after_the_words_are_taken_out() {
        let (rest, t, s) = options_after_words(&w("set-force 15 --timeout 2"), 10.0, 1).unwrap();
        assert_eq!((rest, t, s), (w("set-force 15"), 2.0, 1));
        let (rest, t, s) = options_after_words(
            &w("set-force-axes 10 -10 -40 --seq=7 --timeout=0.5"),
            10.0,
            1,
        )
        .unwrap();
        assert_eq!((rest, t, s), (w("set-force-axes 10 -10 -40"), 0.5, 7));
        let e = options_after_words(&w("set-force 15 --timeout"), 10.0, 1).unwrap_err();
        assert!(
            e.0.to_string().contains("`--timeout` needs a value"),
            "{}",
            e.0
        );
        let e = options_after_words(&w("stop --seq x"), 10.0, 1).unwrap_err();
        assert_eq!(e.1, 2);
    }
}
