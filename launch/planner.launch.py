"""Launch the planner node and the scenario publisher with the installed config/planner.yaml.

    ros2 launch uav_manip_planner planner.launch.py
    ros2 launch uav_manip_planner planner.launch.py scenario:=square_over_hill variant:=1 record_dir:=/tmp/runs

Arguments: ``scenario`` (a name in the installed scenarios/ or a YAML path),
``variant`` and ``record_dir`` (empty: no MCAP logs); they override the
parameter file's values for both nodes (``record_dir`` the planner's only).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

PACKAGE = "uav_manip_planner"


def generate_launch_description() -> LaunchDescription:
    params = PathJoinSubstitution([FindPackageShare(PACKAGE), "config", "planner.yaml"])
    scene = {"scenario": ParameterValue(LaunchConfiguration("scenario"), value_type=str),
             "variant": ParameterValue(LaunchConfiguration("variant"), value_type=str)}
    record = {"record_dir": ParameterValue(LaunchConfiguration("record_dir"), value_type=str)}
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="square_on_surface",
                              description="scenario: a name in the installed scenarios/ or a path to a YAML"),
        DeclareLaunchArgument("variant", default_value="1", description="variant of the scenario"),
        DeclareLaunchArgument("record_dir", default_value="",
                              description="folder for one MCAP bag per planned request; empty: none"),
        Node(package=PACKAGE, executable="planner_node", name="uav_manip_planner", output="screen",
             parameters=[params, scene, record]),
        Node(package=PACKAGE, executable="scenario_publisher", name="scenario_publisher", output="screen",
             parameters=[params, scene]),
    ])
