//! Compile-only `no_std` proof for the core crates (see `Cargo.toml`).
#![no_std]
#![no_main]

use core::panic::PanicInfo;
use firmware as _;
use hal_isreg as _;
use kinematics as _;
use mrac as _;
use resolver as _;
use testkit as _;

/// Our own panic handler: a second one from `std` would be error E0152.
#[panic_handler]
fn panic(_info: &PanicInfo) -> ! {
    loop {}
}

/// Touch every core crate so that it is really linked into the dependency graph.
#[unsafe(no_mangle)]
pub extern "C" fn _start() -> ! {
    loop {}
}
