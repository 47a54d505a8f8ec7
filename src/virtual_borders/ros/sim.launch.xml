<?xml version="1.0"?>
<!--
  The simulated robot and the teaching node together, on simulated time:

    roslaunch virtual_borders sim.launch.xml scenario:=$(pwd)/scenario.yaml

  Watch it in RViz (fixed frame map): /virtual_borders/map, /virtual_borders/markers,
  /camera/image_raw. The sim's ground truth is on /virtual_borders_sim/ground_truth.
-->
<launch>
  <arg name="scenario" doc="absolute path of a simulator scenario YAML"/>
  <arg name="pace" default="--lockstep" doc="--lockstep (as fast as the teaching node, no dropped frames) or --speed FACTOR"/>
  <param name="/use_sim_time" value="true"/>
  <!-- clear_params on each node: private parameters left on the master by an earlier run (e.g.
       teach.launch.xml's base_frame) are deleted before it starts. -->

  <node clear_params="true" pkg="virtual_borders" type="sim" name="virtual_borders_sim" output="screen" required="true"
        args="$(arg scenario) $(arg pace)"/>
  <node clear_params="true" pkg="virtual_borders" type="teach" name="virtual_borders" output="screen">
    <param name="camera_frame" value="camera_optical_frame"/>
  </node>
</launch>
