//! Live state over iceoryx2 (zero-copy shared memory): `sim run NAME --live [SERVICE]`
//! publishes every controller cycle; `sim monitor SERVICE` (or any iceoryx2 subscriber, in
//! any language) reads it.
//!
//! # Service
//! Publish-subscribe, `ipc` service type, name [`default_service_name`] =
//! `irb6/<scenario>/<pid>` unless given. QoS (the creator fixes it; every side must ask for
//! the same values, [`open_service`] does):
//!
//! | setting | value |
//! |---|---|
//! | payload type name | `Irb6StateRecordV1` ([`Irb6StateRecordV1`]) |
//! | safe overflow | on: a full subscriber buffer drops its **oldest** sample |
//! | subscriber max buffer | [`SUBSCRIBER_MAX_BUFFER`] = 512 samples (≈ 2.5 s of 4.9 ms cycles) |
//! | history | 0 (a late subscriber starts with the next cycle) |
//! | max subscribers / publishers | [`MAX_SUBSCRIBERS`] = 8 / 1 |
//! | backpressure | `DiscardData` (only matters without safe overflow) |
//!
//! The publisher therefore never blocks and never waits: with nobody listening a send is a
//! copy into a loaned sample; a stalled subscriber loses its oldest samples, not the loop's
//! time. Failed loans or sends are counted ([`LiveStats`]) and reported, never fatal.
//!
//! # Payload layout
//! [`Irb6StateRecordV1`] is `#[repr(C)]`: the `firmware::StateRecord` itself (its fields in
//! order: f64 block, then u64, then u32; `StateRecord::FIELDS`), followed by `run_seq: u64` (cycle index
//! over the whole run, from 0), `contact_normal_n: f64` (the plant's true contact normal
//! force, N), `variant: u32` (index in the scenario) and `reserved: u32` (0). Size =
//! `size_of::<StateRecord>() + 24` bytes, alignment 8, no padding (pinned by a test).
//! The fields in order are `StateRecord::FIELDS` then [`LIVE_FIELDS`]; a Python
//! `ctypes.Structure` with the same fields reads it (`examples/python/live_plot.py`, checked
//! against `irb6.sim.live_state_fields()` by `tests/python/test_live.py`).
//!
//! # User header (wall clock)
//! Every sample carries the user header [`Irb6LiveHeaderV1`] (type name `Irb6LiveHeaderV1`,
//! `#[repr(C)]`, 8 bytes, alignment 8): `publish_wall_ns: u64`, the publisher's
//! `SystemTime::now()` in ns since the Unix epoch, taken just before the send. A subscriber
//! on the same machine gets the publish-to-receive latency as its own wall clock at receive
//! minus `publish_wall_ns` ([`LiveSubscriber::try_recv_stamped`]; Python:
//! `sample.user_header().contents.publish_wall_ns`, `examples/python/live_plot.py`). The
//! stamp is live-only: `run.mcap` carries no wall-clock time. Every side must declare the
//! header (iceoryx2 compares the header type like the payload type).

use std::time::{Duration, Instant};

use firmware::{Elem, FieldInfo, StateRecord};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use crate::error::SimError;
use crate::experiments::CycleObserver;
pub use crate::experiments::wall_clock_ns;
use crate::scenario::Variant;

pub use payload::{Irb6LiveHeaderV1, Irb6StateRecordV1};

/// Subscriber buffer (samples) the service is created with.
pub const SUBSCRIBER_MAX_BUFFER: usize = 512;
/// Subscribers the service is created for.
pub const MAX_SUBSCRIBERS: usize = 8;

/// The payload's fields after the record's, in layout order ([`Irb6StateRecordV1`]).
pub const LIVE_FIELDS: &[FieldInfo] = &[
    FieldInfo {
        name: "run_seq",
        elem: Elem::U64,
        len: 1,
        scalar: true,
        description: "cycle index over the whole run (all variants), from 0",
    },
    FieldInfo {
        name: "contact_normal_n",
        elem: Elem::F64,
        len: 1,
        scalar: true,
        description: "the plant's true contact normal force, N",
    },
    FieldInfo {
        name: "variant",
        elem: Elem::U32,
        len: 1,
        scalar: true,
        description: "variant index in the scenario",
    },
    FieldInfo {
        name: "reserved",
        elem: Elem::U32,
        len: 1,
        scalar: true,
        description: "always 0",
    },
];

#[allow(unsafe_code)] // `ZeroCopySend` is an `unsafe` trait (plain-data promise)
mod payload {
    use firmware::StateRecord;
    use iceoryx2::prelude::ZeroCopySend;

    /// The live payload: the firmware's [`StateRecord`] itself (so a new record field reaches
    /// the payload with no edit here) plus the run's sequence, the true contact force and the
    /// variant (module docs: layout). Field table: `StateRecord::FIELDS` then
    /// [`super::LIVE_FIELDS`].
    #[repr(C)]
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct Irb6StateRecordV1 {
        /// The firmware's record of the cycle.
        pub record: StateRecord,
        /// Cycle index over the whole run (all variants), from 0.
        pub run_seq: u64,
        /// The plant's true contact normal force, N.
        pub contact_normal_n: f64,
        /// Variant index in the scenario.
        pub variant: u32,
        /// Always 0.
        pub reserved: u32,
    }

    // SAFETY: `#[repr(C)]` plain data — `StateRecord` is `#[repr(C)]` with `f64`, `u64`,
    // `u32` fields and arrays of them only (no pointers, no references, no padding-sensitive
    // invariants), as are the four fields after it; every bit pattern is a valid value, so the
    // type can be shared across processes. The type name is the one the Python mirror uses.
    unsafe impl ZeroCopySend for Irb6StateRecordV1 {
        unsafe fn type_name() -> &'static str {
            "Irb6StateRecordV1"
        }
    }

    /// The user header of every live sample (module docs): the publisher's wall clock.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct Irb6LiveHeaderV1 {
        /// The publisher's `SystemTime::now()` just before the send, ns since the Unix epoch.
        pub publish_wall_ns: u64,
    }

    // SAFETY: `#[repr(C)]` with one `u64`: no pointers, every bit pattern valid. The type
    // name is the one the Python mirror uses.
    unsafe impl ZeroCopySend for Irb6LiveHeaderV1 {
        unsafe fn type_name() -> &'static str {
            "Irb6LiveHeaderV1"
        }
    }

    impl Irb6StateRecordV1 {
        /// Copies `r` and appends the live fields.
        #[must_use]
        pub fn new(r: &StateRecord, run_seq: u64, contact_normal_n: f64, variant: u32) -> Self {
            Self {
                record: *r,
                run_seq,
                contact_normal_n,
                variant,
                reserved: 0,
            }
        }
    }
}

/// The service of this crate's payload.
pub type LiveService = PortFactory<ipc::Service, Irb6StateRecordV1, Irb6LiveHeaderV1>;

fn live_err(e: impl std::fmt::Display) -> SimError {
    SimError::Config {
        component: "iceoryx2",
        message: e.to_string(),
    }
}

/// `irb6/<scenario>/<pid>`: unique per running process.
#[must_use]
pub fn default_service_name(scenario: &str) -> String {
    format!("irb6/{scenario}/{}", std::process::id())
}

/// A node (quiet iceoryx2 logging: errors only).
///
/// # Errors
/// [`SimError::Config`] (component `iceoryx2`) if the node cannot be created.
pub fn node() -> Result<Node<ipc::Service>, SimError> {
    set_log_level(LogLevel::Error);
    NodeBuilder::new()
        .create::<ipc::Service>()
        .map_err(live_err)
}

/// Opens or creates the service `name` with the documented QoS (module docs).
///
/// # Errors
/// [`SimError::Config`] for an invalid name or an existing service with another type or QoS.
pub fn open_service(node: &Node<ipc::Service>, name: &str) -> Result<LiveService, SimError> {
    let sn: ServiceName = name
        .try_into()
        .map_err(|e| live_err(format!("service name `{name}`: {e:?}")))?;
    node.service_builder(&sn)
        .publish_subscribe::<Irb6StateRecordV1>()
        .user_header::<Irb6LiveHeaderV1>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(SUBSCRIBER_MAX_BUFFER)
        .history_size(0)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_publishers(1)
        .open_or_create()
        .map_err(|e| live_err(format!("service `{name}`: {e:?}")))
}

/// What the publisher did.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LiveStats {
    /// The service name.
    pub service: String,
    /// Samples sent.
    pub published: u64,
    /// Cycles whose sample could not be loaned or sent (counted, never blocking).
    pub failed: u64,
}

impl std::fmt::Display for LiveStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "published {} records on iceoryx2 service `{}` ({} failed)",
            self.published, self.service, self.failed
        )
    }
}

/// Publishes every cycle (a [`CycleObserver`]); never blocks.
#[derive(Debug)]
pub struct LivePublisher {
    publisher: Publisher<ipc::Service, Irb6StateRecordV1, Irb6LiveHeaderV1>,
    _service: LiveService,
    _node: Node<ipc::Service>,
    run_seq: u64,
    variant: u32,
    stats: LiveStats,
}

impl LivePublisher {
    /// Opens (or creates) the service `name` and a publisher on it.
    ///
    /// # Errors
    /// [`SimError::Config`] (component `iceoryx2`) if the node, service or publisher fails.
    pub fn new(name: &str) -> Result<Self, SimError> {
        let node = node()?;
        let service = open_service(&node, name)?;
        let publisher = service
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .max_loaned_samples(2)
            .create()
            .map_err(|e| live_err(format!("publisher on `{name}`: {e:?}")))?;
        Ok(Self {
            publisher,
            _service: service,
            _node: node,
            run_seq: 0,
            variant: 0,
            stats: LiveStats {
                service: name.to_owned(),
                ..LiveStats::default()
            },
        })
    }

    /// Counts so far.
    #[must_use]
    pub fn stats(&self) -> &LiveStats {
        &self.stats
    }
}

impl CycleObserver for LivePublisher {
    fn begin_variant(&mut self, index: usize, _variant: &Variant) {
        self.variant = u32::try_from(index).unwrap_or(u32::MAX);
    }
    fn cycle(&mut self, rec: &StateRecord, contact_normal_n: f64) {
        let p = Irb6StateRecordV1::new(rec, self.run_seq, contact_normal_n, self.variant);
        self.run_seq += 1;
        let ok = match self.publisher.loan_uninit() {
            Ok(mut s) => {
                s.user_header_mut().publish_wall_ns = wall_clock_ns();
                s.write_payload(p).send().is_ok()
            }
            Err(_) => false,
        };
        if ok {
            self.stats.published += 1;
        } else {
            self.stats.failed += 1;
        }
    }
}

/// A subscriber of a live run (`sim monitor`, tests).
#[derive(Debug)]
pub struct LiveSubscriber {
    subscriber: Subscriber<ipc::Service, Irb6StateRecordV1, Irb6LiveHeaderV1>,
    _service: LiveService,
    _node: Node<ipc::Service>,
}

impl LiveSubscriber {
    /// Opens (or creates, so it may start before the publisher) the service `name` and
    /// subscribes with the full buffer.
    ///
    /// # Errors
    /// [`SimError::Config`] (component `iceoryx2`) if the node, service or subscriber fails.
    pub fn new(name: &str) -> Result<Self, SimError> {
        let node = node()?;
        let service = open_service(&node, name)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(SUBSCRIBER_MAX_BUFFER)
            .create()
            .map_err(|e| live_err(format!("subscriber on `{name}`: {e:?}")))?;
        Ok(Self {
            subscriber,
            _service: service,
            _node: node,
        })
    }

    /// The next record, if one is waiting (copied out of shared memory).
    ///
    /// # Errors
    /// [`SimError::Config`] (component `iceoryx2`) on a receive error.
    pub fn try_recv(&self) -> Result<Option<Irb6StateRecordV1>, SimError> {
        Ok(self.try_recv_stamped()?.map(|(r, _)| r))
    }

    /// The next record with its user header (the publisher's wall clock at the send), if one
    /// is waiting. The latency of the sample is [`wall_clock_ns`] now minus
    /// `header.publish_wall_ns` (same machine, same clock).
    ///
    /// # Errors
    /// [`SimError::Config`] (component `iceoryx2`) on a receive error.
    pub fn try_recv_stamped(
        &self,
    ) -> Result<Option<(Irb6StateRecordV1, Irb6LiveHeaderV1)>, SimError> {
        self.subscriber
            .receive()
            .map(|s| s.map(|s| (*s.payload(), *s.user_header())))
            .map_err(live_err)
    }

    /// Receives until `each(&record, &header)` returns `true` or nothing arrived for `idle`,
    /// polling every `poll`; calls `each` for every record with its user header
    /// ([`LiveSubscriber::try_recv_stamped`]).
    ///
    /// # Errors
    /// As [`LiveSubscriber::try_recv`].
    pub fn run(
        &self,
        idle: Option<Duration>,
        poll: Duration,
        each: &mut dyn FnMut(&Irb6StateRecordV1, &Irb6LiveHeaderV1) -> bool,
    ) -> Result<(), SimError> {
        let mut last = Instant::now();
        loop {
            let mut got = false;
            while let Some((r, h)) = self.try_recv_stamped()? {
                got = true;
                if each(&r, &h) {
                    return Ok(());
                }
            }
            if got {
                last = Instant::now();
            } else if idle.is_some_and(|d| last.elapsed() >= d) {
                return Ok(());
            }
            std::thread::sleep(poll);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, offset_of, size_of};

    #[test]
    fn layout_is_the_record_plus_24_bytes() {
        let n = size_of::<StateRecord>();
        assert_eq!(size_of::<Irb6StateRecordV1>(), n + 24);
        assert_eq!(align_of::<Irb6StateRecordV1>(), 8);
        assert_eq!(offset_of!(Irb6StateRecordV1, run_seq), n);
        assert_eq!(offset_of!(Irb6StateRecordV1, contact_normal_n), n + 8);
        assert_eq!(offset_of!(Irb6StateRecordV1, variant), n + 16);
        assert_eq!(offset_of!(Irb6StateRecordV1, record), 0);
    }

    #[test]
    fn the_field_tables_add_up_to_the_payload_without_padding() {
        let bytes = |f: &FieldInfo| {
            f.len
                * match f.elem {
                    Elem::F64 | Elem::U64 => 8,
                    Elem::U32 => 4,
                }
        };
        let record: usize = StateRecord::FIELDS.iter().map(bytes).sum();
        let live: usize = LIVE_FIELDS.iter().map(bytes).sum();
        assert_eq!(record, size_of::<StateRecord>());
        assert_eq!(record + live, size_of::<Irb6StateRecordV1>());
    }

    #[test]
    fn the_payload_carries_the_record_and_the_live_fields() {
        let mut r = StateRecord {
            time_s: 1.25,
            cycle: 9,
            mode: 5,
            dio_inputs: 0xdead,
            ..StateRecord::default()
        };
        r.f_mm[2] = 30.1;
        r.lm628_status[4] = 7;
        r.motor_target_deg[1] = -3.0;
        let m = Irb6StateRecordV1::new(&r, 42, 10.5, 1);
        assert_eq!(m.record, r);
        assert_eq!(
            (m.run_seq, m.contact_normal_n, m.variant, m.reserved),
            (42, 10.5, 1, 0)
        );
    }

    #[test]
    fn the_header_is_one_u64() {
        assert_eq!(size_of::<Irb6LiveHeaderV1>(), 8);
        assert_eq!(align_of::<Irb6LiveHeaderV1>(), 8);
        let a = wall_clock_ns();
        // Unix ns, not s or µs: after 2020-01-01 and before 2100
        assert!(
            (1_577_836_800_000_000_000..4_102_444_800_000_000_000).contains(&a),
            "{a}"
        );
    }

    #[test]
    fn default_name_is_scenario_and_pid() {
        let n = default_service_name("fig5_4");
        assert_eq!(n, format!("irb6/fig5_4/{}", std::process::id()));
    }
}
