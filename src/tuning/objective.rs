//! What the objective `L` of model section 8 compares: the study's raw RMS of body vertical and
//! pitch acceleration, or their ISO 2631-1 weighted RMS (`Wk` for the bounce, `We` for the
//! pitch, model section 12), each against the original suspension on the same road. The
//! constraints are the same in both cases.

use crate::integrate::IntegrationError;
use crate::sim::{self, RunRms, RunSpec};

/// The measure of body motion in `L`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Measure {
    /// `L = w_bpa RMS(BPA)/RMS0(BPA) + w_bva RMS(BVA)/RMS0(BVA)`, the study's.
    #[default]
    Rms,
    /// The same with the weighted RMS `a_w`: `bpa_we_rms` and `bva_wk_rms`.
    Iso2631,
}

impl Measure {
    /// The runs of a batch, with the ride figures only if this measure needs them.
    pub fn batch(self, specs: &[RunSpec], duration: f64, warmup: f64) -> Vec<Result<RunRms, IntegrationError>> {
        match self {
            Measure::Rms => sim::lanes::run_rms_batch_plain(specs, duration, warmup),
            Measure::Iso2631 => sim::lanes::run_rms_batch(specs, duration, warmup),
        }
    }

    /// The run's (BVA, BPA) figures that `L` compares; `None` if the run has no ride figures.
    pub fn pair(self, run: &RunRms) -> Option<[f64; 2]> {
        match self {
            Measure::Rms => Some([run.rms.bva, run.rms.bpa]),
            Measure::Iso2631 => run.ride.map(|r| [r.comfort.bounce.rms, r.comfort.pitch.rms]),
        }
    }
}

crate::named_choice!(Measure, "objective", { Rms => "rms", Iso2631 => "iso2631" });
