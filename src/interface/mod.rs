//! Rust mirror of the `half_car_msgs` interface package (`msg/half_car_msgs/msg/*.msg`) and
//! the CDR encoding used on the wire and in MCAP recordings. Plain serde types, no transport:
//! the ROS node publishes them, the recorder writes them, the analysis reads them back.
//! Field order and types must match the .msg files (a test checks this).

use serde::{Deserialize, Serialize};

pub use ros2_interfaces_jazzy_serde::builtin_interfaces::msg::Time;
pub use ros2_interfaces_jazzy_serde::std_msgs::msg::Header;

/// `half_car_msgs/msg/Metrics`: the six indicators and their sliding-window RMS.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub header: Header,
    pub absorber: String,
    pub body_vertical_accel: f64,
    pub body_pitch_accel: f64,
    pub front_suspension_deflection: f64,
    pub rear_suspension_deflection: f64,
    pub front_dynamic_tire_load: f64,
    pub rear_dynamic_tire_load: f64,
    pub body_vertical_accel_rms: f64,
    pub body_pitch_accel_rms: f64,
    pub front_suspension_deflection_rms: f64,
    pub rear_suspension_deflection_rms: f64,
    pub front_dynamic_tire_load_rms: f64,
    pub rear_dynamic_tire_load_rms: f64,
    pub rms_window: f64,
}

/// `half_car_msgs/msg/State`: every coordinate and velocity, road and actuator inputs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub header: Header,
    pub absorber: String,
    pub body_z: f64,
    pub body_pitch: f64,
    pub front_wheel_z: f64,
    pub rear_wheel_z: f64,
    pub front_node_z: f64,
    pub rear_node_z: f64,
    pub body_vz: f64,
    pub body_pitch_rate: f64,
    pub front_wheel_vz: f64,
    pub rear_wheel_vz: f64,
    pub front_node_vz: f64,
    pub rear_node_vz: f64,
    pub front_road_z: f64,
    pub rear_road_z: f64,
    pub front_actuator_force: f64,
    pub rear_actuator_force: f64,
    pub substeps: u32,
}

/// `half_car_msgs/msg/RoadProfile`: road height under the wheels.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RoadProfile {
    pub header: Header,
    pub front: f64,
    pub rear: f64,
    pub has_rear: bool,
}

/// `half_car_msgs/msg/ActuatorForce`: force per axle between body and wheel.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ActuatorForce {
    pub header: Header,
    pub front: f64,
    pub rear: f64,
}

/// The .msg definitions, as shipped in the interface package (schemas of MCAP channels).
pub mod definitions {
    pub const METRICS: &str = include_str!("../../msg/half_car_msgs/msg/Metrics.msg");
    pub const STATE: &str = include_str!("../../msg/half_car_msgs/msg/State.msg");
    pub const ROAD_PROFILE: &str = include_str!("../../msg/half_car_msgs/msg/RoadProfile.msg");
    pub const ACTUATOR_FORCE: &str = include_str!("../../msg/half_car_msgs/msg/ActuatorForce.msg");
}

/// Seconds as a ROS time stamp (floor to whole nanoseconds).
pub fn stamp(t: f64) -> Time {
    let ns = (t.max(0.0) * 1e9).round() as u64;
    Time { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 }
}

/// A ROS time stamp as seconds.
pub fn seconds(t: &Time) -> f64 {
    t.sec as f64 + t.nanosec as f64 * 1e-9
}

/// CDR with its 4-byte encapsulation header (little endian, `00 01 00 00`), as DDS and
/// rosbag2 carry a message.
pub mod cdr {
    use byteorder::LittleEndian;
    use serde::{de::DeserializeOwned, Serialize};

    const HEADER_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

    pub fn encode<T: Serialize>(msg: &T) -> Result<Vec<u8>, String> {
        let body = cdr_encoding::to_vec::<T, LittleEndian>(msg).map_err(|e| format!("CDR encode: {e}"))?;
        let mut out = Vec::with_capacity(body.len() + 4);
        out.extend_from_slice(&HEADER_LE);
        out.extend_from_slice(&body);
        Ok(out)
    }

    pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
        if bytes.len() < 4 {
            return Err(format!("CDR payload of {} bytes has no encapsulation header", bytes.len()));
        }
        match bytes[1] {
            0x01 => cdr_encoding::from_bytes::<T, LittleEndian>(&bytes[4..]).map(|(v, _)| v),
            0x00 => cdr_encoding::from_bytes::<T, byteorder::BigEndian>(&bytes[4..]).map(|(v, _)| v),
            k => return Err(format!("unsupported CDR encapsulation kind {k:#04x}")),
        }
        .map_err(|e| format!("CDR decode: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdr_round_trip_and_header() {
        let m = RoadProfile { header: Header { stamp: stamp(1.25), frame_id: "road".into() }, front: 0.01, rear: -0.02, has_rear: true };
        let bytes = cdr::encode(&m).unwrap();
        assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
        // header: sec(4) nsec(4) strlen(4) "road\0"(5), pad to 8-byte alignment (7), front(8) rear(8) bool(1)
        assert_eq!(bytes.len(), 4 + 4 + 4 + 4 + 5 + 7 + 8 + 8 + 1);
        assert_eq!(cdr::decode::<RoadProfile>(&bytes).unwrap(), m);
        assert_eq!(seconds(&stamp(12.000_000_001)), 12.000_000_001);
    }
}
