//! The plant's interface vocabulary, without transport: the `half_car_msgs` messages and the
//! standard ones it speaks ([`messages`]), their CDR encoding ([`cdr`]), time stamps
//! ([`time`]), type names ([`types`]), topics and QoS ([`topics`]), the mapping between model
//! samples and messages ([`samples`]) and the standard ones (tf, Imu, JointState, URDF: [`standard`]), the ROS parameter vocabulary over the parameter table
//! ([`parameters`]), and the tap every published or received message is copied to ([`tap`]).
//! The ROS node (transport), the recorder and the analysis all speak it.

pub mod cdr;
pub mod control;
pub mod lifecycle;
pub mod messages;
pub mod parameters;
pub mod samples;
pub mod standard;
pub mod tap;
pub mod time;
pub mod topics;
pub mod types;

pub use messages::{definitions, ActuatorForce, Metrics, RoadInput, RoadProfile, State};
pub use ros2_interfaces_jazzy_serde::builtin_interfaces::msg::Time;
pub use ros2_interfaces_jazzy_serde::std_msgs::msg::Header;
pub use tap::{Tap, Tapped};
pub use time::{ns_of, seconds, stamp, time_of_ns};
pub use topics::{Qos, TopicNames, TopicSpec};
