//! Half-car suspension plant with inerter-based energy sinks (IDES / INES), after Zhang, Yan &
//! Yang (2025); the model is documented in `docs/model.md` (sections cited in each module) and
//! the layers in `docs/architecture.md`.
//!
//! The model, which knows nothing of ROS or files:
//! - [`validation`]: allowed ranges and the errors naming what was refused (a leaf).
//! - [`physics`]: parameters, states and equations of motion (half-car and SDOF).
//! - [`road`]: harmonic, ISO 8608 random and sampled roads, the rear delay line.
//! - [`integrate`]: RK4 and the sub-step rule.
//! - [`metrics`]: the six indicators and their RMS.
//! - [`sim`]: the fixed-rate stepping loop every tool shares.
//!
//! On the model:
//! - [`config`]: the named parameter table, settings and parameter files.
//! - [`frequency_response`]: harmonic balance, continuation, stability, SDOF sweeps.
//! - [`optimize`]: generic GA and NSGA-II; [`tuning`]: the suspension tuning problem.
//! - [`interface`]: messages, CDR, topics, parameter vocabulary, the message tap (no transport).
//! - [`clock`]: OS clocks and the absolute-deadline pacer (a leaf).
//! - [`heap`]: freed heap memory handed back to the OS (a leaf).
//! - [`plant_loop`]: the live plant loop (pacing, inputs, publication, health), transport-free.
//! - [`recorder`]: MCAP recording in the rosbag2 conventions and reading it back.
//! - [`analysis`]: RMS of recordings per window and per parameter segment.
//! - [`io`]: road files (CSV, recorded roads).
//! - [`ros`]: the ROS 2 adapter (ros2-client): command line, DDS transport, parameter services.
//!
//! The `half_car` command line (feature `cli`, default on) lives in the binary.

pub mod analysis;
pub mod clock;
pub mod config;
pub mod frequency_response;
pub mod heap;
pub mod integrate;
pub mod interface;
pub mod io;
pub mod metrics;
pub mod optimize;
pub mod physics;
pub mod plant_loop;
pub mod recorder;
pub mod road;
pub mod ros;
pub mod sim;
pub mod tuning;
pub mod validation;
