//! Half-car suspension plant with inerter-based energy sinks (IDES / INES), after
//! Zhang, Yan & Yang (2025). See `SPEC.md` sections cited in each module.
//!
//! Layout: [`physics`] (equations), [`road`] (excitation), [`integrate`] (stepping rule),
//! [`metrics`] (indicators and RMS), [`sim`] (the fixed-rate loop shared by every tool),
//! [`config`] (named parameters and files); the command line lives in `cli`.

pub mod analysis;
pub mod cli;
pub mod config;
pub mod frequency_response;
pub mod integrate;
pub mod interface;
pub mod io;
pub mod metrics;
pub mod optimize;
pub mod physics;
pub mod plot;
pub mod recorder;
pub mod road;
pub mod ros;
pub mod sim;
