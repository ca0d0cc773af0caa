//! Encoder emulation of the AD2S90: A/B quadrature (1024 lines, i.e. one A/B edge per 12-bit
//! LSB = 4096 edges per revolution) and the north marker NM.

/// Counts (LSB, A/B edges) per revolution: 1024 lines × 4.
pub const EDGES_PER_REV: i64 = 4096;

/// Which channel leads for increasing angle. The AD2S90 datasheet page that would say this was
/// not available: **UNVERIFIED**; the default follows later AD parts (B leads A).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EncoderPhasing {
    /// For increasing angle B changes first: (A,B) = 00 → 01 → 11 → 10 → 00. Default (UNVERIFIED).
    #[default]
    BLeadsA,
    /// For increasing angle A changes first: (A,B) = 00 → 10 → 11 → 01 → 00.
    ALeadsB,
}

/// Width of the north-marker pulse, selected by the NMC pin [S5 p.5].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NmWidth {
    /// 90° of an encoder cycle = 1 count (NMC at VDD, or unconnected). Default.
    #[default]
    Deg90,
    /// 180° = 2 counts (NMC at 0 V).
    Deg180,
    /// 360° = 4 counts (NMC at VSS).
    Deg360,
}

impl NmWidth {
    /// Pulse width in counts (LSB).
    #[must_use]
    pub const fn counts(self) -> i64 {
        match self {
            Self::Deg90 => 1,
            Self::Deg180 => 2,
            Self::Deg360 => 4,
        }
    }
}

/// Encoder-emulation configuration.
///
/// The NM pulse is high while the counter (mod 4096) is in `[0, width)`, so it starts exactly
/// at angle 0 and always contains the state A = B = 0 that the LM628 needs to recognise an
/// index. Where the real chip places a 180°/360° pulse relative to 0 is UNVERIFIED.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EncoderConfig {
    /// Quadrature phasing (default B leads A, UNVERIFIED).
    pub phasing: EncoderPhasing,
    /// North-marker width (default 90°).
    pub nm_width: NmWidth,
}

/// Logic levels of the three encoder outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncoderLevels {
    /// Channel A.
    pub a: bool,
    /// Channel B.
    pub b: bool,
    /// North marker (one pulse per revolution at angle 0).
    pub nm: bool,
}

impl EncoderConfig {
    /// Output levels when the up/down counter holds `count` (multi-turn counts).
    #[inline]
    #[must_use]
    pub fn levels(&self, count: i64) -> EncoderLevels {
        let (a, b) = match (self.phasing, count.rem_euclid(4)) {
            (_, 0) => (false, false),
            (EncoderPhasing::BLeadsA, 1) | (EncoderPhasing::ALeadsB, 3) => (false, true),
            (_, 2) => (true, true),
            _ => (true, false),
        };
        EncoderLevels {
            a,
            b,
            nm: count.rem_euclid(EDGES_PER_REV) < self.nm_width.counts(),
        }
    }
}

/// One transition of the encoder outputs (exactly one of A/B toggles; NM may change with it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderEdge {
    /// Time of the edge after the start of the step, seconds (in `[0, dt]`), from a linear
    /// interpolation of the VCO phase over the step.
    pub t_offset_s: f64,
    /// Counter value after the edge.
    pub count: i64,
    /// `true` if the counter went up.
    pub up: bool,
    /// Output levels after the edge.
    pub levels: EncoderLevels,
}

/// Iterator over the encoder edges produced during one converter step (no allocation).
///
/// Edges are generated from the counter values before and after the step, so the sequence is
/// exact in number and order; if the VCO phase crossed an LSB boundary and came back within
/// the same step, that pair of edges (net zero) is not reported.
#[derive(Debug, Clone, Copy)]
pub struct EncoderEdges {
    pub(crate) next: i64,
    pub(crate) end: i64,
    pub(crate) phi0_lsb: f64,
    pub(crate) phi1_lsb: f64,
    pub(crate) dt_s: f64,
    pub(crate) cfg: EncoderConfig,
}

impl Iterator for EncoderEdges {
    type Item = EncoderEdge;

    fn next(&mut self) -> Option<EncoderEdge> {
        if self.next == self.end {
            return None;
        }
        let up = self.end > self.next;
        let dphi = self.phi1_lsb - self.phi0_lsb;
        let (boundary, count) = if up {
            (self.next + 1, self.next + 1)
        } else {
            (self.next, self.next - 1)
        };
        let frac = if dphi == 0.0 {
            1.0
        } else {
            ((boundary as f64 - self.phi0_lsb) / dphi).clamp(0.0, 1.0)
        };
        self.next = count;
        Some(EncoderEdge {
            t_offset_s: frac * self.dt_s,
            count,
            up,
            levels: self.cfg.levels(count),
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = usize::try_from(self.end.abs_diff(self.next)).unwrap_or(usize::MAX);
        (n, Some(n))
    }
}

impl ExactSizeIterator for EncoderEdges {}
