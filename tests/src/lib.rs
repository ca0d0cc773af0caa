//! # irb6-e2e — end-to-end tests of the twin across crates
//!
//! The tests are in `tests/tests/`: the firmware on the emulated XT bus with the ideal plant
//! of the shared test-support crate ([`testkit::Plant`]: every motor follows its LM628's
//! profile exactly, an optional spring table on the JR3 Fz channel), and the `no_std` proof
//! (`nostd_replay.rs`: the firmware built without `std` computes the same state records as
//! this build). This library holds nothing itself; it exists because a Cargo package needs a
//! target, and a root `tests/` of a virtual workspace is otherwise never compiled.
//!
//! ```
//! use firmware::FirmwareConfig;
//! let (mut fw, mut plant) = testkit::Plant::started(FirmwareConfig::thesis_5_2());
//! assert_eq!(plant.step(&mut fw).mode, firmware::Mode::Idle.code());
//! ```

pub mod layout;
