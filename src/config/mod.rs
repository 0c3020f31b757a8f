//! Named parameters: the one table that maps the interface names (`front.b`, `road.seed`, ...)
//! onto the model's types, with type, description, range and whether it can change at run time.
//! The ROS node's parameter services, its `--ros-args`, the YAML parameter files and the batch
//! command line all go through this table, and every change is validated by the model.

pub mod settings;
pub mod table;
pub mod yaml;

pub use settings::{PlantSettings, RoadSource};
pub use table::{ParamDef, ParamType, ParamValue, SetError, PARAMS};

use crate::road::{RoadSamples, RoadSpec};
use crate::sim::RunSpec;
use std::sync::Arc;

impl PlantSettings {
    /// The run these settings describe. `profile` supplies the samples for the `file` (and
    /// `topic`, when replaying) sources; it is required for them.
    pub fn run_spec(&self, profile: Option<Arc<RoadSamples>>) -> Result<RunSpec, String> {
        let road = match (self.generated_road(), profile) {
            (Some(r), _) => r,
            (None, Some(p)) => RoadSpec::Profile(p),
            (None, None) => return Err(format!("road.source '{}' needs road samples", self.road.source)),
        };
        Ok(RunSpec { params: self.params, speed: self.speed, road, seed: self.seed(), dt: self.dt() })
    }
}
