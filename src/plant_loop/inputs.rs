//! Taking the loop's inputs: road samples (the `topic` road source) and actuator forces, each
//! checked against the plant's limits (`road.max_*`, `actuator.max_force`) before the plant
//! sees it and copied to the tap as received. A refused input is counted and reported
//! (`refusals`), never integrated.

use super::refusals::Refusal;
use super::{PlantLoop, Transport};
use crate::config::RoadSource;
use crate::interface::{types, ActuatorForce, RoadProfile};
use crate::road::{AnyRoad, ProfileRoad};

/// Most road samples queued ahead of the plant (bounded memory whatever a sender does).
const MAX_QUEUED: usize = 100_000;

impl<T: Transport> PlantLoop<T> {
    /// Take every waiting road sample and actuator force (if `look`: the transport may know
    /// there are none); true if one was accepted. Applies the actuator timeout either way.
    pub(super) fn take_inputs(&mut self, look: bool) -> bool {
        let mut accepted = false;
        while let Some(m) = if look { self.transport.take_road() } else { None } {
            self.tap(|n| &n.road, types::ROAD_PROFILE, Some(&m.header.stamp), &m);
            match self.accept_road(&m) {
                Ok(()) => accepted = true,
                Err((why, detail)) => self.counters.refusals.note(why, || detail),
            }
        }
        while let Some(a) = if look { self.transport.take_actuator() } else { None } {
            self.tap(|n| &n.actuator_force, types::ACTUATOR_FORCE, Some(&a.header.stamp), &a);
            accepted |= self.accept_actuator(&a);
        }
        if look {
            let u = self.transport.take_undecodable();
            let example = || u.example.clone().unwrap_or_default();
            self.counters.refusals.note_n(Refusal::RoadUndecodable, u.road, example);
            self.counters.refusals.note_n(Refusal::ActuatorUndecodable, u.actuator, example);
        }
        let timeout = self.settings.actuator_timeout_s;
        let expired = match self.actuator_time {
            None => true,
            Some(t0) => timeout > 0.0 && self.sim.time() - t0 > timeout,
        };
        if expired && self.actuator_time.is_some() {
            // Said (counted, logged, /diagnostics WARN) once per silence: the force stays zero
            // until the next command.
            let (t, f) = (self.sim.time(), self.actuator);
            self.counters.refusals.note(Refusal::ActuatorTimedOut, || {
                format!("no ActuatorForce for {timeout} s (actuator_timeout_s) at t = {t:.3} s: [{} {}] N dropped to 0", f[0], f[1])
            });
            self.actuator_time = None;
        }
        self.sim.set_actuator(if expired { [0.0; 2] } else { self.actuator });
        accepted
    }

    /// Check a road sample and put it on the streaming road, or say why not.
    pub(super) fn accept_road(&mut self, m: &RoadProfile) -> Result<(), (Refusal, String)> {
        let limits = &self.settings.limits;
        if self.settings.road.source != RoadSource::Topic {
            return Err((Refusal::RoadNotTopic, format!("road.source is {}", self.settings.road.source)));
        }
        if !(m.front.is_finite() && (!m.has_rear || m.rear.is_finite())) {
            return Err((Refusal::RoadNonFinite, format!("front {} m, rear {} m", m.front, m.rear)));
        }
        if m.header.stamp.nanosec >= 1_000_000_000 {
            return Err((Refusal::RoadBadStamp, format!("nanosec = {} (must be below 1e9)", m.header.stamp.nanosec)));
        }
        let high = m.front.abs().max(if m.has_rear { m.rear.abs() } else { 0.0 });
        if high > limits.max_road_height {
            return Err((Refusal::RoadTooHigh, format!("{high:.3e} m, road.max_height {} m", limits.max_road_height)));
        }
        let now = self.sim.time();
        // An unstamped sample (what `ros2 topic pub` sends) applies from its arrival.
        let unstamped = m.header.stamp.sec == 0 && m.header.stamp.nanosec == 0;
        let t = if unstamped { now } else { self.sim_time_of(&m.header.stamp) };
        if t > now + limits.max_lead_s {
            return Err((Refusal::RoadFuture, format!("stamp {:.3} s ahead, road.max_lead_s {} s", t - now, limits.max_lead_s)));
        }
        if t < now - limits.max_age_s {
            return Err((Refusal::RoadStale, format!("stamp {:.3} s old, road.max_age_s {} s", now - t, limits.max_age_s)));
        }
        if self.topic_road_fresh {
            // The first sample decides whether the rear is given or the delayed front.
            self.topic_road_fresh = false;
            let delay = crate::road::wheelbase_delay(self.settings.params.vehicle.wheelbase(), self.settings.speed);
            self.sim.road = AnyRoad::Profile(ProfileRoad::streaming(delay, m.has_rear));
        }
        let (max_slope, speed) = (limits.max_road_slope, self.settings.speed);
        let AnyRoad::Profile(road) = &mut self.sim.road else {
            return Err((Refusal::RoadNotTopic, "the road is not a streamed one".into()));
        };
        if m.has_rear != road.has_explicit_rear() {
            return Err((Refusal::RoadRearChanged, format!(
                "has_rear = {}, the first sample set {} (set road.source again to start a new road)",
                m.has_rear,
                road.has_explicit_rear()
            )));
        }
        let rear = m.has_rear.then_some(m.rear);
        match road.last() {
            Some((t_last, _)) if unstamped && t <= t_last => {
                // A newer height for the same instant: the newest wins.
                road.set_last(m.front, rear);
                return Ok(());
            }
            Some((t_last, _)) if t <= t_last => {
                return Err((Refusal::RoadOutOfOrder, format!("stamp {t:.6} s is not after the newest sample, {t_last:.6} s")));
            }
            Some((t_last, z_last)) => {
                let slope = (m.front - z_last).abs() / (speed * (t - t_last));
                if slope > max_slope {
                    return Err((Refusal::RoadTooSteep, format!("slope {slope:.3e} from the previous sample, road.max_slope {max_slope}")));
                }
            }
            None => {}
        }
        if road.queued_after(now) >= MAX_QUEUED {
            return Err((Refusal::RoadQueueFull, format!("{MAX_QUEUED} samples already queued ahead of the plant")));
        }
        road.push(t, m.front, rear);
        Ok(())
    }

    /// Hold a finite force (saturated to `actuator.max_force`); true if taken.
    pub(super) fn accept_actuator(&mut self, a: &ActuatorForce) -> bool {
        if !(a.front.is_finite() && a.rear.is_finite()) {
            let detail = format!("front {} N, rear {} N", a.front, a.rear);
            self.counters.refusals.note(Refusal::ActuatorNonFinite, || detail);
            return false;
        }
        let max = self.settings.limits.max_actuator_force;
        let force = [a.front.clamp(-max, max), a.rear.clamp(-max, max)];
        if force != [a.front, a.rear] {
            let detail = format!("front {:.4e} N, rear {:.4e} N to +-{max} N", a.front, a.rear);
            self.counters.refusals.note(Refusal::ActuatorSaturated, || detail);
        }
        self.actuator = force;
        self.actuator_time = Some(self.sim.time());
        true
    }
}

#[cfg(test)]
mod tests {
    use super::super::{initial_simulation, Undecodable};
    use super::*;
    use crate::config::PlantSettings;
    use crate::interface::TopicNames;

    /// A transport that took samples it could not decode, once.
    struct Garbage(Option<Undecodable>);

    impl Transport for Garbage {
        fn take_undecodable(&mut self) -> Undecodable {
            self.0.take().unwrap_or_default()
        }
    }

    #[test]
    fn undecodable_samples_are_counted_by_topic_with_the_reason() {
        let mut s = PlantSettings::default();
        s.road.source = RoadSource::Topic;
        let sim = initial_simulation(&s, None).unwrap();
        let why = "read deserialization error: unexpected end of input".to_string();
        let io = Garbage(Some(Undecodable { road: 3, actuator: 1, example: Some(why.clone()) }));
        let (log, _lines) = std::sync::mpsc::channel();
        let mut lp = PlantLoop::new(s, sim, io, TopicNames::resolve(|n| n.replace('~', "/t")), "/t", log);
        lp.take_inputs(true);
        lp.take_inputs(true);
        let r = &mut lp.counters.refusals;
        assert_eq!((r.total(Refusal::RoadUndecodable), r.total(Refusal::ActuatorUndecodable)), (3, 1));
        assert_eq!(r.road_rejected(), 3, "an undecodable road sample is a refused road sample");
        let line = r.report(1.0).unwrap();
        assert!(line.contains(&format!("3 road_rejected_undecodable (e.g. {why})")) && line.contains("1 actuator_rejected_undecodable"), "{line}");
    }
}
