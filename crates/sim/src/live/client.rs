//! The client side of a live run's command service (`sim command`, tests).

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;

use super::server::{CommandService, ice_err, open_command_service};
use crate::command::{Irb6CommandReplyV1, Irb6CommandV1};
use crate::error::SimError;

/// A client of a live run's command service (`sim command`, tests).
#[derive(Debug)]
pub struct CommandClient {
    client: iceoryx2::port::client::Client<ipc::Service, Irb6CommandV1, (), Irb6CommandReplyV1, ()>,
    _service: CommandService,
    _node: Node<ipc::Service>,
}

impl CommandClient {
    /// Opens the command service `name` (it must exist: the run creates it).
    ///
    /// # Errors
    /// [`SimError::Config`] (component `iceoryx2`) if the service is not there.
    pub fn new(name: &str) -> Result<Self, SimError> {
        let node = super::state::node()?;
        let service = open_command_service(&node, name, false)?;
        let client = service
            .client_builder()
            .create()
            .map_err(|e| ice_err(format!("client on `{name}`: {e:?}")))?;
        Ok(Self {
            client,
            _service: service,
            _node: node,
        })
    }

    /// Sends `cmd` and waits up to `timeout` for the reply.
    ///
    /// # Errors
    /// [`SimError::Config`] on a send error or when no reply came within `timeout`.
    pub fn send(
        &self,
        cmd: Irb6CommandV1,
        timeout: Duration,
    ) -> Result<Irb6CommandReplyV1, SimError> {
        let pending = self
            .client
            .send_copy(cmd)
            .map_err(|e| ice_err(format!("send: {e:?}")))?;
        let t0 = Instant::now();
        loop {
            if let Some(r) = pending
                .receive()
                .map_err(|e| ice_err(format!("receive: {e:?}")))?
            {
                return Ok(*r.payload());
            }
            if t0.elapsed() >= timeout {
                return Err(ice_err(format!(
                    "no reply within {:.1} s (the run may have ended, or its scenario has no firmware)",
                    timeout.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}
