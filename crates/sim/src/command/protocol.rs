//! The wire types of a command and its reply (`#[repr(C)]`, little-endian, alignment 8, no
//! padding; pinned by the tests below), the `kind` and `reason` codes, and the reply's text
//! field. The same types go over iceoryx2 (`crate::live`) and into the recorder.

/// `kind` codes of [`Irb6CommandV1`].
pub mod kind {
    /// Pressing force along −z, N (`values[0]`).
    pub const SET_FORCE: u32 = 1;
    /// Reference force per axis, base axes, N (`values[0..3]`).
    pub const SET_FORCE_AXES: u32 = 2;
    /// Impedance of axis `arg`: `M, B, K` (`values[0..3]`).
    pub const SET_IMPEDANCE: u32 = 3;
    /// Gains and reference model of axis `arg` (`values[0..10]`).
    pub const SET_GAINS: u32 = 4;
    /// Stop (`arg` = 0 smooth, 1 abrupt, 2 motor off).
    pub const STOP: u32 = 5;
}

/// `reason` codes of [`Irb6CommandReplyV1`] (0 = accepted).
pub mod reason {
    /// Accepted.
    pub const NONE: u32 = 0;
    /// A value is NaN or ±∞.
    pub const NON_FINITE: u32 = 1;
    /// A value is outside its documented interval.
    pub const OUT_OF_RANGE: u32 = 2;
    /// The gains violate the Lyapunov condition (3.31) `wp/wd < 2ζω`.
    pub const LYAPUNOV: u32 = 3;
    /// Another force-controller configuration error.
    pub const CONTROLLER: u32 = 4;
    /// The firmware refused it (e.g. not in force control).
    pub const FIRMWARE: u32 = 5;
    /// Unknown `kind`.
    pub const UNKNOWN_KIND: u32 = 6;
    /// `arg` is not a valid axis or stop kind.
    pub const BAD_ARG: u32 = 7;
}

#[allow(unsafe_code)] // the `ZeroCopySend` derive emits an `unsafe impl` (plain-data check)
mod payload {
    use iceoryx2::prelude::ZeroCopySend;

    /// A command request (module docs: layout and kinds).
    #[repr(C)]
    #[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
    #[type_name("Irb6CommandV1")]
    pub struct Irb6CommandV1 {
        /// Sender's sequence number, echoed in the reply.
        pub seq: u64,
        /// [`super::kind`] code.
        pub kind: u32,
        /// Axis (0 x, 1 y, 2 z) or stop kind (0 smooth, 1 abrupt, 2 motor off).
        pub arg: u32,
        /// Parameters by kind (module docs).
        pub values: [f64; 10],
    }

    /// Length of [`Irb6CommandReplyV1::message`], bytes.
    pub const MESSAGE_LEN: usize = 176;

    /// The reply to one command (module docs: layout).
    #[repr(C)]
    #[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
    #[type_name("Irb6CommandReplyV1")]
    pub struct Irb6CommandReplyV1 {
        /// The request's `seq`.
        pub seq: u64,
        /// `run_seq` of the last record before the command was read.
        pub received_run_seq: u64,
        /// `run_seq` of the first record that shows the change (accepted commands).
        pub effective_run_seq: u64,
        /// That record's index in the variant's trace (CSV row, state message).
        pub effective_index: u64,
        /// The offending value (rejections), else NaN.
        pub value: f64,
        /// Smallest allowed value (range rejections), else NaN.
        pub min: f64,
        /// Largest allowed value (range rejections), else NaN.
        pub max: f64,
        /// 0 accepted, 1 rejected.
        pub status: u32,
        /// [`super::reason`] code.
        pub reason: u32,
        /// The request's `kind`.
        pub kind: u32,
        /// Variant index in the scenario.
        pub variant: u32,
        /// Human-readable outcome, UTF-8, NUL-padded.
        pub message: [u8; MESSAGE_LEN],
    }

    impl Default for Irb6CommandReplyV1 {
        fn default() -> Self {
            Self {
                seq: 0,
                received_run_seq: 0,
                effective_run_seq: 0,
                effective_index: 0,
                value: f64::NAN,
                min: f64::NAN,
                max: f64::NAN,
                status: 0,
                reason: 0,
                kind: 0,
                variant: 0,
                message: [0; MESSAGE_LEN],
            }
        }
    }

    impl Irb6CommandReplyV1 {
        /// The message text (up to the first NUL; invalid UTF-8 is cut at the last valid
        /// character).
        #[must_use]
        pub fn message_str(&self) -> &str {
            let n = self
                .message
                .iter()
                .position(|&b| b == 0)
                .unwrap_or(MESSAGE_LEN);
            match core::str::from_utf8(&self.message[..n]) {
                Ok(s) => s,
                Err(e) => core::str::from_utf8(&self.message[..e.valid_up_to()]).unwrap_or(""),
            }
        }
    }
}

pub use payload::{Irb6CommandReplyV1, Irb6CommandV1, MESSAGE_LEN};

/// Writes `args` into a reply's message buffer (UTF-8, truncated at a character boundary,
/// NUL-padded).
pub fn set_message(reply: &mut Irb6CommandReplyV1, args: std::fmt::Arguments<'_>) {
    struct Buf<'a>(&'a mut [u8], usize);
    impl std::fmt::Write for Buf<'_> {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            for ch in s.chars() {
                let mut b = [0; 4];
                let e = ch.encode_utf8(&mut b).as_bytes();
                // keep one NUL at the end
                if self.1 + e.len() >= self.0.len() {
                    return Err(std::fmt::Error);
                }
                self.0[self.1..self.1 + e.len()].copy_from_slice(e);
                self.1 += e.len();
            }
            Ok(())
        }
    }
    reply.message = [0; MESSAGE_LEN];
    let _ = std::fmt::write(&mut Buf(&mut reply.message, 0), args);
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, offset_of, size_of};

    #[test]
    fn layouts_are_documented() {
        assert_eq!(size_of::<Irb6CommandV1>(), 96);
        assert_eq!(align_of::<Irb6CommandV1>(), 8);
        assert_eq!(offset_of!(Irb6CommandV1, kind), 8);
        assert_eq!(offset_of!(Irb6CommandV1, arg), 12);
        assert_eq!(offset_of!(Irb6CommandV1, values), 16);
        assert_eq!(size_of::<Irb6CommandReplyV1>(), 248);
        assert_eq!(offset_of!(Irb6CommandReplyV1, value), 32);
        assert_eq!(offset_of!(Irb6CommandReplyV1, status), 56);
        assert_eq!(offset_of!(Irb6CommandReplyV1, variant), 68);
        assert_eq!(offset_of!(Irb6CommandReplyV1, message), 72);
    }

    #[test]
    fn reply_message_is_truncated_utf8() {
        let mut r = Irb6CommandReplyV1::default();
        set_message(&mut r, format_args!("{}", "ζ".repeat(200)));
        let s = r.message_str();
        assert!(s.len() < MESSAGE_LEN && s.chars().all(|c| c == 'ζ'));
        set_message(&mut r, format_args!("ok {}", 5));
        assert_eq!(r.message_str(), "ok 5");
    }
}
