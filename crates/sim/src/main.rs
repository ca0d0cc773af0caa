//! `sim`: the IRb 6 twin's simulator CLI (everything is in [`sim::cli`]).
//!
//! Exit codes: 0 success, 1 the run failed (simulation or output error), 2 bad usage or an
//! invalid scenario (clap uses 2 for usage errors too), 3 `sim command`: the run rejected the
//! command (the reason is printed).

fn main() -> std::process::ExitCode {
    sim::cli::main()
}
