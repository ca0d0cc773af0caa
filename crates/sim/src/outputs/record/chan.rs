//! A channel of `run.mcap` with its sequence numbers, and the SDK message helpers, shared by
//! the writer and its 3-D channels.

pub use super::mcap_file::Sink;

/// The MCAP writer of a recording (both profiles: [`super::mcap_file`]).
pub(super) type McapW = super::mcap_file::McapFile;

/// A channel of the file and its next sequence number.
#[derive(Clone, Copy)]
pub(super) struct Chan {
    pub(super) id: u16,
    pub(super) seq: u32,
}

impl Chan {
    pub(super) const fn new(id: u16) -> Self {
        Self { id, seq: 0 }
    }

    /// Writes one message at `t_ns` (log time = publish time) and counts it.
    pub(super) fn put(&mut self, w: &mut McapW, t_ns: u64, data: &[u8]) -> mcap::McapResult<()> {
        self.put_encoded(w, t_ns, data.len(), |b| {
            b.copy_from_slice(data);
            data.len()
        })
    }

    /// As [`Self::put`], with the payload encoded by `encode` straight into the file's chunk
    /// (a slice of `max_len` bytes; it returns the bytes written).
    #[inline]
    pub(super) fn put_encoded(
        &mut self,
        w: &mut McapW,
        t_ns: u64,
        max_len: usize,
        encode: impl FnOnce(&mut [u8]) -> usize,
    ) -> mcap::McapResult<()> {
        let h = mcap::records::MessageHeader {
            channel_id: self.id,
            sequence: self.seq,
            log_time: t_ns,
            publish_time: t_ns,
        };
        w.write_encoded(&h, max_len, encode)?;
        self.seq = self.seq.wrapping_add(1);
        Ok(())
    }
}

/// Adds the schema of an SDK message type (`foxglove::schemas`, protobuf).
pub(super) fn add_sdk_schema<T: foxglove::Encode>(w: &mut McapW) -> mcap::McapResult<u16> {
    let s = T::get_schema().unwrap_or_else(|| foxglove::Schema::new("", "", Vec::new()));
    w.add_schema(&s.name, &s.encoding, &s.data)
}

/// Encodes an SDK message into `buf` (cleared first).
pub(super) fn encode_sdk<T: foxglove::Encode>(buf: &mut Vec<u8>, m: &T) {
    buf.clear();
    let _ = m.encode(buf);
}
