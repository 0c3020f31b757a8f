//! Messages of a plant sample: what the node publishes and the recorder writes at each step,
//! and the way back from a recorded `State` to the model's state array and inputs.

use crate::interface::{stamp, Header, Metrics, State};
use crate::metrics::Indicators;
use crate::physics::{AbsorberKind, HalfCarInputs, HalfCarState, Ix, N_STATES};
use crate::sim::Sample;

/// `State` of a sample, stamped with its simulated time.
pub fn state_msg(s: &Sample, kind: AbsorberKind, frame_id: &str) -> State {
    let x = &s.state;
    State {
        header: Header {
            stamp: stamp(s.t),
            frame_id: frame_id.to_string(),
        },
        absorber: kind.name().to_string(),
        body_z: x[Ix::ZS],
        body_pitch: x[Ix::PHI],
        front_wheel_z: x[Ix::ZUF],
        rear_wheel_z: x[Ix::ZUR],
        front_node_z: x[Ix::ZBF],
        rear_node_z: x[Ix::ZBR],
        body_vz: x[Ix::VZS],
        body_pitch_rate: x[Ix::VPHI],
        front_wheel_vz: x[Ix::VUF],
        rear_wheel_vz: x[Ix::VUR],
        front_node_vz: x[Ix::VBF],
        rear_node_vz: x[Ix::VBR],
        front_road_z: s.inputs.road[0],
        rear_road_z: s.inputs.road[1],
        front_actuator_force: s.inputs.actuator[0],
        rear_actuator_force: s.inputs.actuator[1],
        substeps: s.substeps,
    }
}

/// `Metrics` of a sample with the sliding-window RMS `window` over `window_s` seconds.
pub fn metrics_msg(
    s: &Sample,
    kind: AbsorberKind,
    frame_id: &str,
    window: &Indicators,
    window_s: f64,
) -> Metrics {
    let i = &s.indicators;
    Metrics {
        header: Header {
            stamp: stamp(s.t),
            frame_id: frame_id.to_string(),
        },
        absorber: kind.name().to_string(),
        body_vertical_accel: i.bva,
        body_pitch_accel: i.bpa,
        front_suspension_deflection: i.sdf,
        rear_suspension_deflection: i.sdr,
        front_dynamic_tire_load: i.dtlf,
        rear_dynamic_tire_load: i.dtlr,
        body_vertical_accel_rms: window.bva,
        body_pitch_accel_rms: window.bpa,
        front_suspension_deflection_rms: window.sdf,
        rear_suspension_deflection_rms: window.sdr,
        front_dynamic_tire_load_rms: window.dtlf,
        rear_dynamic_tire_load_rms: window.dtlr,
        rms_window: window_s,
    }
}

/// The instantaneous indicators a `Metrics` message carries.
pub fn metrics_indicators(m: &Metrics) -> Indicators {
    Indicators {
        bva: m.body_vertical_accel,
        bpa: m.body_pitch_accel,
        sdf: m.front_suspension_deflection,
        sdr: m.rear_suspension_deflection,
        dtlf: m.front_dynamic_tire_load,
        dtlr: m.rear_dynamic_tire_load,
    }
}

/// The model's state array and inputs as a `State` message carries them (inverse of
/// [`state_msg`]).
pub fn state_of(s: &State) -> (HalfCarState, HalfCarInputs) {
    let mut x = [0.0; N_STATES];
    x[Ix::ZS] = s.body_z;
    x[Ix::PHI] = s.body_pitch;
    x[Ix::ZUF] = s.front_wheel_z;
    x[Ix::ZUR] = s.rear_wheel_z;
    x[Ix::ZBF] = s.front_node_z;
    x[Ix::ZBR] = s.rear_node_z;
    x[Ix::VZS] = s.body_vz;
    x[Ix::VPHI] = s.body_pitch_rate;
    x[Ix::VUF] = s.front_wheel_vz;
    x[Ix::VUR] = s.rear_wheel_vz;
    x[Ix::VBF] = s.front_node_vz;
    x[Ix::VBR] = s.rear_node_vz;
    let u = HalfCarInputs {
        road: [s.front_road_z, s.rear_road_z],
        actuator: [s.front_actuator_force, s.rear_actuator_force],
    };
    (x, u)
}
