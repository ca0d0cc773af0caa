//! What a profile's writer does with each call of the recorder ([`RecordWriter`]): the
//! foxglove profile's [`super::writer::Writer`] and the ROS 2 profile's
//! `super::ros2::writer::Ros2Writer`, both driven on the loop's thread by
//! [`super::Recorder`].

use firmware::StateRecord;

use super::events::Level;
use super::stats::RecordStats;
use crate::command::CommandEvent;
use crate::error::SimError;

/// A profile's writer (module docs).
pub(super) trait RecordWriter {
    /// Variant `index` (labelled `label`) begins.
    fn begin_variant(&mut self, index: usize, label: &str) -> Result<(), SimError>;
    /// One cycle of the current variant.
    fn record_cycle(&mut self, rec: &StateRecord, contact_n: f64) -> Result<(), SimError>;
    /// The current variant ended (`error`: what stopped it).
    fn end_variant(&mut self, error: Option<&str>) -> Result<(), SimError>;
    /// A handled remote command.
    fn record_command(&mut self, ev: &CommandEvent) -> Result<(), SimError>;
    /// Bus trace segments.
    fn record_bus(&mut self, bytes: &[u8]) -> Result<(), SimError>;
    /// An event of the simulator at firmware time `time_s` (ignored before a variant began).
    fn record_event(&mut self, time_s: f64, level: Level, message: &str) -> Result<(), SimError>;
    /// Closes the open chunk and flushes the file to the OS.
    fn flush(&mut self) -> Result<(), SimError>;
    /// Writes the summary and closes the file.
    fn close(&mut self) -> Result<RecordStats, SimError>;
}
