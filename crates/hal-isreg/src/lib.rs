//! # hal-isreg — the I/O hardware of the 1995 IRb 6 controller PC
//!
//! The controller PC talked to its hardware only through 8-bit I/O ports on the XT bus. This
//! crate is that hardware, as host drivers (no_std, usable on a real PC through any [`IoBus`])
//! and — with the `emulator` feature (on by default, itself no_std and allocation-free) —
//! faithful emulators, so the firmware issues exactly the bytes the 1995 program did.
//!
//! | part | driver | emulator (`emulator`) |
//! |---|---|---|
//! | port bus | [`IoBus`] | [`XtBus`] (time in ns, device map, open-bus 0xFF) |
//! | LM628 motion controller | [`lm628::driver::Lm628Driver`] | [`lm628::emu::Lm628Emu`] |
//! | ISREG-2 board (2 × LM628 + 12-bit DAC) | [`isreg::channel_ports`] | [`isreg::Isreg2Board`] |
//! | Burr-Brown A/D + JR3 scaling | [`adc::AdcDriver`], [`adc::read_jr3`] | [`adc::BurrBrownAdc`] |
//! | Burr-Brown 32 digital lines (resolver loss-of-track inputs) | [`dio::DioDriver`] | [`dio::BurrBrownDio`] |
//! | 8253 PIT | [`pit::PitDriver`] | [`pit::Pit8253`] |
//! | bus record/replay | [`trace::RecordingBus`], [`trace::ReplayBus`], the trace encoding ([`trace`]) | — |
//! | unit conversions | [`units`] (4096 counts/rev, 16.16 per sample) | — |
//!
//! Facts and their sources are in `docs/reference/hardware.md` §1, §4, §5; every UNVERIFIED datasheet
//! point is a parameter with a documented default (see `docs/errata/hardware.md`). The real
//! ISREG-2 and A/D port addresses are unknown: the defaults here are invented and configurable.
//!
//! ## Example: initialise a channel and run a move on the emulated bus
//! ```
//! # #[cfg(feature = "emulator")] {
//! use hal_isreg::{XtBus, IoBus};
//! use hal_isreg::lm628::{FilterParams, status};
//! use hal_isreg::lm628::driver::{InitParams, Lm628Driver, Trajectory};
//!
//! let mut bus = XtBus::with_defaults();
//! let drv = Lm628Driver::new(bus.channel_ports(0).unwrap());
//! let init = InitParams {
//!     interrupt_mask: 0,
//!     filter: FilterParams { kp: 40, ki: 0, kd: 200, il: 0, ds: 0 },
//!     error_threshold: None,
//! };
//! drv.init(&mut bus, &init).unwrap();            // reset → PORT12 → MSKI → LFIL → UDF
//! drv.ltrj(&mut bus, &Trajectory::position_move(2000, 200_000, 1000)).unwrap();
//! drv.stt(&mut bus).unwrap();
//! for _ in 0..600 {
//!     bus.sample();                                // one LM628 sample (1/640 s)
//!     let out = bus.dac_code(0).unwrap();          // the 12-bit DAC code → your motor model
//!     let _ = out;
//!     bus.chip_mut(0).unwrap().add_counts(0);      // encoder counts from your plant
//! }
//! assert_eq!(drv.read_desired_position(&mut bus).unwrap(), 1000);
//! assert!(drv.read_status(&mut bus) & status::TRAJECTORY_COMPLETE != 0);
//! # }
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

pub mod adc;
pub mod bus;
pub mod dio;
pub mod isreg;
pub mod lm628;
#[cfg(feature = "emulator")]
pub mod log;
pub mod pit;
#[cfg(feature = "trace")]
pub mod trace;
pub mod units;
#[cfg(feature = "emulator")]
pub mod xtbus;

pub use bus::{IoBus, PortDevice};
#[cfg(feature = "emulator")]
pub use xtbus::{BusConfigError, BusDevice, XtBus, XtBusConfig};
