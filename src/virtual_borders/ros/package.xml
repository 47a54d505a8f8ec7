<?xml version="1.0"?>
<!-- Makes this folder a ROS package, so roslaunch finds the nodes and launch files here:
     export ROS_PACKAGE_PATH="$(vborders ros package-path):$ROS_PACKAGE_PATH"
     The code itself is the Python package virtual_borders (pip install); nothing is built. -->
<package format="2">
  <name>virtual_borders</name>
  <version>0.1.0</version>
  <description>Interactive teaching of virtual borders to mobile robots: the teaching node and the simulator bridge.</description>
  <maintainer email="virtual-borders@example.org">virtual-borders</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rospy</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
</package>
