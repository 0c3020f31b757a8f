//! The standard interfaces with every publication (tf, Imu, JointState; tf_static and the URDF
//! once), from the same sample and stamp as the State (`interface::standard` makes them).

use super::{PlantLoop, Standard, Transport};
use crate::interface::standard::{self, Frames};
use crate::interface::{types, Time};
use crate::sim::Sample;
use ros2_interfaces_jazzy_serde::std_msgs::msg::String as StringMsg;

/// The frames, the distance travelled and the last road heights (for their rate), between
/// publications.
pub(super) struct StandardOut {
    frames: Frames,
    /// Name of the robot in the URDF: the node's.
    robot: String,
    /// tf_static went out (transient local: once).
    static_sent: bool,
    /// robot_description went out (transient local: once, again after a change of the absorber
    /// variant, whose joints differ).
    description_sent: bool,
    /// Distance travelled at `speed` since t = 0 (odom x), m.
    x_m: f64,
    /// Time and road heights of the last publication.
    last: Option<(f64, [f64; 2])>,
}

impl StandardOut {
    /// For node `fqn` (`/car1/half_car`): frames prefixed by `frame_prefix`, or by its namespace.
    pub(super) fn new(frame_prefix: &str, fqn: &str) -> StandardOut {
        let (namespace, node) = fqn.rsplit_once('/').unwrap_or(("", fqn));
        let prefix = if frame_prefix.is_empty() { Frames::default_prefix(namespace) } else { frame_prefix.to_string() };
        StandardOut { frames: Frames::new(&prefix), robot: node.to_string(), static_sent: false, description_sent: false, x_m: 0.0, last: None }
    }

    /// A reset starts the run again at t = 0: odom's x from 0 too.
    pub(super) fn restart(&mut self) {
        self.x_m = 0.0;
        self.last = None;
    }

    pub(super) fn description_stale(&mut self) {
        self.description_sent = false;
    }
}

/// Which standard interfaces are on (`publish.*`).
#[derive(Clone, Copy)]
struct Switches {
    tf: bool,
    imu: bool,
    joint_states: bool,
    robot_description: bool,
    ros2_control: bool,
}

impl<T: Transport> PlantLoop<T> {
    /// The standard messages of sample `s` stamped `stamp`, to the tap and the transport; the
    /// number of writes that failed.
    pub(super) fn publish_standard(&mut self, s: &Sample, stamp: &Time) -> u64 {
        // The switches only (the settings hold the frame prefix: no String copy per publication).
        let on = {
            let s = &self.settings.standard;
            Switches { tf: s.tf, imu: s.imu, joint_states: s.joint_states, robot_description: s.robot_description, ros2_control: s.ros2_control }
        };
        let plant = *self.sim.plant();
        let out = &mut self.standard;
        let road_rate = match out.last {
            Some((t, road)) if s.t > t => [(s.inputs.road[0] - road[0]) / (s.t - t), (s.inputs.road[1] - road[1]) / (s.t - t)],
            _ => [0.0; 2],
        };
        if let Some((t, _)) = out.last {
            out.x_m += self.settings.speed * (s.t - t).max(0.0);
        }
        out.last = Some((s.t, s.inputs.road));
        let mut errs = 0;
        if on.tf && !self.standard.static_sent {
            self.standard.static_sent = true;
            let m = standard::tf_static_message(&self.standard.frames, stamp);
            self.tap(|n| &n.tf_static, types::TF_MESSAGE, Some(stamp), &m);
            errs += self.transport.publish_standard(Standard::TfStatic(&m)).is_err() as u64;
        }
        if on.robot_description && !self.standard.description_sent {
            self.standard.description_sent = true;
            let block = match on.ros2_control {
                true => standard::ros2_control_block(&self.standard.robot, &self.names.robot_joint_states, &self.names.robot_joint_commands),
                false => String::new(),
            };
            let urdf = standard::urdf(&self.settings.params, &self.standard.frames, &self.standard.robot, &block);
            let m = StringMsg { data: urdf };
            self.tap(|n| &n.robot_description, types::STRING, Some(stamp), &m);
            errs += self.transport.publish_standard(Standard::RobotDescription(&m.data)).is_err() as u64;
        }
        let frames = &self.standard.frames;
        if on.tf {
            let m = standard::tf_message(&plant, frames, stamp, self.standard.x_m, &s.state, s.inputs.road);
            self.tap(|n| &n.tf, types::TF_MESSAGE, Some(stamp), &m);
            errs += self.transport.publish_standard(Standard::Tf(&m)).is_err() as u64;
        }
        let frames = &self.standard.frames;
        if on.imu {
            let m = standard::imu_message(frames, stamp, self.settings.params.vehicle.g, &s.state, s.indicators.bva);
            self.tap(|n| &n.imu, types::IMU, Some(stamp), &m);
            errs += self.transport.publish_standard(Standard::Imu(&m)).is_err() as u64;
        }
        if on.joint_states || on.ros2_control {
            // One message for ~/joint_states and ros2_control's state topic (recorded once).
            let m = standard::joint_state_message(&plant, stamp, &s.state, &s.inputs, road_rate);
            if on.joint_states {
                self.tap(|n| &n.joint_states, types::JOINT_STATE, Some(stamp), &m);
            }
            errs += self.transport.publish_standard(Standard::JointStates(&m)).is_err() as u64;
        }
        errs
    }
}
