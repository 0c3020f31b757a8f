//! The run's parameters over time, rebuilt from its `/parameter_events` through the parameter
//! table (the model's own checks), so every sample can be matched with the plant it ran on.

use super::AnalysisError;
use crate::config::table::{self, Typing};
use crate::config::{Affects, Change, ParamValue, PlantSettings};
use crate::interface::{self, parameters};
use crate::recorder::reader::Recording;
use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::ParameterEvent;

/// The parameters in force from `t` on (samples with stamp > `t`).
#[derive(Clone, Debug)]
pub struct ParamEpoch {
    pub t: f64,
    pub settings: PlantSettings,
    /// What changed at `t` (all parameters for the first epoch).
    pub changes: Vec<(String, ParamValue)>,
    /// Later changes within the epoch that do not act on the plant or its road (publication
    /// rate, RMS window, status period, ...): `(t, name, value)`. They do not start a segment.
    pub quiet_changes: Vec<(f64, String, ParamValue)>,
}

/// The run's parameters over time, from its `/parameter_events`: the first event that declares
/// `absorber` sets the node and the initial values; later events of that node change them.
pub fn parameter_timeline(rec: &Recording) -> Result<Vec<ParamEpoch>, AnalysisError> {
    let mut tl = Timeline::default();
    for ev in &rec.parameter_events {
        tl.push(&ev.msg)?;
    }
    Ok(tl.epochs)
}

/// The timeline built event by event, in file order (for reading a recording as a stream).
#[derive(Clone, Debug, Default)]
pub struct Timeline {
    pub epochs: Vec<ParamEpoch>,
    node: Option<String>,
}

impl Timeline {
    /// A timeline known up front.
    pub fn of(epochs: Vec<ParamEpoch>) -> Timeline {
        Timeline { epochs, node: None }
    }

    /// Take one event; `Ok(true)` when it made a new epoch (it is the plant node's).
    pub fn push(&mut self, e: &ParameterEvent) -> Result<bool, AnalysisError> {
        let t = interface::seconds(&e.stamp);
        let list: Vec<(String, ParamValue)> = match self.node.as_deref() {
            None if e.new_parameters.iter().any(|p| p.name == "absorber") => {
                self.node = Some(e.node.clone());
                e.new_parameters
                    .iter()
                    .map(|p| Ok((p.name.clone(), parameters::from_ros(&p.name, &p.value)?)))
                    .collect::<Result<_, parameters::ParameterError>>()
            }
            Some(n) if n == e.node => e
                .new_parameters
                .iter()
                .chain(&e.changed_parameters)
                .map(|p| Ok((p.name.clone(), parameters::from_ros(&p.name, &p.value)?)))
                .collect::<Result<_, parameters::ParameterError>>(),
            _ => return Ok(false),
        }
        .map_err(|source| AnalysisError::Event { t, source })?;
        let base = self
            .epochs
            .last()
            .map(|p| p.settings.clone())
            .unwrap_or_default();
        // Recordings of older versions name some parameters as they were then (`sync`); unknown
        // names (other nodes' extras) are skipped, not fatal.
        let known: Vec<_> = list
            .into_iter()
            .map(|(n, v)| (table::new_name(&n).map_or(n, str::to_string), v))
            .filter(|(n, _)| table::find(n).is_some())
            .collect();
        let settings = table::apply(&base, &known, Typing::Lenient, false)
            .map_err(|source| AnalysisError::Refused { t, source })?;
        if let Some(last) = self.epochs.last_mut() {
            // What does not act on the samples is noted, not made a segment.
            if !Change::between(&last.settings, &settings).affects.intersects(Affects::PLANT | Affects::ROAD | Affects::STEP) {
                last.quiet_changes.extend(known.into_iter().map(|(n, v)| (t, n, v)));
                last.settings = settings;
                return Ok(false);
            }
        }
        self.epochs.push(ParamEpoch { t, settings, changes: known, quiet_changes: Vec::new() });
        Ok(true)
    }
}
