//! Named parameters: the one table that maps the interface names (`front.b`, `road.seed`, ...)
//! onto the model's types, with type, description, range, whether it can change at run time and
//! what a change affects. The ROS node's parameter services, its `--ros-args`, the YAML
//! parameter files and the batch command line all go through this table, and every change is
//! validated by the model.

pub mod definitions;
pub mod settings;
pub mod sync;
pub mod table;
pub mod yaml;

pub use settings::{BlockedReaderSettings, OnBlockedReader, FileSettings, InputLimits, PlantSettings, RoadSource, RtSettings, StandardSettings};
pub use sync::{SyncInputs, SyncMode, SyncSettings};
pub use table::{Affects, Change, ParamDef, ParamType, ParamValue, SetError, PARAMS};

use crate::road::{RoadSamples, RoadSpec};
use crate::sim::RunSpec;
use std::sync::Arc;

/// A road source whose samples come from outside (`file`, `topic`) was asked for without them.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("road.source '{road_source}' needs road samples")]
pub struct NeedsSamples {
    pub road_source: RoadSource,
}

impl PlantSettings {
    /// The road these settings describe. `profile` supplies the samples for the `file` (and
    /// `topic`, when replaying) sources; it is required for them.
    pub fn road_spec(&self, profile: Option<Arc<RoadSamples>>) -> Result<RoadSpec, NeedsSamples> {
        match (self.generated_road(), profile) {
            (Some(r), _) => Ok(r),
            (None, Some(p)) => Ok(RoadSpec::Profile(p)),
            (None, None) => Err(NeedsSamples { road_source: self.road.source }),
        }
    }

    /// What lockstep needs of the other settings, or why it cannot run with them.
    pub fn check_sync(&self) -> Result<(), String> {
        if self.sync.mode != SyncMode::Lockstep {
            return Ok(());
        }
        if !self.sim_time {
            return Err("sync.mode = 'lockstep' runs in sim time: use_sim_time must be true (setting sync.mode to lockstep sets it)".into());
        }
        if self.sync.inputs.road && self.road.source != RoadSource::Topic {
            return Err(format!(
                "sync.inputs lists road, but road.source is '{}': a lockstep period can wait for road samples only with road.source = topic",
                self.road.source
            ));
        }
        Ok(())
    }

    /// The run these settings describe (see [`PlantSettings::road_spec`]).
    pub fn run_spec(&self, profile: Option<Arc<RoadSamples>>) -> Result<RunSpec, NeedsSamples> {
        let road = self.road_spec(profile)?;
        Ok(RunSpec { params: self.params, speed: self.speed, road, seed: self.seed(), dt: self.dt() })
    }
}
