//! Offline analysis of recordings: the run's parameters over time from its `/parameter_events`
//! ([`timeline`]), and the RMS of the six indicators (model section 5) over a time window and
//! per segment between parameter changes ([`rms`]), of a recording read whole or streamed from
//! its file ([`file`]); the road input and indicator series of a recording for the
//! transmissibility ([`io_series`]). Reads through `recorder::reader`.

pub mod file;
pub mod io_series;
pub mod rms;
pub mod timeline;

pub use file::{analyze_file, FileAnalysis};
pub use rms::{analyze, Analysis, Analyzer, Segment, Source, WindowResult, SERIES_POINTS};
pub use timeline::{parameter_timeline, ParamEpoch, Timeline};

use crate::config::SetError;
use crate::interface::parameters::ParameterError;

/// Why a recording could not be analysed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error("parameter event at t = {t} s: {source}")]
    Event { t: f64, source: ParameterError },
    #[error("parameter event at t = {t} s was refused by the model: {source}")]
    Refused { t: f64, source: SetError },
    #[error("state at t = {t} s is of absorber '{state}' but the recorded parameters say '{recorded}'")]
    AbsorberMismatch { t: f64, state: String, recorded: &'static str },
    #[error("the recording has neither State nor Metrics messages: nothing to analyse")]
    Nothing,
    #[error("the recording has State messages but no parameter events (rcl_interfaces/msg/ParameterEvent declaring 'absorber') and no Metrics: the indicators cannot be computed")]
    NoParameters,
    #[error("--from {from} must be before --to {to}")]
    Window { from: f64, to: f64 },
    #[error("no samples in the window ({from}, {to}] s")]
    Empty { from: String, to: String },
}
