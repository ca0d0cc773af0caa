//! The 8-bit I/O port bus seen by the controller PC.
//!
//! [`IoBus`] is the only thing the drivers need: an 8-bit `in`/`out` on a 16-bit port address,
//! exactly like `inb`/`outb` on the real PC. The emulated XT bus
//! ([`XtBus`](crate::XtBus), feature `emulator`) implements it, and so could a thin wrapper over the
//! real port instructions on a bare-metal PC.

/// An 8-bit I/O port bus (the PC-XT bus of the 1995 controller).
///
/// Implementations must never panic: an access to a port where nothing answers reads `0xFF`
/// (open bus) and a write there is dropped.
pub trait IoBus {
    /// Reads one byte from `port` (an `inb`).
    fn read_u8(&mut self, port: u16) -> u8;

    /// Writes one byte to `port` (an `outb`).
    fn write_u8(&mut self, port: u16, value: u8);

    /// Writes a 16-bit word to one port as two bytes, **high byte first** (the LM628 data-port
    /// order, docs/reference/hardware.md §1.1).
    fn write_word_msb_first(&mut self, port: u16, value: u16) {
        self.write_u8(port, (value >> 8) as u8);
        self.write_u8(port, value as u8);
    }

    /// Reads a 16-bit word from one port as two bytes, **high byte first** (LM628 data port).
    fn read_word_msb_first(&mut self, port: u16) -> u16 {
        let hi = self.read_u8(port);
        let lo = self.read_u8(port);
        u16::from_be_bytes([hi, lo])
    }

    /// Reads a little-endian 16-bit value from two consecutive ports: `port` is the low byte,
    /// `port + 1` the high byte (the usual PC-card register pair, e.g. the A/D result).
    fn read_u16_le_pair(&mut self, port: u16) -> u16 {
        let lo = self.read_u8(port);
        let hi = self.read_u8(port.wrapping_add(1));
        u16::from_le_bytes([lo, hi])
    }
}

impl<B: IoBus + ?Sized> IoBus for &mut B {
    fn read_u8(&mut self, port: u16) -> u8 {
        (**self).read_u8(port)
    }
    fn write_u8(&mut self, port: u16, value: u8) {
        (**self).write_u8(port, value);
    }
}

/// A device that occupies a contiguous block of I/O ports and sees the bus time.
///
/// Offsets are relative to the device's base address; `now_ns` is the bus time of the access.
/// Every emulated device implements it, so one conformance suite can drive them all.
pub trait PortDevice {
    /// Number of consecutive ports the device decodes.
    fn port_count(&self) -> u16;

    /// Reads the port at `offset` (< `port_count()`) at bus time `now_ns`.
    fn read_port(&mut self, offset: u16, now_ns: u64) -> u8;

    /// Writes the port at `offset` (< `port_count()`) at bus time `now_ns`.
    fn write_port(&mut self, offset: u16, value: u8, now_ns: u64);
}
