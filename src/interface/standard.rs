//! The plant in the standard ROS interfaces every tool reads (docs/ros_node.md, "Standard
//! interfaces"): the tf tree (REP 105 `odom -> base_link`, REP 103 axes: x forward, y left, z
//! up), `sensor_msgs/Imu` at the body's centre of mass (REP 145: specific force), one
//! `sensor_msgs/JointState` of the suspension, absorber and tyre joints, and the URDF those
//! joints belong to. Plain functions of a sample and the plant's parameters: no transport.
//!
//! Geometry (model section 1 has none: heights are for display and are fixed here):
//! `base_link` is the body's centre of mass, `RIDE_HEIGHT_M + WHEEL_RADIUS_M` above the road at
//! static equilibrium; a wheel centre is `RIDE_HEIGHT_M` below its body corner at equilibrium,
//! an absorber node half way; a tyre's contact point `WHEEL_RADIUS_M` below its wheel centre.
//! Every joint is prismatic along -z of its parent: its position is the model's extension.

use super::{Header, Time};
use crate::physics::{HalfCar, HalfCarInputs, HalfCarParams, HalfCarState, Ix};
use ros2_interfaces_jazzy_serde::geometry_msgs::msg::{Quaternion, Transform, TransformStamped, Vector3};
use ros2_interfaces_jazzy_serde::sensor_msgs::msg::{Imu, JointState};
use ros2_interfaces_jazzy_serde::tf2_msgs::msg::TFMessage;

/// Static distance from a body corner down to its wheel centre, m (display geometry).
pub const RIDE_HEIGHT_M: f64 = 0.35;
/// Static distance from a wheel centre down to the road, m (display geometry).
pub const WHEEL_RADIUS_M: f64 = 0.3;

/// The frame names, with the plant's `frame_prefix` (several plants share one tf tree).
#[derive(Clone, Debug, PartialEq)]
pub struct Frames {
    pub odom: String,
    pub base_link: String,
    pub imu_link: String,
    /// Per axle (front, rear): the wheel centre, the absorber node and the tyre's contact point
    /// (`front_absorber_node`: the joint is `front_absorber`, and SDFormat wants link and joint
    /// names apart).
    pub wheel: [String; 2],
    pub absorber: [String; 2],
    pub contact: [String; 2],
}

impl Frames {
    pub fn new(prefix: &str) -> Frames {
        let f = |n: &str| format!("{prefix}{n}");
        Frames {
            odom: f("odom"),
            base_link: f("base_link"),
            imu_link: f("imu_link"),
            wheel: [f("front_wheel"), f("rear_wheel")],
            absorber: [f("front_absorber_node"), f("rear_absorber_node")],
            contact: [f("front_contact"), f("rear_contact")],
        }
    }

    /// The prefix a plant takes when `frame_prefix` is empty: its namespace (`/car1` ->
    /// `car1/`; the root namespace -> none), as robot_state_publisher users write it.
    pub fn default_prefix(namespace: &str) -> String {
        let ns = namespace.trim_matches('/');
        if ns.is_empty() { String::new() } else { format!("{ns}/") }
    }
}

/// Joint names, as the URDF and every JointState name them: suspensions, absorbers (only for
/// a variant with absorber nodes), tyres.
pub const SUSPENSION_JOINTS: [&str; 2] = ["front_suspension", "rear_suspension"];
pub const ABSORBER_JOINTS: [&str; 2] = ["front_absorber", "rear_absorber"];
pub const TYRE_JOINTS: [&str; 2] = ["front_tyre", "rear_tyre"];

/// The rotation by `pitch` about y (REP 103: positive pitch is nose down; model section 1).
pub fn pitch_quaternion(pitch: f64) -> Quaternion {
    let (s, c) = (0.5 * pitch).sin_cos();
    Quaternion { x: 0.0, y: s, z: 0.0, w: c }
}

fn v3(x: f64, y: f64, z: f64) -> Vector3 {
    Vector3 { x, y, z }
}

fn transform(stamp: &Time, parent: &str, child: &str, translation: Vector3, rotation: Quaternion) -> TransformStamped {
    TransformStamped {
        header: Header { stamp: stamp.clone(), frame_id: parent.to_string() },
        child_frame_id: child.to_string(),
        transform: Transform { translation, rotation },
    }
}

/// Extensions and their rates per axle: suspension (corner - wheel), absorber (corner - node),
/// tyre (wheel - road), m and m/s.
struct Extensions {
    suspension: [(f64, f64); 2],
    absorber: [(f64, f64); 2],
    tyre: [(f64, f64); 2],
}

fn extensions(plant: &HalfCar, x: &HalfCarState, road: [f64; 2], road_rate: [f64; 2]) -> Extensions {
    let axle = |i: usize| {
        let (zc, vc) = plant.corner(x, i);
        let (zu, vu) = (x[Ix::zu(i)], x[Ix::vu(i)]);
        ((zc - zu, vc - vu), (zc - x[Ix::zb(i)], vc - x[Ix::vb(i)]), (zu - road[i], vu - road_rate[i]))
    };
    let (f, r) = (axle(0), axle(1));
    Extensions { suspension: [f.0, r.0], absorber: [f.1, r.1], tyre: [f.2, r.2] }
}

/// The moving part of the tf tree at one sample: `odom -> base_link` (the distance travelled
/// `x_m` forward, the heave above the static ride height, the pitch), `base_link -> wheel`,
/// `base_link -> absorber` (variants with absorber nodes) and `wheel -> contact`.
pub fn tf_message(plant: &HalfCar, frames: &Frames, stamp: &Time, x_m: f64, x: &HalfCarState, road: [f64; 2]) -> TFMessage {
    let v = &plant.params().vehicle;
    let e = extensions(plant, x, road, [0.0; 2]);
    let level = Quaternion::default();
    let arm = [v.lf, -v.lr];
    let mut transforms = vec![transform(
        stamp,
        &frames.odom,
        &frames.base_link,
        v3(x_m, 0.0, WHEEL_RADIUS_M + RIDE_HEIGHT_M + x[Ix::ZS]),
        pitch_quaternion(x[Ix::PHI]),
    )];
    for i in 0..2 {
        transforms.push(transform(stamp, &frames.base_link, &frames.wheel[i], v3(arm[i], 0.0, -RIDE_HEIGHT_M - e.suspension[i].0), level.clone()));
        if plant.kind().has_node() {
            let z = -0.5 * RIDE_HEIGHT_M - e.absorber[i].0;
            transforms.push(transform(stamp, &frames.base_link, &frames.absorber[i], v3(arm[i], 0.0, z), level.clone()));
        }
        transforms.push(transform(stamp, &frames.wheel[i], &frames.contact[i], v3(0.0, 0.0, -WHEEL_RADIUS_M - e.tyre[i].0), level.clone()));
    }
    TFMessage { transforms }
}

/// The fixed part of the tf tree (`/tf_static`): the IMU at the centre of mass.
pub fn tf_static_message(frames: &Frames, stamp: &Time) -> TFMessage {
    TFMessage { transforms: vec![transform(stamp, &frames.base_link, &frames.imu_link, v3(0.0, 0.0, 0.0), Quaternion::default())] }
}

/// Variance on the diagonal of the IMU's covariances: the model's values are exact (to the
/// integrator's accuracy), but an all-zero matrix means "unknown" to sensor_msgs/Imu readers.
pub const IMU_VARIANCE: f64 = 1e-12;

/// An ideal IMU at the centre of mass, in `imu_link` (axes of `base_link`): specific force
/// `R^T (a + g e_z)` with `a = (0, 0, zs'')` (the speed is constant: no longitudinal
/// acceleration), so at rest `linear_acceleration.z = g`; the pitch rate about y; the pitch as
/// orientation in `odom` (REP 145). Noise-free: the covariances are [`IMU_VARIANCE`] on the
/// diagonal (known, all three provided).
pub fn imu_message(frames: &Frames, stamp: &Time, g: f64, x: &HalfCarState, body_accel: f64) -> Imu {
    let (s, c) = x[Ix::PHI].sin_cos();
    let f = body_accel + g;
    let known = [IMU_VARIANCE, 0.0, 0.0, 0.0, IMU_VARIANCE, 0.0, 0.0, 0.0, IMU_VARIANCE];
    Imu {
        header: Header { stamp: stamp.clone(), frame_id: frames.imu_link.clone() },
        orientation: pitch_quaternion(x[Ix::PHI]),
        orientation_covariance: known,
        angular_velocity: v3(0.0, x[Ix::VPHI], 0.0),
        angular_velocity_covariance: known,
        // R = rotation about y by phi (body to odom); R^T (0, 0, f) = (-f sin phi, 0, f cos phi).
        linear_acceleration: v3(-f * s, 0.0, f * c),
        linear_acceleration_covariance: known,
    }
}

/// The joints' state: position = extension (m), velocity (m/s), effort = the force of the
/// joint's elements along it, positive extending (N: the actuator's sign, so a suspension
/// joint's effort includes the actuator force it was given).
pub fn joint_state_message(plant: &HalfCar, stamp: &Time, x: &HalfCarState, u: &HalfCarInputs, road_rate: [f64; 2]) -> JointState {
    let e = extensions(plant, x, u.road, road_rate);
    let forces = [plant.axle_forces(x, u, 0), plant.axle_forces(x, u, 1)];
    let mut j = JointState { header: Header { stamp: stamp.clone(), frame_id: String::new() }, ..Default::default() };
    let mut push = |name: &str, (p, v): (f64, f64), effort: f64| {
        j.name.push(name.to_string());
        j.position.push(p);
        j.velocity.push(v);
        j.effort.push(effort);
    };
    for i in 0..2 {
        push(SUSPENSION_JOINTS[i], e.suspension[i], -forces[i].fs);
    }
    if plant.kind().has_node() {
        for i in 0..2 {
            push(ABSORBER_JOINTS[i], e.absorber[i], -forces[i].fb);
        }
    }
    for i in 0..2 {
        push(TYRE_JOINTS[i], e.tyre[i], -forces[i].ft);
    }
    j
}

/// The hardware plugin of ros2_control's topic-based interface (ros-controls'
/// topic_based_hardware_interfaces), as a URDF `<ros2_control>` block names it.
pub const ROS2_CONTROL_PLUGIN: &str = "joint_state_topic_hardware_interface/JointStateTopicSystem";

/// The `<ros2_control>` block of the URDF for `urdf`'s last argument: a system of the two
/// suspension joints, each with an effort command interface and position, velocity and effort
/// state interfaces, on the plant's topics. `trigger_joint_command_threshold` -1: the plugin
/// sends a command every cycle (it compares position commands, which an effort joint never
/// has, against the states, and would stay silent while the joints are near zero).
pub fn ros2_control_block(robot_name: &str, state_topic: &str, command_topic: &str) -> String {
    let mut s = format!(
        "  <ros2_control name=\"{}\" type=\"system\">\n    <hardware>\n      <plugin>{ROS2_CONTROL_PLUGIN}</plugin>\n      <param name=\"joint_states_topic\">{}</param>\n      <param name=\"joint_commands_topic\">{}</param>\n      <param name=\"trigger_joint_command_threshold\">-1</param>\n    </hardware>\n",
        xml(robot_name),
        xml(state_topic),
        xml(command_topic)
    );
    for joint in SUSPENSION_JOINTS {
        s += &format!(
            "    <joint name=\"{joint}\">\n      <command_interface name=\"effort\"/>\n      <state_interface name=\"position\"/>\n      <state_interface name=\"velocity\"/>\n      <state_interface name=\"effort\"/>\n    </joint>\n"
        );
    }
    s + "  </ros2_control>\n"
}

/// Most joint names a refused joint command quotes.
const QUOTED_NAMES: usize = 4;

/// The actuator forces an effort command of the topic-based ros2_control interface asks for:
/// the efforts of `front_suspension` and `rear_suspension` (N, positive extending: the sign of
/// `ActuatorForce`), stamped as the command is. Refused, with the reason, when the efforts do
/// not pair with the names or a suspension joint is missing (the plugin sends every joint of
/// its block with each command).
pub fn actuator_command(m: &JointState) -> Result<super::ActuatorForce, String> {
    let names = || {
        let shown: Vec<String> = m.name.iter().take(QUOTED_NAMES).map(|n| format!("{:?}", n.chars().take(64).collect::<String>())).collect();
        let more = m.name.len().saturating_sub(QUOTED_NAMES);
        if more > 0 { format!("[{}, and {more} more]", shown.join(", ")) } else { format!("[{}]", shown.join(", ")) }
    };
    if m.effort.len() != m.name.len() {
        return Err(format!(
            "a joint command with {} names and {} efforts: each joint needs its effort (command interface effort for {} and {})",
            m.name.len(),
            m.effort.len(),
            SUSPENSION_JOINTS[0],
            SUSPENSION_JOINTS[1]
        ));
    }
    for joint in SUSPENSION_JOINTS {
        if m.name.iter().filter(|n| *n == joint).count() > 1 {
            return Err(format!("a joint command names {joint} more than once: each joint once, with its effort"));
        }
    }
    let effort = |joint: &str| m.name.iter().position(|n| n == joint).map(|i| m.effort[i]);
    match (effort(SUSPENSION_JOINTS[0]), effort(SUSPENSION_JOINTS[1])) {
        (Some(front), Some(rear)) => Ok(super::ActuatorForce { header: m.header.clone(), front, rear }),
        _ => Err(format!("a joint command must name {} and {}; it named {}", SUSPENSION_JOINTS[0], SUSPENSION_JOINTS[1], names())),
    }
}

/// The URDF joints' effort limit, N: the largest `actuator.max_force` there may be.
const EFFORT_LIMIT_N: f64 = crate::config::settings::limits::MAX_ACTUATOR_FORCE.max;
/// Width of a wheel (display), m.
const WHEEL_WIDTH_M: f64 = 0.2;

/// A wheel's inertia about a diameter: a solid cylinder of radius `WHEEL_RADIUS_M`, width
/// `WHEEL_WIDTH_M`.
fn wheel_i_across(m: f64) -> f64 {
    m * (3.0 * WHEEL_RADIUS_M.powi(2) + WHEEL_WIDTH_M.powi(2)) / 12.0
}

/// Roll and yaw inertias for a body whose pitch inertia is the model's `i_phi`: those of a box
/// of the body's size, moved as little as needed for a physical tensor (each principal moment
/// at most the sum of the others; simulators that read the URDF check it).
fn body_roll_yaw_inertia(ixx_box: f64, iyy: f64, izz_box: f64) -> (f64, f64) {
    let izz = izz_box.max(iyy - ixx_box).min(ixx_box + iyy);
    let ixx = ixx_box.min(iyy + izz);
    (ixx, izz)
}

/// Escape text for an XML attribute.
fn xml(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&apos;")
}

/// The URDF of the half-car (`robot_description`, as robot_state_publisher publishes it): the
/// body (mass ms, pitch inertia I_phi), the wheels (mu), the absorber nodes (massless: the
/// inerter's inertance b is between its terminals, not a mass), the contact points, and
/// the joints of [`joint_state_message`] with the tf tree's geometry, named with `frames`.
/// `ros2_control` is the `<ros2_control>` block, if any, appended inside `<robot>`.
pub fn urdf(params: &HalfCarParams, frames: &Frames, robot_name: &str, ros2_control: &str) -> String {
    let v = &params.vehicle;
    let mut s = format!("<?xml version=\"1.0\"?>\n<robot name=\"{}\">\n", xml(robot_name));
    let length = v.lf + v.lr;
    // The body as a box centred at the centre of mass; only m and I_phi are the model's, the
    // roll and yaw inertias are the box's (the half-car has no roll or yaw).
    let (w, h) = (1.6, 0.3);
    let box_i = |a: f64, b: f64| v.ms * (a * a + b * b) / 12.0;
    let (ixx, izz) = body_roll_yaw_inertia(box_i(w, h), v.i_phi, box_i(length, w));
    s += &format!(
        "  <link name=\"{}\">\n    <inertial><mass value=\"{:?}\"/><inertia ixx=\"{:?}\" ixy=\"0\" ixz=\"0\" iyy=\"{:?}\" iyz=\"0\" izz=\"{:?}\"/></inertial>\n    <visual><origin xyz=\"{:?} 0 0\"/><geometry><box size=\"{:?} {w:?} {h:?}\"/></geometry></visual>\n  </link>\n",
        xml(&frames.base_link), v.ms, ixx, v.i_phi, izz, 0.5 * (v.lf - v.lr), length
    );
    s += &format!("  <link name=\"{}\"/>\n", xml(&frames.imu_link));
    s += &format!(
        "  <joint name=\"imu_joint\" type=\"fixed\"><parent link=\"{}\"/><child link=\"{}\"/><origin xyz=\"0 0 0\"/></joint>\n",
        xml(&frames.base_link),
        xml(&frames.imu_link)
    );
    let axles = [(&v.front, v.lf), (&v.rear, -v.lr)];
    for i in 0..2 {
        let (axle, arm) = axles[i];
        let prismatic = |name: &str, parent: &str, child: &str, xyz: String| {
            format!(
                "  <joint name=\"{name}\" type=\"prismatic\"><parent link=\"{}\"/><child link=\"{}\"/><origin xyz=\"{xyz}\"/><axis xyz=\"0 0 -1\"/><limit lower=\"-1\" upper=\"1\" effort=\"{EFFORT_LIMIT_N:?}\" velocity=\"100\"/></joint>\n",
                xml(parent),
                xml(child)
            )
        };
        s += &format!(
            "  <link name=\"{}\">\n    <inertial><mass value=\"{:?}\"/><inertia ixx=\"{:?}\" ixy=\"0\" ixz=\"0\" iyy=\"{:?}\" iyz=\"0\" izz=\"{:?}\"/></inertial>\n    <visual><origin rpy=\"1.5707963267948966 0 0\"/><geometry><cylinder radius=\"{WHEEL_RADIUS_M:?}\" length=\"0.2\"/></geometry></visual>\n  </link>\n",
            xml(&frames.wheel[i]),
            axle.mu,
            wheel_i_across(axle.mu),
            0.5 * axle.mu * WHEEL_RADIUS_M.powi(2),
            wheel_i_across(axle.mu)
        );
        s += &prismatic(SUSPENSION_JOINTS[i], &frames.base_link, &frames.wheel[i], format!("{arm:?} 0 {:?}", -RIDE_HEIGHT_M));
        if params.kind.has_node() {
            s += &format!("  <link name=\"{}\"><visual><geometry><sphere radius=\"0.05\"/></geometry></visual></link>\n", xml(&frames.absorber[i]));
            s += &prismatic(ABSORBER_JOINTS[i], &frames.base_link, &frames.absorber[i], format!("{arm:?} 0 {:?}", -0.5 * RIDE_HEIGHT_M));
        }
        s += &format!("  <link name=\"{}\"/>\n", xml(&frames.contact[i]));
        s += &prismatic(TYRE_JOINTS[i], &frames.wheel[i], &frames.contact[i], format!("0 0 {:?}", -WHEEL_RADIUS_M));
    }
    s += ros2_control;
    s += "</robot>\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(names: &[&str], efforts: &[f64]) -> JointState {
        JointState { name: names.iter().map(|n| n.to_string()).collect(), effort: efforts.to_vec(), ..Default::default() }
    }

    #[test]
    fn a_joint_command_becomes_the_actuator_forces_of_its_suspension_joints() {
        let mut m = command(&["rear_suspension", "front_suspension"], &[-50.0, 120.0]);
        m.header.stamp = Time { sec: 3, nanosec: 5 };
        let a = actuator_command(&m).unwrap();
        assert_eq!((a.front, a.rear, a.header.stamp.sec, a.header.stamp.nanosec), (120.0, -50.0, 3, 5));
        let e = actuator_command(&command(&["front_suspension", "front_suspension", "rear_suspension"], &[1.0, 2.0, 3.0])).unwrap_err();
        assert!(e.contains("front_suspension more than once"), "{e}");
        let e = actuator_command(&command(&["front_suspension", "rear_suspension"], &[1.0])).unwrap_err();
        assert!(e.contains("2 names and 1 efforts"), "{e}");
        let many: Vec<String> = (0..100).map(|i| format!("joint{i}")).collect();
        let many: Vec<&str> = many.iter().map(String::as_str).collect();
        let e = actuator_command(&command(&many, &[0.0; 100])).unwrap_err();
        assert!(e.contains("front_suspension and rear_suspension") && e.contains("and 96 more") && e.len() < 300, "{e}");
    }

    #[test]
    fn the_ros2_control_block_names_the_plugin_the_topics_and_effort_joints() {
        let b = ros2_control_block("half_car", "/robot_joint_states", "/robot_joint_commands");
        assert!(b.contains(ROS2_CONTROL_PLUGIN));
        assert!(b.contains("<param name=\"joint_states_topic\">/robot_joint_states</param>"));
        assert!(b.contains("<param name=\"joint_commands_topic\">/robot_joint_commands</param>"));
        assert_eq!(b.matches("<command_interface name=\"effort\"/>").count(), 2);
        for j in SUSPENSION_JOINTS {
            assert!(b.contains(&format!("<joint name=\"{j}\">")));
        }
    }

    #[test]
    fn the_body_inertia_is_physical_for_any_vehicle() {
        for ms in [10.0, 690.0, 20000.0] {
            for i_phi in [1.0, 1222.0, 1e5] {
                for length in [0.1, 2.8, 20.0] {
                    let box_i = |a: f64, b: f64| ms * (a * a + b * b) / 12.0;
                    let (ixx, izz) = body_roll_yaw_inertia(box_i(1.6, 0.3), i_phi, box_i(length, 1.6));
                    let (a, b, c) = (ixx, i_phi, izz);
                    assert!(a > 0.0 && c > 0.0, "{ms} {i_phi} {length}");
                    let tol = 1e-12 * (a + b + c);
                    assert!(a <= b + c + tol && b <= a + c + tol && c <= a + b + tol, "{a} {b} {c}");
                }
            }
        }
        // A box that is already physical with the model's i_phi is left as it is.
        assert_eq!(body_roll_yaw_inertia(600.0, 1000.0, 700.0), (600.0, 700.0));
    }

    #[test]
    fn frame_names_take_the_prefix() {
        let f = Frames::new(&Frames::default_prefix("/car1"));
        assert_eq!((f.odom.as_str(), f.absorber[1].as_str()), ("car1/odom", "car1/rear_absorber_node"));
        assert_eq!(Frames::default_prefix("/"), "");
        assert_eq!(Frames::default_prefix("/a/b"), "a/b/");
    }
}
