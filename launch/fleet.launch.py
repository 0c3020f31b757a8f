"""A fleet: `count` plants (plant.launch.py each), in the namespaces car1 ... carN, each on its
own random road (road.seed = its number) and recording to its own file:

    ros2 launch half_car fleet.launch.py
    ros2 launch half_car fleet.launch.py count:=5 absorber:=ines speed:=25.0
    ros2 launch half_car fleet.launch.py --show-args

Every argument of plant.launch.py but namespace, node_name, road_seed, record_path and lockstep
(a fleet has no controller: closed_loop.launch.py has) is taken and given to every plant (the recordings are named by namespace: recordings/carN_half_car_...mcap in
the folder ros2 launch runs in).
"""

import importlib.util
import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, IncludeLaunchDescription, OpaqueFunction
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration

HERE = os.path.dirname(os.path.abspath(__file__))
# Set per plant, or not offered: lockstep would leave every plant waiting for a controller.
PER_PLANT = {"namespace", "node_name", "road_seed", "record_path", "lockstep"}


def plant_arguments():
    """plant.launch.py's own declarations (one list of arguments, not a copy)."""
    spec = importlib.util.spec_from_file_location("half_car_plant_launch", os.path.join(HERE, "plant.launch.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return [a for a in module.generate_launch_description().entities
            if isinstance(a, DeclareLaunchArgument) and a.name not in PER_PLANT]


def plants(context):
    text = LaunchConfiguration("count").perform(context)
    try:
        count = int(text)
    except ValueError:
        count = 0
    if not 1 <= count <= 100:
        raise ValueError(f"count:={text}: give a whole number of plants from 1 to 100")
    return [
        GroupAction([IncludeLaunchDescription(
            PythonLaunchDescriptionSource(os.path.join(HERE, "plant.launch.py")),
            launch_arguments={"namespace": f"car{i}", "node_name": "half_car", "road_seed": str(i), "record_path": "",
                              "lockstep": "false"}.items())])
        for i in range(1, count + 1)
    ]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("count", default_value="3", description="Number of plants, 1 to 100"),
        *plant_arguments(),
        OpaqueFunction(function=plants),
    ])
