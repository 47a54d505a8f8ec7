<?xml version="1.0"?>
<!--
  Teach virtual borders on a robot: TurtleBot 2 defaults (Kobuki base, Astra/Kinect RGB camera,
  amcl on a map served by map_server). Start the robot's bringup, amcl and map_server first, then

    export ROS_PACKAGE_PATH="$(vborders ros package-path):$ROS_PACKAGE_PATH"
    roslaunch virtual_borders teach.launch.xml

  Show the cube: green = follow me, blue = record the border, red = end; then put the cube on
  the side to keep off and step back. The posterior appears on /virtual_borders/map.
-->
<launch>
  <!-- clear_params on each node: its private parameters left on the master by an earlier run
       (another launch file, a bad _rate:=0 on a command line) are deleted before it starts. -->
  <arg name="camera" default="/camera/rgb" doc="camera namespace: image_raw and camera_info below it"/>
  <arg name="camera_frame" default="camera_rgb_optical_frame" doc="optical frame; the mount is read from tf"/>
  <arg name="base_frame" default="base_footprint" doc="robot frame on the floor"/>
  <!-- Kobuki through the velocity multiplexer, at teleop priority so that it overrides move_base. -->
  <arg name="cmd_vel" default="/cmd_vel_mux/input/teleop"/>
  <arg name="map" default="/map" doc="the prior map topic (ignored when prior_map_yaml is set)"/>
  <arg name="prior_map_yaml" default="" doc="prior map file instead of the topic"/>
  <arg name="output_yaml" default="$(env HOME)/virtual_borders/map.yaml" doc="~save writes here"/>

  <node clear_params="true" pkg="virtual_borders" type="teach" name="virtual_borders" output="screen" required="true">
    <remap from="camera/image_raw" to="$(arg camera)/image_raw"/>
    <remap from="camera/camera_info" to="$(arg camera)/camera_info"/>
    <remap from="cmd_vel" to="$(arg cmd_vel)"/>
    <remap from="map" to="$(arg map)"/>

    <param name="map_frame" value="map"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="camera_frame" value="$(arg camera_frame)"/>
    <param name="prior_map_yaml" value="$(arg prior_map_yaml)"/>
    <param name="output_yaml" value="$(arg output_yaml)"/>
    <param name="auto_save" value="true"/>
    <param name="resume" value="false"/>
    <param name="stale_timeout" value="0.4"/>
    <param name="rate" value="20.0"/>

    <!-- The cube: 10 cm faces with 8 cm ArUco markers of DICT_4X4_50. -->
    <param name="marker_dictionary" value="DICT_4X4_50"/>
    <param name="green_id" value="0"/>
    <param name="blue_id" value="1"/>
    <param name="red_id" value="2"/>
    <param name="marker_length" value="0.08"/>
    <param name="cube_size" value="0.10"/>

    <!-- The paper's method: the border is the robot's path; the keep-off point from the marker pose. -->
    <param name="border_source" value="robot_path"/>
    <param name="keep_off_method" value="exact"/>
    <param name="done_after_still" value="10.0"/>
    <param name="max_linear_speed" value="0.4"/>
    <param name="max_angular_speed" value="1.5"/>
  </node>
</launch>
