//! The AD2S90 serial read-out as an emulated device: `/CS`, `SCLK`, `DATA`.
//!
//! `/CS` going low latches the counter and enables `DATA` (high impedance while `/CS` is
//! high). Each **falling** `SCLK` edge then shifts out the next bit, MSB first: 12 angle bits,
//! then zeros [S5, datasheetandpdf p.6]. A master samples `DATA` on the rising edge (SPI mode
//! 3, `SCLK` idles high), e.g. the Linux driver reads two bytes and forms
//! `rx[0] << 4 | rx[1] >> 4`. Before the first falling edge `DATA` is driven low
//! (UNVERIFIED). Timing (SCLK ≤ 2 MHz, 600 ns from `/CS` to the first edge) is not checked.

/// State of the `DATA` pin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataLine {
    /// High impedance (`/CS` high).
    HighZ,
    /// Driven low.
    Low,
    /// Driven high.
    High,
}

/// Emulated serial interface of one converter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SerialReadout {
    cs_low: bool,
    sclk_high: bool,
    latched: u16,
    falling_edges: u8,
    data: DataLine,
}

impl Default for SerialReadout {
    fn default() -> Self {
        Self::new()
    }
}

impl SerialReadout {
    /// Idle interface: `/CS` high, `SCLK` high, `DATA` high impedance.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            cs_low: false,
            sclk_high: true,
            latched: 0,
            falling_edges: 0,
            data: DataLine::HighZ,
        }
    }

    /// Drives `/CS` (`high = true` deselects). A falling edge latches `angle_12bit` (the
    /// converter's current 12-bit angle; upper bits ignored). Returns the new `DATA` state.
    pub fn set_cs(&mut self, high: bool, angle_12bit: u16) -> DataLine {
        if !high && !self.cs_low {
            self.cs_low = true;
            self.latched = angle_12bit & 0x0FFF;
            self.falling_edges = 0;
            self.data = DataLine::Low;
        } else if high {
            self.cs_low = false;
            self.data = DataLine::HighZ;
        }
        self.data
    }

    /// Drives `SCLK`. A falling edge while selected shifts out the next bit. Returns `DATA`.
    pub fn set_sclk(&mut self, high: bool) -> DataLine {
        let falling = self.sclk_high && !high;
        self.sclk_high = high;
        if falling && self.cs_low {
            let k = self.falling_edges;
            self.falling_edges = self.falling_edges.saturating_add(1);
            let bit = k < 12 && (self.latched >> (11 - k)) & 1 == 1;
            self.data = if bit { DataLine::High } else { DataLine::Low };
        }
        self.data
    }

    /// Current `DATA` state.
    #[must_use]
    pub fn data(&self) -> DataLine {
        self.data
    }

    /// The value latched at the last `/CS` falling edge, while selected.
    #[must_use]
    pub fn latched(&self) -> Option<u16> {
        self.cs_low.then_some(self.latched)
    }
}
