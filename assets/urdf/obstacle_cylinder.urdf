<?xml version="1.0"?>
<!--
  Static cylinder obstacle, radius 0.10 m, height 0.50 m (fixed base: mass 0).
  The simulator loads it with globalScaling = radius / 0.10, so the scenario's radius is the
  one source of truth; the height scales with it (only the planar footprint matters here).
-->
<robot name="obstacle_cylinder">
  <material name="obstacle"><color rgba="0.55 0.55 0.55 1"/></material>
  <link name="base_link">
    <inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.10" length="0.50"/></geometry><material name="obstacle"/></visual>
    <collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.10" length="0.50"/></geometry></collision>
  </link>
</robot>
