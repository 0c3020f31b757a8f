"""The closed loop: a plant (plant.launch.py, every argument of it) and the example sky-hook
controller (skyhook_controller) in the same namespace, which answers each State with a force:

    ros2 launch half_car closed_loop.launch.py
    ros2 launch half_car closed_loop.launch.py lockstep:=true c_sky:=4000.0 namespace:=car1
    ros2 launch half_car closed_loop.launch.py --show-args

With lockstep:=true every control period waits for the controller's answer (repeatable runs,
bit for bit); without it the plant runs on and takes each force when it arrives. When either
process ends, the launch ends the other.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription, RegisterEventHandler, Shutdown
from launch.event_handlers import OnProcessExit
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node


def generate_launch_description():
    here = os.path.dirname(os.path.abspath(__file__))
    controller = Node(
        package="half_car", executable="skyhook_controller", output="screen",
        namespace=LaunchConfiguration("namespace"),
        # The plant's topics by its node name (relative: in the shared namespace).
        remappings=[("half_car/state", PathJoinSubstitution([LaunchConfiguration("node_name"), "state"])),
                    ("half_car/actuator_force",
                     PathJoinSubstitution([LaunchConfiguration("node_name"), "actuator_force"]))],
        parameters=[{"c_sky": LaunchConfiguration("c_sky"), "max_force": LaunchConfiguration("max_force")}],
    )
    return LaunchDescription([
        DeclareLaunchArgument("c_sky", default_value="2000.0", description="Sky-hook gain, N s/m (a double, >= 0)"),
        DeclareLaunchArgument("max_force", default_value="3000.0",
                              description="Controller's force limit per axle, N (a double, > 0)"),
        IncludeLaunchDescription(PythonLaunchDescriptionSource(os.path.join(here, "plant.launch.py"))),
        controller,
        # A loop with one half is no loop: when either process ends (a refused argument, a crash,
        # stop_after_s), the launch ends the other (SIGINT: the plant finishes its recording).
        RegisterEventHandler(OnProcessExit(on_exit=[Shutdown(reason="a process of the closed loop ended")])),
    ])
