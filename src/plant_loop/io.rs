//! The loop's narrow hooks: the transport it publishes on and takes inputs from, the changes it
//! is sent, and the log lines it sends back. A transport is optional: `()` publishes nothing
//! and never has input (a recording-only or scripted plant).

use crate::clock::sleep_until;
use crate::config::Change;
use crate::interface::{ActuatorForce, Metrics, RoadProfile, State, Time};
use crate::road::AnyRoad;
use ros2_interfaces_jazzy_serde::diagnostic_msgs::msg::DiagnosticArray;
use ros2_interfaces_jazzy_serde::sensor_msgs::msg::{Imu, JointState};
use ros2_interfaces_jazzy_serde::tf2_msgs::msg::TFMessage;

/// A message of the standard interfaces (`interface::standard`), for [`Transport::publish_standard`].
pub enum Standard<'a> {
    Tf(&'a TFMessage),
    /// Once, at the first publication (transient local).
    TfStatic(&'a TFMessage),
    Imu(&'a Imu),
    JointStates(&'a JointState),
    /// Once, at the first publication (transient local): the URDF.
    RobotDescription(&'a str),
}
use std::sync::atomic::AtomicU64;

/// Why a wait of the loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wake {
    /// The deadline has passed.
    Deadline,
    /// A road or actuator message is waiting (the deadline may not have passed).
    Input,
}

/// Sleep until `deadline_ns`: the wait of a transport that does not watch its inputs.
pub fn sleep_to_deadline(deadline_ns: u64) -> Wake {
    sleep_until(deadline_ns);
    Wake::Deadline
}

/// A message the transport could not send (counted in `/diagnostics` `publish_errors`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("cannot publish: {0}")]
pub struct PublishFailed(pub String);

/// Where the loop's messages go and its inputs come from. Nothing but [`Transport::wait`] may
/// block. Every method has a no-op default, so `()` is the transport of a plant nobody talks to.
pub trait Transport {
    /// Wait until `deadline_ns` (CLOCK_MONOTONIC) has passed, or return [`Wake::Input`] before
    /// it as soon as an input message is waiting. This default only sleeps.
    fn wait(&mut self, deadline_ns: u64) -> Wake {
        sleep_to_deadline(deadline_ns)
    }
    fn publish_metrics(&mut self, _m: Metrics) -> Result<(), PublishFailed> {
        Ok(())
    }
    fn publish_state(&mut self, _s: State) -> Result<(), PublishFailed> {
        Ok(())
    }
    fn publish_clock(&mut self, _t: Time) -> Result<(), PublishFailed> {
        Ok(())
    }
    fn publish_diagnostics(&mut self, _d: &DiagnosticArray) -> Result<(), PublishFailed> {
        Ok(())
    }
    fn publish_standard(&mut self, _m: Standard<'_>) -> Result<(), PublishFailed> {
        Ok(())
    }
    /// May an input be waiting? False only when the transport's [`Transport::wait`] knows none
    /// arrived since the last call (it saves the reader look-ups of a tick without input); the
    /// loop asks only after waits. Default: always look.
    fn inputs_waiting(&mut self) -> bool {
        true
    }
    fn take_road(&mut self) -> Option<RoadProfile> {
        None
    }
    fn take_actuator(&mut self) -> Option<ActuatorForce> {
        None
    }
    /// The loop's pace says whether anything is late: `true` (as fast as possible, lockstep)
    /// lets a transport whose writes can wait for a slow reader wait; `false` (paced): drop.
    fn set_lossless(&mut self, _lossless: bool) {}
    /// Subscribers of the State now, if the transport knows (a lockstep period sends its State
    /// again when one more came while it waits). Default: unknown.
    fn state_readers(&mut self) -> Option<usize> {
        None
    }
    /// Input samples that arrived since the last call but could not be decoded (a participant
    /// sent bytes of another type, or garbage): counted in `/diagnostics`, never used.
    fn take_undecodable(&mut self) -> Undecodable {
        Undecodable::default()
    }
    /// What lossless writes met since the last call: readers that did not take their samples
    /// (`blocked_reader.*`). Default: nothing.
    fn take_write_stalls(&mut self) -> WriteStalls {
        WriteStalls::default()
    }
}

/// Writes held up by readers that do not take their samples, since the transport was last asked.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct WriteStalls {
    /// Samples not sent because their writer had given up on a blocked reader.
    pub missed: u64,
    /// Topics whose writer has given up on a blocked reader now (until it reads again).
    pub blocked: Vec<String>,
    /// A wait ended with `blocked_reader.on_timeout` stop: why the loop must end.
    pub fatal: Option<String>,
}

/// Input samples that could not be decoded, by topic, with the first one's reason.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Undecodable {
    pub road: u64,
    pub actuator: u64,
    pub example: Option<String>,
}

/// Nobody listens and nobody sends: a recording-only or scripted plant.
impl Transport for () {}

/// A validated change of settings, with the road already built when it affects the road (file
/// reads and generator set-up happen on the caller's thread, not in the loop).
pub struct Retune {
    pub change: Change,
    pub road: Option<AnyRoad>,
    /// The samples of a new `file` road (kept to build it again on a reset).
    pub samples: Option<std::sync::Arc<crate::road::RoadSamples>>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warn,
    Error,
}

/// A log line for the main thread to write to stderr and /rosout.
pub struct LogLine {
    pub level: Level,
    pub text: String,
}

/// The loop's clocks as other threads see them (relaxed: a tick old at most).
#[derive(Debug, Default)]
pub struct SharedClock {
    /// ROS time of the newest step, ns (Unix time in wall-clock mode, sim time otherwise).
    pub ros_ns: AtomicU64,
    /// Simulated time of the newest step, ns.
    pub sim_ns: AtomicU64,
}
