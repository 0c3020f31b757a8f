//! The road a recording drove over, for replay (`road.source file`, `--road file:REC.mcap`).

use crate::interface::{self, RoadInput, RoadProfile, State};
use crate::recorder::reader::Recording;
use crate::road::RoadSamples;

/// A recording that holds no road to replay.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RecordedRoadError {
    #[error("the recording has no State or RoadProfile messages: no road to replay")]
    NoRoad,
    #[error("the recording has {0} road sample(s): at least 2 are needed to replay")]
    TooShort(usize),
}

/// The road a recording drove over, for replay (`road.source file`): the heights of every
/// integration step from its `RoadInput` messages (the node records them whatever its
/// publication rate, so a replay with the same parameters is the same run); from recordings
/// without them, the heights its `State` messages carry (at the publication rate only), or else
/// its `RoadProfile` messages. Times are the stamps, relative to the first when they are
/// wall-clock.
pub fn road_samples(rec: &Recording) -> Result<RoadSamples, RecordedRoadError> {
    let mut c = RoadCollector::default();
    rec.road_inputs.iter().for_each(|b| c.road_input(&b.msg));
    rec.states.iter().for_each(|s| c.state(&s.msg));
    rec.roads.iter().for_each(|r| c.road(&r.msg));
    c.finish()
}

/// [`road_samples`] built message by message, as a recording streams.
#[derive(Default)]
pub struct RoadCollector {
    inputs: Heights,
    states: Heights,
    roads: Heights,
}

/// Heights in file order; `rear` holds 0 where a RoadProfile had none (`all_rear` false).
struct Heights {
    t: Vec<f64>,
    front: Vec<f64>,
    rear: Vec<f64>,
    all_rear: bool,
}

impl Default for Heights {
    fn default() -> Self {
        Heights { t: Vec::new(), front: Vec::new(), rear: Vec::new(), all_rear: true }
    }
}

impl Heights {
    fn push(&mut self, t: f64, front: f64, rear: Option<f64>) {
        self.t.push(t);
        self.front.push(front);
        self.rear.push(rear.unwrap_or(0.0));
        self.all_rear &= rear.is_some();
    }
}

impl RoadCollector {
    /// A block of the road the plant was driven by (rear given only where `has_rear`).
    pub fn road_input(&mut self, b: &RoadInput) {
        for (t, zf, zr) in b.steps() {
            self.inputs.push(t, zf, b.has_rear.then_some(zr));
        }
    }

    pub fn state(&mut self, s: &State) {
        self.states.push(interface::seconds(&s.header.stamp), s.front_road_z, Some(s.rear_road_z));
    }

    pub fn road(&mut self, r: &RoadProfile) {
        self.roads.push(interface::seconds(&r.header.stamp), r.front, r.has_rear.then_some(r.rear));
    }

    pub fn finish(self) -> Result<RoadSamples, RecordedRoadError> {
        let h = if !self.inputs.t.is_empty() {
            self.inputs
        } else if !self.states.t.is_empty() {
            self.states
        } else if !self.roads.t.is_empty() {
            self.roads
        } else {
            return Err(RecordedRoadError::NoRoad);
        };
        let Heights { mut t, front, rear, all_rear } = h;
        if let Some(&t0) = t.first().filter(|&&t0| t0 > interface::time::WALL_CLOCK_STAMP_S) {
            t.iter_mut().for_each(|x| *x -= t0);
        }
        let mut out = RoadSamples {
            zr: all_rear.then(Vec::new),
            ..Default::default()
        };
        for (i, t) in t.into_iter().enumerate() {
            // Keep strictly increasing times (a repeated stamp adds nothing).
            if out.t.last().is_some_and(|&last| t <= last) {
                continue;
            }
            out.t.push(t);
            out.zf.push(front[i]);
            if let Some(v) = out.zr.as_mut() {
                v.push(rear[i]);
            }
        }
        if out.t.len() < 2 {
            return Err(RecordedRoadError::TooShort(out.t.len()));
        }
        Ok(out)
    }
}
