//! SIGINT/SIGTERM for `sim run` and `sim sweep`: the first signal asks the run to stop after
//! its current control cycle (`crate::experiments::interrupt`), so the command can close
//! `run.mcap` with its summary and write `metrics.json` marked `"interrupted": true`
//! (exit 130); a second signal exits at once with 130, writing nothing more.
//!
//! The one `unsafe` of the CLI: `sigaction` and `_exit` (libc), in this file only.
#![allow(unsafe_code)]

/// Exit status of an interrupted command (128 + SIGINT, as shells report it).
pub(super) const EXIT_INTERRUPTED: u8 = 130;

extern "C" fn on_signal(_signal: libc::c_int) {
    // only async-signal-safe calls here: an atomic swap and `_exit`
    if crate::experiments::interrupt::request() {
        // SAFETY: `_exit` is async-signal-safe; it ends the process without running any
        // destructor or flushing anything (the second Ctrl-C: "exit at once").
        unsafe { libc::_exit(libc::c_int::from(EXIT_INTERRUPTED)) };
    }
}

/// Installs the handler for SIGINT and SIGTERM. A failure leaves the default action (the
/// process is killed by the signal) and is reported on stderr.
pub(super) fn install() {
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: `sa` is fully initialised (zeroed, then the handler and an empty mask);
        // the handler only does async-signal-safe work.
        let ok = unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            sa.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&raw mut sa.sa_mask);
            libc::sigaction(sig, &raw const sa, std::ptr::null_mut()) == 0
        };
        if !ok {
            eprintln!(
                "sim: cannot install the handler of signal {sig}: {}",
                std::io::Error::last_os_error()
            );
        }
    }
}
