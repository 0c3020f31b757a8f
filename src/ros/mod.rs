//! The ROS 2 adapter (ros2-client): the command line as rclcpp takes it ([`args`]), the loop's
//! transport on DDS ([`dds_io`]) with its wait on deadline or input ([`input_wait`]), the
//! parameter services ([`param_server`]) on servers whose replies wait to be deliverable
//! ([`service`]), the opt-in real-time mode ([`rt`]), the services that
//! drive the loop ([`control_services`]: step, reset, pause, resume) and the managed node
//! ([`managed`], lifecycle), and the node
//! assembled ([`node`]). A thin layer: the
//! loop, the parameter vocabulary, the recorder and the model are below it.

pub mod args;
pub mod control_services;
pub mod dds_io;
pub mod graph;
pub mod input_wait;
pub mod loop_handle;
pub mod managed;
pub mod node;
pub mod param_server;
mod param_tally;
pub mod rt;
pub mod service;
pub mod write_wait;

use crate::config::{NeedsSamples, SetError};
use crate::io::ProfileError;

/// Why the node could not start or run.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Args(#[from] args::ArgsError),
    #[error(transparent)]
    Settings(#[from] SetError),
    /// At start, for the local user: the exact reason.
    #[error("{}", .0.detail())]
    RoadFile(#[from] ProfileError),
    #[error(transparent)]
    Road(#[from] NeedsSamples),
    #[error(transparent)]
    Recorder(#[from] crate::recorder::RecorderError),
    /// ros2-client / RustDDS refused (their errors are Debug-printed).
    #[error("{0}")]
    Dds(String),
    #[error("{what}: {cause}")]
    Io { what: &'static str, cause: std::io::Error },
    #[error("ROS_DOMAIN_ID='{0}' is not a domain id: allowed are integers 0..=232")]
    DomainId(String),
    #[error("the plant loop panicked")]
    Panicked,
}
