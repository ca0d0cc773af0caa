//! The per-cycle state record (docs/architecture.md "Processes and data"): `#[repr(C)]`, `Copy`,
//! fixed-size numeric fields only, so it can be published zero-copy.

/// Operating mode, integer-coded in [`StateRecord::mode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u32)]
pub enum Mode {
    /// Not started yet (before [`crate::Firmware::startup`]).
    #[default]
    Off = 0,
    /// Holding the current position (LM628 position mode), no motion.
    Idle = 1,
    /// Joint point-to-point move (LM628 position mode, trapezoid).
    JointPtp = 2,
    /// Cartesian point-to-point move through the IK (then as `JointPtp`).
    CartesianPtp = 3,
    /// Cartesian path (line, circle) by velocity control (LM628 velocity mode).
    CartesianPath = 4,
    /// §5.1: 1-DOF force control along z through joint 3 (LM628 position mode).
    ForceZ1Dof = 5,
    /// §5.2: three adaptive impedance axes (LM628 velocity mode), optionally along a path.
    Force3Axis = 6,
    /// The PID external force control baseline (Fig. 5.10), velocity mode.
    PidForce = 7,
    /// Stopping or stopped after [`crate::Firmware::request_stop`] (no fault).
    Stopped = 8,
    /// Stopped by the supervisor; a fault is latched.
    Fault = 9,
    /// External setpoints ([`crate::Command::External`]): `XC` from outside each cycle.
    External = 10,
}

impl Mode {
    /// The integer code.
    #[must_use]
    pub const fn code(self) -> u32 {
        self as u32
    }

    /// `true` for the force-control modes.
    #[must_use]
    pub const fn is_force(self) -> bool {
        matches!(
            self,
            Self::ForceZ1Dof | Self::Force3Axis | Self::PidForce | Self::External
        )
    }
}

/// Bits of [`StateRecord::flags`].
pub mod flags {
    /// Contact detected on axis x (3-axis) …
    pub const CONTACT_X: u32 = 1 << 0;
    /// … on y …
    pub const CONTACT_Y: u32 = 1 << 1;
    /// … on z (or the 1-DOF axis).
    pub const CONTACT_Z: u32 = 1 << 2;
    /// The current motion (PTP or path) has finished.
    pub const MOTION_DONE: u32 = 1 << 3;
    /// The velocity resolution used the damped fallback (near a singularity).
    pub const DAMPED: u32 = 1 << 4;
    /// The motors were turned off by the firmware.
    pub const MOTORS_OFF: u32 = 1 << 5;
    /// A stop (smooth/abrupt/motor off) was issued in this cycle.
    pub const STOP_ISSUED: u32 = 1 << 6;
    /// The force-control path (slide/circle) is running.
    pub const PATH_RUNNING: u32 = 1 << 7;
    /// The servo-power enable output (`PortMap::servo_enable_line`) is low: the power
    /// stages are de-energised whatever the LM628s command.
    pub const SERVO_POWER_OFF: u32 = 1 << 8;
}

/// Element type of a [`StateRecord`] field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elem {
    /// `f64` (physical quantities; the unit is in the name).
    F64,
    /// `u64` (counters).
    U64,
    /// `u32` (codes, bit sets, words).
    U32,
}

/// One field of [`StateRecord`], in declaration (= memory) order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldInfo {
    /// Field name, with its unit (`x_mm`, `force_n`, …).
    pub name: &'static str,
    /// Element type.
    pub elem: Elem,
    /// Number of elements (1 for a scalar).
    pub len: usize,
    /// `true` for a scalar, `false` for an array (even of length 1).
    pub scalar: bool,
    /// Short description with the unit (the MCAP schema's `description`).
    pub description: &'static str,
}

/// The value of one field, as a slice (a scalar is a slice of length 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FieldValue<'a> {
    /// `f64` elements.
    F64(&'a [f64]),
    /// `u64` elements.
    U64(&'a [u64]),
    /// `u32` elements.
    U32(&'a [u32]),
}

/// Sees every field of a record in declaration order ([`StateRecord::visit`]).
pub trait FieldVisitor {
    /// One field and its value.
    fn field(&mut self, info: &FieldInfo, value: FieldValue<'_>);
}

/// How a field type presents itself to the field table (implemented for the five field types
/// the record uses).
pub trait RecordField {
    /// Element type.
    const ELEM: Elem;
    /// Number of elements.
    const LEN: usize;
    /// Scalar or array.
    const SCALAR: bool;
    /// The value as a slice.
    fn value(&self) -> FieldValue<'_>;
}

impl RecordField for f64 {
    const ELEM: Elem = Elem::F64;
    const LEN: usize = 1;
    const SCALAR: bool = true;
    fn value(&self) -> FieldValue<'_> {
        FieldValue::F64(core::slice::from_ref(self))
    }
}

impl RecordField for u64 {
    const ELEM: Elem = Elem::U64;
    const LEN: usize = 1;
    const SCALAR: bool = true;
    fn value(&self) -> FieldValue<'_> {
        FieldValue::U64(core::slice::from_ref(self))
    }
}

impl RecordField for u32 {
    const ELEM: Elem = Elem::U32;
    const LEN: usize = 1;
    const SCALAR: bool = true;
    fn value(&self) -> FieldValue<'_> {
        FieldValue::U32(core::slice::from_ref(self))
    }
}

impl<const N: usize> RecordField for [f64; N] {
    const ELEM: Elem = Elem::F64;
    const LEN: usize = N;
    const SCALAR: bool = false;
    fn value(&self) -> FieldValue<'_> {
        FieldValue::F64(self)
    }
}

impl<const N: usize> RecordField for [u32; N] {
    const ELEM: Elem = Elem::U32;
    const LEN: usize = N;
    const SCALAR: bool = false;
    fn value(&self) -> FieldValue<'_> {
        FieldValue::U32(self)
    }
}

/// Declares [`StateRecord`] and generates its field table and visitor from one list.
macro_rules! state_record {
    (
        $(#[$meta:meta])*
        pub struct StateRecord {
            $( $(#[doc = $doc:literal])* $name:ident : $ty:ty => $desc:literal ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, PartialEq, Default)]
        pub struct StateRecord {
            $( $(#[doc = $doc])* pub $name: $ty, )*
        }

        impl StateRecord {
            /// Every field in declaration order (see [`FieldInfo`]).
            pub const FIELDS: &'static [FieldInfo] = &[
                $( FieldInfo {
                    name: stringify!($name),
                    elem: <$ty as RecordField>::ELEM,
                    len: <$ty as RecordField>::LEN,
                    scalar: <$ty as RecordField>::SCALAR,
                    description: $desc,
                }, )*
            ];

            /// Shows every field with its value to `v`, in [`Self::FIELDS`] order.
            pub fn visit<V: FieldVisitor + ?Sized>(&self, v: &mut V) {
                let mut i = 0;
                $(
                    v.field(&Self::FIELDS[i], RecordField::value(&self.$name));
                    i += 1;
                )*
                let _ = i;
            }
        }
    };
}

state_record! {
/// Everything one cycle computed. Axis arrays are `[x, y, z]` in base axes (mm, N); in
/// [`Mode::ForceZ1Dof`] index 2 holds the 1-DOF axis of (4.1)–(4.4) instead (thesis `X`, mm
/// **downwards** from the `q3 = 0` height; force positive = pressing).
///
/// Forces follow one convention: the force **the tool exerts on the environment**, base axes
/// (pressing down on a table gives `F_z < 0`).
///
/// The field list is written once, here: [`StateRecord::FIELDS`] (name, element type, length,
/// the short description with its unit that the MCAP schema carries) and
/// [`StateRecord::visit`] are generated from it, and every other form of the record (the
/// MCAP state message and its schema, the iceoryx2 payload, [`StateDigest`]) is derived from
/// those two.
pub struct StateRecord {
    /// Firmware time at the start of this cycle, s (cycle number × period).
    time_s: f64 => "firmware time of the cycle start, s",
    /// Joint angles `q` from the read-back motor positions, rad.
    q_rad: [f64; 5] => "joint angles q1..q5, rad",
    /// Motor angles `M` read back (RDRP), motor degrees.
    motor_deg: [f64; 5] => "motor angles read back, motor degrees",
    /// Tool-point position `X` (FK of `q`), mm, base axes.
    x_mm: [f64; 3] => "tool point X (x, y, z), firmware FK of the read-back joints, mm",
    /// Tool orientation, roll–pitch–yaw `(ψx, ψy, ψz)` of (2.30), rad.
    rpy_rad: [f64; 3] => "tool roll-pitch-yaw (2.30), rad",
    /// Desired trajectory (path point or approach ramp), mm.
    x_desired_mm: [f64; 3] => "desired trajectory, mm",
    /// Control trajectory `XC` sent to the position loop, mm.
    xc_mm: [f64; 3] => "control trajectory XC, mm",
    /// Adaptive reference `xR` (3.8), mm.
    x_ref_mm: [f64; 3] => "adaptive reference xR (3.8), mm",
    /// JR3 reading after scaling, before taring: Fx, Fy, Fz (N), Mz (N·m).
    force_raw_n: [f64; 4] => "JR3 Fx, Fy, Fz (N), Mz (N m), untared",
    /// Tared, sign-corrected, gravity-compensated force in base axes, N, and Mz, N·m.
    force_n: [f64; 4] => "tared, gravity-compensated Fx, Fy, Fz (N), Mz (N m)",
    /// Butterworth-filtered force `F`, N.
    force_filtered_n: [f64; 3] => "filtered force F, N",
    /// Reference force `fR`, N.
    force_ref_n: [f64; 3] => "reference force fR, N",
    /// Force error `e = fR − F` (3.3), N.
    e_n: [f64; 3] => "force error e = fR - F (3.3), N",
    /// Reference-model output `em` (3.10), N.
    em_n: [f64; 3] => "reference-model output em (3.10), N",
    /// Adaptive `f(t)` (3.38), mm.
    f_mm: [f64; 3] => "adaptive f (3.38), mm",
    /// Adaptive `kp(t)`, mm/N.
    kp_mm_per_n: [f64; 3] => "adaptive kp, mm/N",
    /// Adaptive `kd(t)`, mm·s/N.
    kd_mm_s_per_n: [f64; 3] => "adaptive kd, mm s/N",
    /// Commanded motor rates (velocity modes) or 0, motor deg/s.
    motor_rate_cmd_deg_s: [f64; 5] => "commanded motor rates, deg/s",
    /// Commanded motor positions (position modes: the LTRJ target), motor degrees.
    motor_target_deg: [f64; 5] => "commanded motor positions, deg",
    /// Normalised manipulability μ of the last velocity resolution (0…1).
    manipulability: f64 => "normalised manipulability (0..1)",
    /// Compute time of this cycle measured with the 8253 (latch at start and end), s.
    compute_time_s: f64 => "cycle compute time (8253), s",
    /// Time since the previous cycle's start measured with the 8253, s (0 in the first cycle;
    /// modulo the counter period of 54.9 ms).
    period_measured_s: f64 => "measured cycle period (8253), s",
    /// Cycle number since start-up.
    cycle: u64 => "firmware cycle number",
    /// Total faults logged since start-up.
    faults_total: u64 => "faults logged since start-up",
    /// [`Mode`] code.
    mode: u32 => "firmware mode code",
    /// Latched fault bits (bit = [`crate::FaultKind`] discriminant).
    fault_bits: u32 => "latched fault bits",
    /// Faults detected in this cycle (bits as `fault_bits`).
    new_fault_bits: u32 => "faults new in this cycle",
    /// Flags, see [`flags`].
    flags: u32 => "flag bits (firmware::flags)",
    /// LM628 velocity words sent this cycle (16.16 counts/sample).
    velocity_word: [u32; 5] => "LM628 velocity words",
    /// LM628 status bytes read back this cycle.
    lm628_status: [u32; 5] => "LM628 status bytes",
    /// The 32 DIO input lines read this cycle (the firmware's own output lines, the
    /// servo-power enable, masked out).
    dio_inputs: u32 => "DIO input lines",
    /// Compute time in 8253 ticks (1.19318 MHz).
    compute_ticks: u32 => "compute time, 8253 ticks",
}
}

/// A 64-bit FNV-1a digest of a stream of [`StateRecord`]s: every field's elements, in
/// [`StateRecord::FIELDS`] order, as little-endian bytes (`f64` by its bit pattern, so `-0.0`,
/// `0.0` and each NaN differ). Two builds that compute the same bits give the same digest,
/// whatever the platform; allocation-free and `no_std`.
///
/// ```
/// use firmware::{StateDigest, StateRecord};
/// let mut a = StateDigest::new();
/// let mut r = StateRecord::default();
/// a.push(&r);
/// r.xc_mm[2] = f64::from_bits(1); // the smallest change anywhere changes the digest
/// let mut b = StateDigest::new();
/// b.push(&r);
/// assert_ne!(a.value(), b.value());
/// assert_eq!((a.records(), a.hex().len()), (1, 16));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateDigest {
    hash: u64,
    records: u64,
}

impl Default for StateDigest {
    fn default() -> Self {
        Self::new()
    }
}

impl StateDigest {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// The digest of no record.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            hash: Self::OFFSET,
            records: 0,
        }
    }

    /// Adds one record.
    pub fn push(&mut self, rec: &StateRecord) {
        rec.visit(self);
        self.records += 1;
    }

    /// The digest so far.
    #[must_use]
    pub const fn value(&self) -> u64 {
        self.hash
    }

    /// Records added so far.
    #[must_use]
    pub const fn records(&self) -> u64 {
        self.records
    }

    /// The digest as 16 lower-case hex digits.
    #[must_use]
    pub fn hex(&self) -> [u8; 16] {
        let mut out = [0u8; 16];
        for (i, o) in out.iter_mut().enumerate() {
            let nibble = (self.hash >> (60 - 4 * i)) & 0xF;
            *o = b"0123456789abcdef"[nibble as usize];
        }
        out
    }

    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.hash ^= u64::from(x);
            self.hash = self.hash.wrapping_mul(Self::PRIME);
        }
    }
}

impl FieldVisitor for StateDigest {
    fn field(&mut self, _info: &FieldInfo, value: FieldValue<'_>) {
        match value {
            FieldValue::F64(v) => v
                .iter()
                .for_each(|x| self.bytes(&x.to_bits().to_le_bytes())),
            FieldValue::U64(v) => v.iter().for_each(|x| self.bytes(&x.to_le_bytes())),
            FieldValue::U32(v) => v.iter().for_each(|x| self.bytes(&x.to_le_bytes())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_is_plain_data_without_padding_surprises() {
        // 8-byte fields first, then 4-byte ones, an even number of u32 → no tail padding.
        let f64s = 1 + 5 + 5 + 3 * 5 + 4 * 2 + 3 * 7 + 5 * 2 + 3;
        let u64s = 2;
        let u32s = 4 + 5 + 5 + 2;
        assert_eq!(
            core::mem::size_of::<StateRecord>(),
            8 * (f64s + u64s) + 4 * u32s
        );
        assert_eq!(core::mem::align_of::<StateRecord>(), 8);
        assert_eq!(Mode::Force3Axis.code(), 6);
        assert!(Mode::PidForce.is_force() && !Mode::CartesianPath.is_force());
    }

    #[test]
    fn the_field_table_covers_the_struct_exactly_in_memory_order() {
        // sizes: the table accounts for every byte of the struct (no field missing or extra)
        let bytes: usize = StateRecord::FIELDS
            .iter()
            .map(|f| {
                f.len
                    * match f.elem {
                        Elem::F64 | Elem::U64 => 8,
                        Elem::U32 => 4,
                    }
            })
            .sum();
        assert_eq!(bytes, core::mem::size_of::<StateRecord>());
        // names are unique, carry a unit or are codes, and visit() shows them in table order
        struct Names(usize, bool);
        impl FieldVisitor for Names {
            fn field(&mut self, info: &FieldInfo, value: FieldValue<'_>) {
                let f = &StateRecord::FIELDS[self.0];
                let len = match value {
                    FieldValue::F64(v) => v.len(),
                    FieldValue::U64(v) => v.len(),
                    FieldValue::U32(v) => v.len(),
                };
                self.1 &= info == f && len == f.len && !f.description.is_empty();
                self.0 += 1;
            }
        }
        let mut n = Names(0, true);
        StateRecord::default().visit(&mut n);
        assert!(n.1 && n.0 == StateRecord::FIELDS.len());
        for (i, a) in StateRecord::FIELDS.iter().enumerate() {
            assert!(StateRecord::FIELDS[..i].iter().all(|b| b.name != a.name));
        }
        let f64_fields = StateRecord::FIELDS.iter().filter(|f| f.elem == Elem::F64);
        assert!(f64_fields.clone().all(|f| {
            [
                "_s",
                "_rad",
                "_deg",
                "_mm",
                "_n",
                "_deg_s",
                "_mm_per_n",
                "_mm_s_per_n",
            ]
            .iter()
            .any(|u| f.name.ends_with(u))
                || f.name == "manipulability"
        }));
    }

    #[test]
    fn the_digest_sees_every_field_bit() {
        let base = {
            let mut d = StateDigest::new();
            d.push(&StateRecord::default());
            d.value()
        };
        let r = StateRecord {
            compute_ticks: 1, // the last field
            ..StateRecord::default()
        };
        let mut d = StateDigest::new();
        d.push(&r);
        assert_ne!(d.value(), base);
        let r = StateRecord {
            time_s: -0.0, // the first field, sign bit only
            ..StateRecord::default()
        };
        let mut d = StateDigest::new();
        d.push(&r);
        assert_ne!(d.value(), base);
        // FNV-1a of nothing is the offset basis
        assert_eq!(StateDigest::new().value(), 0xcbf2_9ce4_8422_2325);
        assert_eq!(&StateDigest::new().hex(), b"cbf29ce484222325");
    }
}
