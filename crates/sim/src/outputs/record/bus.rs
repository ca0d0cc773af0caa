//! The bus channel of `run.mcap`: `/irb6/v<i>/bus`, one message per trace segment (the
//! firmware's start-up, each set-up cycle, each experiment cycle) in the binary encoding of
//! `hal_isreg::trace` (byte layout: `docs/bus-trace.md`). Schema [`BUS_SCHEMA_NAME`] with
//! encoding [`BUS_SCHEMA_ENCODING`] (its data is the layout in words), message encoding
//! [`BUS_MESSAGE_ENCODING`]. Log time = the segment's bus time (ns since the variant's twin
//! started), never decreasing. Created at the variant's first segment, so a run without bus
//! recording has no such channel.

use std::collections::BTreeMap;

use hal_isreg::trace::{ACCESS_BYTES, HEADER_BYTES, decode_segment};

/// Schema name of the bus channel.
pub const BUS_SCHEMA_NAME: &str = "irb6.BusSegment";
/// Schema encoding of the bus channel (not a well-known MCAP encoding: the layout is ours).
pub const BUS_SCHEMA_ENCODING: &str = "irb6.bus";
/// Message encoding of the bus channel (version 1 of the trace layout).
pub const BUS_MESSAGE_ENCODING: &str = "irb6.bus.v1";
/// The schema data: the byte layout (little-endian) in words; `docs/bus-trace.md` in full.
pub const BUS_SCHEMA: &str = "irb6 bus trace segment v1, little-endian: u8 kind (0 startup, \
1 setup cycle, 2 experiment cycle), u8 flags (bit 0 overflow), u16 version = 1, u32 cycle \
index, u64 bus time of the segment start ns, u32 n; then n accesses of 8 bytes: u16 port, \
u8 direction (0 read, 1 write), u8 value, u32 time since the segment start ns";

/// The topic of variant `index`'s bus channel.
#[must_use]
pub fn bus_topic(index: usize) -> String {
    format!("/irb6/v{index}/bus")
}

/// The bus channel's state in the writer.
#[derive(Debug, Default)]
pub(super) struct BusChannel {
    schema: Option<u16>,
    channel: Option<u16>,
    seq: u32,
    last_t_ns: u64,
    /// Messages written (all variants).
    pub(super) messages: u64,
}

impl BusChannel {
    /// A new variant: its channel is created at its first segment.
    pub(super) fn begin(&mut self) {
        self.channel = None;
        self.seq = 0;
        self.last_t_ns = 0;
    }

    /// Writes every segment of `bytes` (whole segments, as `crate::experiments::buslog`
    /// encodes them) as one message each on variant `variant`'s channel.
    pub(super) fn write(
        &mut self,
        w: &mut super::chan::McapW,
        variant: usize,
        mut bytes: &[u8],
    ) -> Result<(), String> {
        while !bytes.is_empty() {
            let (h, _) = decode_segment(bytes).map_err(|e| e.to_string())?;
            let len = HEADER_BYTES + h.count as usize * ACCESS_BYTES;
            let (seg, rest) = bytes.split_at(len);
            bytes = rest;
            let ch = self.channel(w, variant)?;
            let t = h.t_ns.max(self.last_t_ns);
            self.last_t_ns = t;
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ch,
                    sequence: self.seq,
                    log_time: t,
                    publish_time: t,
                },
                seg,
            )
            .map_err(|e| e.to_string())?;
            self.seq = self.seq.wrapping_add(1);
            self.messages += 1;
        }
        Ok(())
    }

    fn channel(&mut self, w: &mut super::chan::McapW, variant: usize) -> Result<u16, String> {
        if let Some(c) = self.channel {
            return Ok(c);
        }
        let schema = match self.schema {
            Some(s) => s,
            None => {
                let s = w
                    .add_schema(BUS_SCHEMA_NAME, BUS_SCHEMA_ENCODING, BUS_SCHEMA.as_bytes())
                    .map_err(|e| e.to_string())?;
                self.schema = Some(s);
                s
            }
        };
        let c = w
            .add_channel(
                schema,
                &bus_topic(variant),
                BUS_MESSAGE_ENCODING,
                &BTreeMap::new(),
            )
            .map_err(|e| e.to_string())?;
        self.channel = Some(c);
        Ok(c)
    }
}
