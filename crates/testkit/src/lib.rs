#![cfg_attr(not(feature = "std"), no_std)]
#![deny(unsafe_code)]
//! # testkit — what the IRb 6 twin's test suites share
//!
//! One copy of the pieces the tests of several crates need (`publish = false`; a
//! dev-dependency only):
//!
//! | module | what | used by |
//! |---|---|---|
//! | [`plant`] | the **ideal plant**: every motor follows its LM628's profile exactly, an optional spring table `F = kE (z − zE)` (3.2) on the JR3 Fz channel | firmware tests, `tests/` (e2e), doctests, [`reference`] |
//! | [`drive`] | how the reference run meets the world: the ideal plant (optionally recording its bus traffic as trace segments) or a recorded bus trace (`ReplayBus`: no plant) | [`reference`] |
//! | [`reference`] | a **scripted reference run** of the firmware (start-up, joint move, 3-axis force control with a slide, the PID baseline, a protective stop) and its [`firmware::StateDigest`] | `tools/nostd-replay` (the `no_std` build) and the workspace test that compares both builds |
//! | `alloc` (`std`) | the **counting allocator** behind every crate's "the cycle allocates nothing" test | `*/tests/alloc*.rs` |
//! | `corpus` (`std`) | the fuzz **seed corpora** under `fuzz/corpus/<target>/` | the bounded fuzz runs |
//! | `fuzz` (`std`) | the byte-driven **fuzz invariants** of the LM628 ports, the A/D driver and the firmware command API | `fuzz/` (cargo-fuzz) and the bounded runs |
//!
//! The counting allocator is a type, not a `#[global_allocator]`: a test binary that counts
//! installs it itself (`#[global_allocator] static A: testkit::alloc::Counting =
//! testkit::alloc::Counting;`), so binaries that do not count are not affected.

#[cfg(feature = "std")]
pub mod alloc;
#[cfg(feature = "std")]
pub mod corpus;
pub mod drive;
#[cfg(feature = "std")]
pub mod fuzz;
pub mod plant;
pub mod reference;

pub use plant::{Plant, SAMPLE_NS};
