//! The command server of a live run: the iceoryx2 request-response service `<live>/cmd`,
//! polled between cycles (a [`CycleObserver`]); each request goes through
//! [`crate::command::handle`] and gets a typed reply.
//!
//! # Service
//! Request-response, `ipc` service type, name `<live service>/cmd` ([`command_service_name`];
//! the live service is `irb6/<scenario>/<pid>` unless given). Request type
//! [`Irb6CommandV1`], response type [`Irb6CommandReplyV1`]. QoS (every side must ask for the
//! same: [`open_command_service`] does):
//!
//! | setting | value |
//! |---|---|
//! | request / response type names | `Irb6CommandV1` / `Irb6CommandReplyV1` |
//! | max active requests per client | [`MAX_ACTIVE_REQUESTS`] = 4 |
//! | max response buffer | 2 |
//! | max clients / servers | [`MAX_CLIENTS`] = 8 / 1 |
//! | safe overflow (requests, responses) | on, on |
//!
use firmware::{Firmware, StateRecord};
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::request_response::PortFactory;

use crate::command::{
    CommandEvent, CommandEvents, CommandLimits, Describe, Irb6CommandReplyV1, Irb6CommandV1,
    handle, set_message,
};
use crate::error::SimError;
use crate::experiments::CycleObserver;
use crate::scenario::Variant;

/// Requests the server reads per cycle at most (the rest wait for the next cycle).
pub const MAX_PER_CYCLE: usize = 4;
/// Outstanding requests per client.
pub const MAX_ACTIVE_REQUESTS: usize = 4;
/// Clients the service is created for.
pub const MAX_CLIENTS: usize = 8;

/// The name of the command service of the live service `live`: `<live>/cmd`.
#[must_use]
pub fn command_service_name(live: &str) -> String {
    format!("{live}/cmd")
}

/// The command service's port factory.
pub type CommandService = PortFactory<ipc::Service, Irb6CommandV1, (), Irb6CommandReplyV1, ()>;

pub(super) fn ice_err(e: impl std::fmt::Display) -> SimError {
    SimError::Config {
        component: "iceoryx2",
        message: e.to_string(),
    }
}

fn builder<'a>(
    node: &'a Node<ipc::Service>,
    sn: &'a ServiceName,
) -> iceoryx2::service::builder::request_response::Builder<
    Irb6CommandV1,
    (),
    Irb6CommandReplyV1,
    (),
    ipc::Service,
> {
    node.service_builder(sn)
        .request_response::<Irb6CommandV1, Irb6CommandReplyV1>()
        .enable_safe_overflow_for_requests(true)
        .enable_safe_overflow_for_responses(true)
        .max_active_requests_per_client(MAX_ACTIVE_REQUESTS)
        .max_response_buffer_size(2)
        .max_clients(MAX_CLIENTS)
        .max_servers(1)
}

/// Opens or creates the command service `name` with the documented QoS (module docs);
/// `create = false` only opens (a client of a run that is not there fails at once).
///
/// # Errors
/// [`SimError::Config`] (component `iceoryx2`) for an invalid name, a missing service
/// (`create = false`) or one with other types / QoS.
pub fn open_command_service(
    node: &Node<ipc::Service>,
    name: &str,
    create: bool,
) -> Result<CommandService, SimError> {
    let sn: ServiceName = name
        .try_into()
        .map_err(|e| ice_err(format!("service name `{name}`: {e:?}")))?;
    let b = builder(node, &sn);
    if create {
        b.open_or_create()
            .map_err(|e| ice_err(format!("command service `{name}`: {e:?}")))
    } else {
        b.open().map_err(|e| {
            ice_err(format!(
                "command service `{name}`: {e:?} (is `sim run --live` running?)"
            ))
        })
    }
}

/// What the command server did.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct CommandStats {
    /// The command service name.
    pub service: String,
    /// Commands accepted.
    pub accepted: u64,
    /// Commands rejected.
    pub rejected: u64,
    /// Replies that could not be sent (client gone).
    pub reply_failed: u64,
}

impl std::fmt::Display for CommandStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "commands on `{}`: {} accepted, {} rejected",
            self.service, self.accepted, self.rejected
        )?;
        if self.reply_failed > 0 {
            write!(f, " ({} replies undeliverable)", self.reply_failed)?;
        }
        Ok(())
    }
}

/// The command server of a live run (a [`CycleObserver`] polled between cycles).
#[derive(Debug)]
pub struct CommandServer {
    server: Server<ipc::Service, Irb6CommandV1, (), Irb6CommandReplyV1, ()>,
    _service: CommandService,
    _node: Node<ipc::Service>,
    limits: Option<CommandLimits>,
    run_seq: u64,
    index: u64,
    variant: u32,
    stats: CommandStats,
}

impl CommandServer {
    /// Creates (or opens) the command service `name` (see [`command_service_name`]) and its
    /// server.
    ///
    /// # Errors
    /// [`SimError::Config`] (component `iceoryx2`).
    pub fn new(name: &str) -> Result<Self, SimError> {
        let node = super::state::node()?;
        let service = open_command_service(&node, name, true)?;
        let server = service
            .server_builder()
            .create()
            .map_err(|e| ice_err(format!("server on `{name}`: {e:?}")))?;
        Ok(Self {
            server,
            _service: service,
            _node: node,
            limits: None,
            run_seq: 0,
            index: 0,
            variant: 0,
            stats: CommandStats {
                service: name.to_owned(),
                ..CommandStats::default()
            },
        })
    }

    /// Counts so far.
    #[must_use]
    pub fn stats(&self) -> &CommandStats {
        &self.stats
    }
}

impl CycleObserver for CommandServer {
    fn begin_variant(&mut self, index: usize, _variant: &Variant) {
        self.variant = u32::try_from(index).unwrap_or(u32::MAX);
        self.index = 0;
    }

    fn cycle(&mut self, _rec: &StateRecord, _contact_normal_n: f64) {
        self.run_seq += 1;
        self.index += 1;
    }

    fn between_cycles(&mut self, fw: &mut Firmware, rec: &StateRecord, out: &mut CommandEvents) {
        let limits = *self
            .limits
            .get_or_insert_with(|| CommandLimits::from_firmware(fw.config()));
        for _ in 0..MAX_PER_CYCLE {
            let Ok(Some(active)) = self.server.receive() else {
                return;
            };
            let request = *active.payload();
            let outcome = handle(fw, rec, &limits, &request);
            let mut reply = Irb6CommandReplyV1 {
                seq: request.seq,
                received_run_seq: self.run_seq.saturating_sub(1),
                effective_run_seq: self.run_seq,
                effective_index: self.index,
                kind: request.kind,
                variant: self.variant,
                ..Irb6CommandReplyV1::default()
            };
            match &outcome {
                Ok(c) => {
                    self.stats.accepted += 1;
                    set_message(
                        &mut reply,
                        format_args!(
                            "accepted: {} (effective from run_seq {})",
                            Describe(c),
                            self.run_seq
                        ),
                    );
                }
                Err(r) => {
                    self.stats.rejected += 1;
                    reply.status = 1;
                    reply.reason = r.code();
                    (reply.value, reply.min, reply.max) = r.value_range();
                    set_message(&mut reply, format_args!("rejected: {r}"));
                }
            }
            let sent = active
                .loan_uninit()
                .map_err(|_| ())
                .and_then(|s| s.write_payload(reply).send().map_err(|_| ()));
            if sent.is_err() {
                self.stats.reply_failed += 1;
            }
            out.push(CommandEvent {
                request,
                received_run_seq: reply.received_run_seq,
                time_s: rec.time_s,
                outcome,
            });
        }
    }
}
