//! The CDR encoding of ROS 2 messages (MCAP message encoding `cdr`, as rosbag2 writes it with
//! Fast DDS): the 4-byte encapsulation header `00 01 00 00` (plain CDR, little-endian), then
//! every primitive aligned to its own size (at most 8) counted from the byte after the header;
//! a string is a `u32` length that includes the terminating NUL, the UTF-8 bytes and the NUL;
//! a sequence is a `u32` element count and the elements; a fixed array is its elements only.

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A CDR message being written into a reused buffer.
pub struct Cdr<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> Cdr<'a> {
    /// Starts a message in `buf` (cleared first, then the encapsulation header).
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        buf.clear();
        buf.extend_from_slice(&CDR_LE_HEADER);
        Self { buf }
    }

    /// Pads with zeros to a multiple of `n` bytes after the header.
    fn align(&mut self, n: usize) {
        let off = self.buf.len() - CDR_LE_HEADER.len();
        let pad = (n - off % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// A `uint8`.
    pub fn u8(&mut self, x: u8) {
        self.buf.push(x);
    }

    /// A `uint32`.
    pub fn u32(&mut self, x: u32) {
        self.align(4);
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// An `int32`.
    pub fn i32(&mut self, x: i32) {
        self.align(4);
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// A `uint64`.
    pub fn u64(&mut self, x: u64) {
        self.align(8);
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// A `float64` (any bit pattern: a NaN is written as it is).
    pub fn f64(&mut self, x: f64) {
        self.align(8);
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// A `string`: length with the NUL, bytes, NUL.
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// The element count of a sequence (`T[]`).
    pub fn seq_len(&mut self, n: usize) {
        self.u32(n as u32);
    }

    /// A `float64[]` sequence.
    pub fn f64_seq(&mut self, xs: &[f64]) {
        self.seq_len(xs.len());
        xs.iter().for_each(|&x| self.f64(x));
    }

    /// A `builtin_interfaces/Time` of `t_ns` nanoseconds (`int32 sec`, `uint32 nanosec`).
    pub fn time(&mut self, t_ns: u64) {
        let sec = (t_ns / 1_000_000_000).min(i32::MAX as u64) as i32;
        self.i32(sec);
        self.u32((t_ns % 1_000_000_000) as u32);
    }

    /// A `std_msgs/Header`: stamp and frame id.
    pub fn header(&mut self, t_ns: u64, frame_id: &str) {
        self.time(t_ns);
        self.string(frame_id);
    }

    /// A `geometry_msgs/Vector3` (or a point, x y z).
    pub fn vector3(&mut self, v: [f64; 3]) {
        v.iter().for_each(|&x| self.f64(x));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_counts_from_after_the_header_and_strings_carry_their_nul() {
        let mut b = Vec::new();
        let mut c = Cdr::new(&mut b);
        c.u8(7);
        c.f64(1.5);
        c.string("ab");
        c.u8(1);
        c.u32(9);
        assert_eq!(&b[..4], &CDR_LE_HEADER);
        assert_eq!(b[4], 7);
        assert_eq!(&b[5..12], &[0; 7]); // pad to 8 after the header
        assert_eq!(&b[12..20], &1.5f64.to_le_bytes());
        assert_eq!(&b[20..24], &3u32.to_le_bytes()); // "ab" + NUL
        assert_eq!(&b[24..27], b"ab\0");
        assert_eq!(b[27], 1);
        assert_eq!(&b[28..32], &9u32.to_le_bytes()); // offset 24 after the header: aligned
        assert_eq!(b.len(), 32);
    }

    #[test]
    fn time_splits_seconds_and_nanoseconds() {
        let mut b = Vec::new();
        Cdr::new(&mut b).time(3_667_000_001);
        assert_eq!(&b[4..8], &3i32.to_le_bytes());
        assert_eq!(&b[8..12], &667_000_001u32.to_le_bytes());
    }
}
