//! Inputs the loop would not take as they came: each kind counted (in `/diagnostics`) and
//! reported in the log once per diagnostics window with an example, never only in a counter.

/// Why an input was refused, or changed before use (a saturated force).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// A road sample while `road.source` is not `topic`.
    RoadNotTopic,
    RoadNonFinite,
    /// Stamped at or before the newest accepted sample.
    RoadOutOfOrder,
    /// A stamp with `nanosec` of 1e9 or more.
    RoadBadStamp,
    /// Higher than `road.max_height`.
    RoadTooHigh,
    /// Steeper than `road.max_slope` from the previous sample.
    RoadTooSteep,
    /// Stamped more than `road.max_lead_s` after the plant's time.
    RoadFuture,
    /// Stamped more than `road.max_age_s` before the plant's time.
    RoadStale,
    /// `has_rear` other than the first sample said.
    RoadRearChanged,
    /// Too many samples queued ahead of the plant.
    RoadQueueFull,
    /// Bytes that are no RoadProfile (the transport could not decode them).
    RoadUndecodable,
    ActuatorNonFinite,
    /// Bytes that are no ActuatorForce.
    ActuatorUndecodable,
    /// Larger than `actuator.max_force`: saturated to it (taken, not refused).
    ActuatorSaturated,
    /// In lockstep, a force stamped other than the period that waits (a late or a repeated
    /// answer): not used.
    ActuatorNotAwaited,
    /// No ActuatorForce for `actuator_timeout_s`: the held force dropped to zero (once per
    /// silence, not per step).
    ActuatorTimedOut,
}

impl Refusal {
    pub const ALL: [Refusal; N_KINDS] = [
        Refusal::RoadNotTopic,
        Refusal::RoadNonFinite,
        Refusal::RoadOutOfOrder,
        Refusal::RoadBadStamp,
        Refusal::RoadTooHigh,
        Refusal::RoadTooSteep,
        Refusal::RoadFuture,
        Refusal::RoadStale,
        Refusal::RoadRearChanged,
        Refusal::RoadQueueFull,
        Refusal::RoadUndecodable,
        Refusal::ActuatorNonFinite,
        Refusal::ActuatorUndecodable,
        Refusal::ActuatorSaturated,
        Refusal::ActuatorNotAwaited,
        Refusal::ActuatorTimedOut,
    ];

    /// Its `/diagnostics` key.
    pub fn key(self) -> &'static str {
        match self {
            Refusal::RoadNotTopic => "road_ignored_not_topic_source",
            Refusal::RoadNonFinite => "road_rejected_nonfinite",
            Refusal::RoadOutOfOrder => "road_rejected_out_of_order",
            Refusal::RoadBadStamp => "road_rejected_bad_stamp",
            Refusal::RoadTooHigh => "road_rejected_too_high",
            Refusal::RoadTooSteep => "road_rejected_too_steep",
            Refusal::RoadFuture => "road_rejected_future",
            Refusal::RoadStale => "road_rejected_stale",
            Refusal::RoadRearChanged => "road_rejected_has_rear_changed",
            Refusal::RoadQueueFull => "road_rejected_queue_full",
            Refusal::RoadUndecodable => "road_rejected_undecodable",
            Refusal::ActuatorNonFinite => "actuator_rejected_nonfinite",
            Refusal::ActuatorUndecodable => "actuator_rejected_undecodable",
            Refusal::ActuatorSaturated => "actuator_saturated",
            Refusal::ActuatorNotAwaited => "actuator_not_awaited",
            Refusal::ActuatorTimedOut => "actuator_timed_out",
        }
    }

    /// A road sample (not an actuator force), refused (not saturated or ignored).
    pub fn is_road_rejection(self) -> bool {
        !matches!(
            self,
            Refusal::RoadNotTopic
                | Refusal::ActuatorNonFinite
                | Refusal::ActuatorUndecodable
                | Refusal::ActuatorSaturated
                | Refusal::ActuatorNotAwaited
                | Refusal::ActuatorTimedOut
        )
    }

    fn index(self) -> usize {
        Refusal::ALL.iter().position(|r| *r == self).unwrap_or(0)
    }
}

/// How many kinds of refusal there are.
const N_KINDS: usize = 16;

/// Counts per kind since start and since the last report, with an example of each.
#[derive(Clone, Debug, Default)]
pub struct Refusals {
    total: [u64; N_KINDS],
    since_report: [u64; N_KINDS],
    example: [Option<String>; N_KINDS],
}

impl Refusals {
    /// Count one, keeping `detail` as the example of the window if it is the first.
    pub fn note(&mut self, r: Refusal, detail: impl FnOnce() -> String) {
        self.note_n(r, 1, detail);
    }

    /// Count `n` of a kind (none if `n` is 0), as [`Refusals::note`].
    pub fn note_n(&mut self, r: Refusal, n: u64, detail: impl FnOnce() -> String) {
        if n == 0 {
            return;
        }
        let i = r.index();
        self.total[i] += n;
        self.since_report[i] += n;
        if self.example[i].is_none() {
            self.example[i] = Some(detail());
        }
    }

    pub fn total(&self, r: Refusal) -> u64 {
        self.total[r.index()]
    }

    /// Road samples refused since start.
    pub fn road_rejected(&self) -> u64 {
        Refusal::ALL.iter().filter(|r| r.is_road_rejection()).map(|r| self.total(*r)).sum()
    }

    /// Inputs refused (or saturated) since start.
    pub fn all(&self) -> u64 {
        self.total.iter().sum()
    }

    /// What happened since the last report, as one log line (`None` if nothing did), and start
    /// a new window.
    pub fn report(&mut self, window_s: f64) -> Option<String> {
        let parts: Vec<String> = Refusal::ALL
            .iter()
            .filter(|r| self.since_report[r.index()] > 0)
            .map(|r| {
                let i = r.index();
                format!("{} {} (e.g. {})", self.since_report[i], r.key(), self.example[i].as_deref().unwrap_or("-"))
            })
            .collect();
        self.since_report = [0; N_KINDS];
        self.example = Default::default();
        (!parts.is_empty()).then(|| format!("inputs refused in the last {window_s:.1} s: {}", parts.join("; ")))
    }

    /// Every counter as `/diagnostics` key-value pairs.
    pub fn key_values(&self) -> impl Iterator<Item = (&'static str, u64)> + '_ {
        Refusal::ALL.iter().map(|r| (r.key(), self.total(*r)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_report_once_per_window_with_an_example() {
        let mut r = Refusals::default();
        for k in 0..3 {
            r.note(Refusal::RoadOutOfOrder, || format!("stamp {k}"));
        }
        r.note(Refusal::ActuatorSaturated, || "5e4 N".into());
        let line = r.report(1.0).unwrap();
        assert!(line.contains("3 road_rejected_out_of_order (e.g. stamp 0)") && line.contains("1 actuator_saturated"), "{line}");
        assert_eq!(r.report(1.0), None, "a new window starts empty");
        assert_eq!((r.total(Refusal::RoadOutOfOrder), r.road_rejected(), r.all()), (3, 3, 4));
    }
}
