"""One half-car plant (half_car_node), the ROS way:

    ros2 launch half_car plant.launch.py
    ros2 launch half_car plant.launch.py absorber:=ines speed:=25.0 namespace:=car1
    ros2 launch half_car plant.launch.py params_file:=my.yaml record:=false
    ros2 launch half_car plant.launch.py --show-args

An argument left empty keeps the node's own default (docs/ros_node.md, `ros2 param describe`),
or the value params_file gives it: the file is applied first, then each argument given. They are
set as launch_ros global parameters (a `/**` section), after any an including launch file set
with SetParameter. plant.launch.xml is the same launch in XML.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, NotEqualsSubstitution
from launch_ros.actions import Node, SetParameter, SetParametersFromFile

# Arguments that set one parameter each when given: (argument, parameter, description).
PARAMETER_ARGUMENTS = [
    ("absorber", "absorber", "original | ines | ides"),
    ("speed", "speed", "Vehicle speed, m/s: a double, with its decimal point (25.0)"),
    ("road_source", "road.source", "iso8608 | harmonic | topic | file"),
    ("road_seed", "road.seed", "Seed of the random road (an integer)"),
    ("road_file", "road.file", "Road file replayed when road_source is file (CSV or MCAP of this node)"),
    ("use_sim_time", "use_sim_time", "true: run on simulated time and publish it on /clock"),
    ("real_time_factor", "real_time_factor", "In sim time: simulated s per wall s; 0.0 as fast as possible"),
    ("record", "record.enabled", "true | false: record every topic to MCAP"),
    ("record_path", "record.path", "MCAP file to record to (relative: to the folder ros2 launch runs in); "
                                   "the node's default is recordings/<namespace>_<node>_<UTC>_<pid>.mcap there"),
    ("stop_after_s", "stop_after_s", "Stop after this much simulated time, s (a double: 60.0)"),
]
EMPTY = " (empty: the node's default, or params_file's value)"


def given(name):
    """The launch argument `name` was given a value."""
    return IfCondition(NotEqualsSubstitution(LaunchConfiguration(name), ""))


def generate_launch_description():
    arguments = [
        DeclareLaunchArgument("namespace", default_value="",
                              description="Namespace of the plant, e.g. car1: its topics become /car1/half_car/... "
                                          "(empty: the root)"),
        DeclareLaunchArgument("node_name", default_value="half_car", description="Name of the node"),
        DeclareLaunchArgument("params_file", default_value="",
                              description="ROS 2 parameter YAML applied before the arguments, e.g. the installed "
                                          "share/half_car/params/ines.yaml (relative: to the folder ros2 launch runs "
                                          "in; empty: none)"),
        *[DeclareLaunchArgument(name, default_value="", description=text + EMPTY)
          for name, _, text in PARAMETER_ARGUMENTS],
        DeclareLaunchArgument("lockstep", default_value="false", choices=["true", "false"],
                              description="true: sync.mode lockstep, a controller in the loop: the plant waits for "
                                          "its force every control period (implies use_sim_time)"),
    ]
    parameters = [
        SetParametersFromFile(LaunchConfiguration("params_file"), condition=given("params_file")),
        *[SetParameter(name=param, value=LaunchConfiguration(name), condition=given(name))
          for name, param, _ in PARAMETER_ARGUMENTS],
        SetParameter(name="sync.mode", value="lockstep", condition=IfCondition(LaunchConfiguration("lockstep"))),
    ]
    # Ctrl-C: launch sends the node SIGINT, on which it finishes its recording and leaves the
    # graph (SIGTERM follows after sigterm_timeout, 5 s, and does the same).
    node = Node(package="half_car", executable="half_car_node", name=LaunchConfiguration("node_name"),
                namespace=LaunchConfiguration("namespace"), output="screen")
    return LaunchDescription([*arguments, GroupAction([*parameters, node])])
