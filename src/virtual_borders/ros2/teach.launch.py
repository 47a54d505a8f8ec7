"""Launch the virtual_borders teaching node beside Nav2's keepout filter info server.

Untested here: the launch package is not on PyPI, so this file is not run by the project's
tests (the node and its parameters are). Use it with a ROS 2 installation that has Nav2:

    ros2 launch "$(python -c 'import virtual_borders.ros2 as m; print(m.__path__[0])')/teach.launch.py" \
        prior_map_yaml:=/maps/lab.yaml

The teaching node runs as the ``vborders`` command (it is a Python package, not an ament
package); the filter info server points Nav2's KeepoutFilter at the node's live mask topic.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node


def generate_launch_description() -> LaunchDescription:
    use_sim_time = LaunchConfiguration("use_sim_time")
    return LaunchDescription([
        DeclareLaunchArgument("use_sim_time", default_value="false"),
        DeclareLaunchArgument("prior_map_yaml", default_value="",
                              description="prior map file; empty: the node subscribes to /map"),
        DeclareLaunchArgument("output_yaml", default_value="", description="where ~/save writes the taught map"),
        ExecuteProcess(
            cmd=["vborders", "ros2", "teach", "--ros-args",
                 "-p", ["use_sim_time:=", use_sim_time],
                 "-p", ["prior_map_yaml:=", LaunchConfiguration("prior_map_yaml")],
                 "-p", ["output_yaml:=", LaunchConfiguration("output_yaml")],
                 "-r", "camera/image_raw:=/camera/image_raw",
                 "-r", "camera/camera_info:=/camera/camera_info"],
            output="screen",
        ),
        LifecycleNode(
            package="nav2_map_server",
            executable="costmap_filter_info_server",
            name="costmap_filter_info_server",
            namespace="",
            parameters=[{
                "use_sim_time": use_sim_time,
                "type": 0,  # keepout
                "filter_info_topic": "/costmap_filter_info",
                "mask_topic": "/virtual_borders/keepout_mask",
                "base": 0.0,
                "multiplier": 1.0,
            }],
        ),
        Node(
            package="nav2_lifecycle_manager",
            executable="lifecycle_manager",
            name="lifecycle_manager_virtual_borders",
            parameters=[{"use_sim_time": use_sim_time, "autostart": True,
                         "node_names": ["costmap_filter_info_server"]}],
        ),
    ])
