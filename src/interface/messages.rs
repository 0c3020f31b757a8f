//! Rust mirror of the `half_car_msgs` interface package (`msg/half_car_msgs/msg/*.msg`). Plain
//! serde types, no transport: the ROS node publishes them, the recorder writes them, the
//! analysis reads them back. Field order and types must match the .msg files (a test checks it).

use serde::{Deserialize, Serialize};

use super::Header;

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
    /// Ride figures over the window, `metrics::ride::RideSummary::NAMES` in order (NaN: none).
    pub bva_wk_rms: f64,
    pub bpa_we_rms: f64,
    pub bva_wk_vdv: f64,
    pub bva_wk_mtvv: f64,
    pub bva_wk_crest: f64,
    pub seatf_av: f64,
    pub seatr_av: f64,
    pub dlcf: f64,
    pub dlcr: f64,
    pub liftf_fraction: f64,
    pub liftr_fraction: f64,
    pub liftf_longest: f64,
    pub liftr_longest: f64,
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

/// `half_car_msgs/msg/RoadInput`: the road the plant was driven by, a block of steps.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RoadInput {
    pub header: Header,
    pub dt: f64,
    pub has_rear: bool,
    pub front: Vec<f64>,
    pub rear: Vec<f64>,
}

impl RoadInput {
    /// `(t, front, rear)` of each step of the block, `t` the stamp plus `k dt` (rear meaningful
    /// only where `has_rear`).
    pub fn steps(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        let t0 = super::seconds(&self.header.stamp);
        self.front.iter().zip(&self.rear).enumerate().map(move |(k, (f, r))| (t0 + k as f64 * self.dt, *f, *r))
    }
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
    pub const ROAD_INPUT: &str = include_str!("../../msg/half_car_msgs/msg/RoadInput.msg");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interface::{cdr, seconds, stamp, Time};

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
    #[test]
    fn rust_types_match_the_msg_files() {
        use probe::{msg_fields, Ty, TypeOf};
        use serde::Serialize;
        fn check<T: Serialize + Default>(msg: &str, name: &str) {
            check_value(&T::default(), msg, name)
        }
        fn check_value<T: Serialize>(value: &T, msg: &str, name: &str) {
            let Ty::Struct(_, fields) = value.serialize(TypeOf).unwrap() else { panic!("{name} is not a struct") };
            let rust: Vec<(String, String)> = fields.iter().map(|(n, t)| (t.msg_name(), n.clone())).collect();
            assert_eq!(rust, msg_fields(msg), "{name}: Rust fields (type, name) differ from the .msg file");
        }
        check::<Metrics>(definitions::METRICS, "Metrics");
        check::<State>(definitions::STATE, "State");
        check::<RoadProfile>(definitions::ROAD_PROFILE, "RoadProfile");
        check::<ActuatorForce>(definitions::ACTUATOR_FORCE, "ActuatorForce");
        // Sequences show their element type only when they hold one.
        check_value(&RoadInput { front: vec![0.0], rear: vec![0.0], ..Default::default() }, definitions::ROAD_INPUT, "RoadInput");
        // The nested standard types, as std_msgs/Header and builtin_interfaces/Time define them.
        let Ty::Struct(_, h) = Header::default().serialize(TypeOf).unwrap() else { panic!() };
        let h: Vec<_> = h.iter().map(|(n, t)| (t.msg_name(), n.as_str())).collect();
        assert_eq!(h, vec![("builtin_interfaces/Time".to_string(), "stamp"), ("string".to_string(), "frame_id")]);
        let Ty::Struct(_, t) = Time::default().serialize(TypeOf).unwrap() else { panic!() };
        let t: Vec<_> = t.iter().map(|(n, t)| (t.msg_name(), n.as_str())).collect();
        assert_eq!(t, vec![("int32".to_string(), "sec"), ("uint32".to_string(), "nanosec")]);
        // And the check can fail: a field out of order is caught.
        let mut swapped = msg_fields(definitions::ACTUATOR_FORCE);
        swapped.swap(1, 2);
        assert_ne!(swapped, msg_fields(definitions::ACTUATOR_FORCE));
    }
}

/// Test-only: what a serde value looks like as a ROS type (field names, order and types), to
/// check the Rust mirror against the .msg files.
#[cfg(test)]
pub(super) mod probe {
    use serde::ser::{self, Impossible, Serialize, SerializeStruct};

    #[derive(Debug, Clone, PartialEq)]
    pub enum Ty {
        Prim(&'static str),
        Struct(&'static str, Vec<(String, Ty)>),
        /// A sequence, by the type of its first element (an empty one is unknown).
        Seq(Option<Box<Ty>>),
    }

    impl Ty {
        /// Name as a .msg file writes it.
        pub fn msg_name(&self) -> String {
            match self {
                Ty::Prim(p) => p.to_string(),
                Ty::Struct("Header", _) => "std_msgs/Header".into(),
                Ty::Struct("Time", _) => "builtin_interfaces/Time".into(),
                Ty::Struct(n, _) => n.to_string(),
                Ty::Seq(Some(e)) => format!("{}[]", e.msg_name()),
                Ty::Seq(None) => "?[]".into(),
            }
        }
    }

    #[derive(Debug)]
    pub struct E(String);
    impl std::fmt::Display for E {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(&self.0)
        }
    }
    impl std::error::Error for E {}
    impl ser::Error for E {
        fn custom<T: std::fmt::Display>(m: T) -> Self {
            E(m.to_string())
        }
    }

    pub struct TypeOf;
    pub struct Fields(&'static str, Vec<(String, Ty)>);
    pub struct Elements(Option<Box<Ty>>);

    impl ser::SerializeSeq for Elements {
        type Ok = Ty;
        type Error = E;
        fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), E> {
            if self.0.is_none() {
                self.0 = Some(Box::new(v.serialize(TypeOf)?));
            }
            Ok(())
        }
        fn end(self) -> Result<Ty, E> {
            Ok(Ty::Seq(self.0))
        }
    }

    impl SerializeStruct for Fields {
        type Ok = Ty;
        type Error = E;
        fn serialize_field<T: ?Sized + Serialize>(&mut self, key: &'static str, v: &T) -> Result<(), E> {
            self.1.push((key.to_string(), v.serialize(TypeOf)?));
            Ok(())
        }
        fn end(self) -> Result<Ty, E> {
            Ok(Ty::Struct(self.0, self.1))
        }
    }

    macro_rules! prim {
        ($($f:ident: $t:ty => $n:literal),*) => { $(fn $f(self, _: $t) -> Result<Ty, E> { Ok(Ty::Prim($n)) })* };
    }
    macro_rules! unsupported {
        ($($f:ident($($a:ty),*) -> $r:ty),*) => { $(fn $f(self, $(_: $a),*) -> Result<$r, E> { Err(E(stringify!($f).into())) })* };
    }

    impl ser::Serializer for TypeOf {
        type Ok = Ty;
        type Error = E;
        type SerializeSeq = Elements;
        type SerializeTuple = Impossible<Ty, E>;
        type SerializeTupleStruct = Impossible<Ty, E>;
        type SerializeTupleVariant = Impossible<Ty, E>;
        type SerializeMap = Impossible<Ty, E>;
        type SerializeStruct = Fields;
        type SerializeStructVariant = Impossible<Ty, E>;
        prim!(serialize_bool: bool => "bool", serialize_i8: i8 => "int8", serialize_i16: i16 => "int16",
              serialize_i32: i32 => "int32", serialize_i64: i64 => "int64", serialize_u8: u8 => "uint8",
              serialize_u16: u16 => "uint16", serialize_u32: u32 => "uint32", serialize_u64: u64 => "uint64",
              serialize_f32: f32 => "float32", serialize_f64: f64 => "float64", serialize_char: char => "char",
              serialize_str: &str => "string", serialize_bytes: &[u8] => "uint8[]");
        unsupported!(serialize_none() -> Ty, serialize_unit() -> Ty, serialize_unit_struct(&'static str) -> Ty,
                     serialize_unit_variant(&'static str, u32, &'static str) -> Ty,
                     serialize_tuple(usize) -> Impossible<Ty, E>,
                     serialize_tuple_struct(&'static str, usize) -> Impossible<Ty, E>,
                     serialize_tuple_variant(&'static str, u32, &'static str, usize) -> Impossible<Ty, E>,
                     serialize_map(Option<usize>) -> Impossible<Ty, E>,
                     serialize_struct_variant(&'static str, u32, &'static str, usize) -> Impossible<Ty, E>);
        fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<Ty, E> {
            Err(E("option".into()))
        }
        fn serialize_newtype_struct<T: ?Sized + Serialize>(self, _: &'static str, v: &T) -> Result<Ty, E> {
            v.serialize(self)
        }
        fn serialize_newtype_variant<T: ?Sized + Serialize>(self, _: &'static str, _: u32, _: &'static str, _: &T) -> Result<Ty, E> {
            Err(E("enum".into()))
        }
        fn serialize_seq(self, _: Option<usize>) -> Result<Elements, E> {
            Ok(Elements(None))
        }
        fn serialize_struct(self, n: &'static str, _: usize) -> Result<Fields, E> {
            Ok(Fields(n, Vec::new()))
        }
    }

    /// Fields `(type, name)` of a .msg text, constants and comments left out.
    pub fn msg_fields(text: &str) -> Vec<(String, String)> {
        text.lines()
            .map(|l| l.split('#').next().unwrap_or("").trim())
            .filter(|l| !l.is_empty() && !l.contains('='))
            .map(|l| {
                let mut it = l.split_whitespace();
                (it.next().unwrap_or("").to_string(), it.next().unwrap_or("").to_string())
            })
            .collect()
    }
}
