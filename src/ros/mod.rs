//! The live plant on ROS 2 (ros2-client): command line, parameters, graph, fixed-rate loop,
//! diagnostics, and the sink a recorder plugs into. A thin layer over [`crate::sim`]: the
//! equations and the stepping rule are the model's.

pub mod args;
pub mod diagnostics;
pub mod input_wait;
pub mod node;
pub mod params;
pub mod plant_loop;
pub mod record;
pub mod sink;
