<?xml version="1.0"?>
<!--
  Target robot: the same drive train and dynamics as robot.urdf, painted red with a mast so it reads differently in recordings and camera images. Four-wheel, two-motor skid-steer robot, sized like the thesis robots (footprint about
  0.30 m x 0.29 m, 2.0 kg). The chassis box is 0.30 m long, 2 cm longer than the wheels reach:
  it is the bumper, so that robots meeting head-on touch chassis to chassis and not spinning
  tyre to spinning tyre (which would lock both like gears).

  Drive train: one DC motor per side. The two wheels of a side are coupled rigidly (a chain:
  the simulator adds a 1:1 gear constraint between front and rear wheel joints), and the
  motor's torque is applied half to each wheel, so the pair always turns at one speed and one
  encoder per side measures it.

  Wheels: the collision shape is a sphere (a cylinder's edge contact makes a skid-steer robot
  hop and drift in Bullet); the visual stays a cylinder. The wheel's inertial frame is left
  unrotated so that its local y axis is the axle: the simulator sets anisotropic friction in
  that frame (full along the rolling direction, reduced along the axle) so the robot can turn
  in place the way a real skid-steer robot scrubs its tyres sideways.

  The fiducial plate on top is what the overhead camera tracks: a 0.20 m square at
  z = 0.125 m above the ground in the base frame (its corners are read by the mocap model).
-->
<robot name="testbed_target">
  <material name="chassis"><color rgba="0.80 0.15 0.15 1"/></material>
  <material name="tyre"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="plate"><color rgba="0.95 0.95 0.95 1"/></material>
  <material name="nose"><color rgba="0.95 0.55 0.10 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.065"/>
      <mass value="1.55"/>
      <inertia ixx="0.00482" iyy="0.01226" izz="0.01581" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.065"/>
      <geometry><box size="0.30 0.18 0.07"/></geometry>
      <material name="chassis"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.065"/>
      <geometry><box size="0.30 0.18 0.07"/></geometry>
    </collision>
  </link>

  <!-- Fiducial plate: the tracked rigid body. Its top surface is at z = 0.125 m. -->
  <link name="fiducial_plate">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000167" iyy="0.000167" izz="0.000333" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0"/>
      <geometry><box size="0.20 0.20 0.004"/></geometry>
      <material name="plate"/>
    </visual>
    <!-- Heading marker: shows the robot's +x on the plate. -->
    <visual>
      <origin xyz="0.07 0 0.003"/>
      <geometry><box size="0.05 0.03 0.002"/></geometry>
      <material name="nose"/>
    </visual>
  </link>
  <joint name="fiducial_joint" type="fixed">
    <parent link="base_link"/>
    <child link="fiducial_plate"/>
    <origin xyz="0 0 0.123"/>
  </joint>

  <link name="mast">
    <inertial><mass value="0.01"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.06"/><geometry><cylinder radius="0.015" length="0.12"/></geometry><material name="nose"/></visual>
  </link>
  <joint name="mast_joint" type="fixed">
    <parent link="base_link"/><child link="mast"/>
    <origin xyz="-0.05 0 0.125"/>
  </joint>

  <!-- Wheels: radius 0.05 m, wheelbase 0.18 m, geometric track 0.25 m. -->
  <link name="wheel_front_left">
    <inertial><mass value="0.1"/><inertia ixx="0.0000758" iyy="0.000125" izz="0.0000758" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.05" length="0.04"/></geometry><material name="tyre"/></visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="wheel_front_left_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_front_left"/>
    <origin xyz="0.09 0.125 0.05"/><axis xyz="0 1 0"/>
  </joint>

  <link name="wheel_rear_left">
    <inertial><mass value="0.1"/><inertia ixx="0.0000758" iyy="0.000125" izz="0.0000758" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.05" length="0.04"/></geometry><material name="tyre"/></visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="wheel_rear_left_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_rear_left"/>
    <origin xyz="-0.09 0.125 0.05"/><axis xyz="0 1 0"/>
  </joint>

  <link name="wheel_front_right">
    <inertial><mass value="0.1"/><inertia ixx="0.0000758" iyy="0.000125" izz="0.0000758" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.05" length="0.04"/></geometry><material name="tyre"/></visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="wheel_front_right_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_front_right"/>
    <origin xyz="0.09 -0.125 0.05"/><axis xyz="0 1 0"/>
  </joint>

  <link name="wheel_rear_right">
    <inertial><mass value="0.1"/><inertia ixx="0.0000758" iyy="0.000125" izz="0.0000758" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.05" length="0.04"/></geometry><material name="tyre"/></visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="wheel_rear_right_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_rear_right"/>
    <origin xyz="-0.09 -0.125 0.05"/><axis xyz="0 1 0"/>
  </joint>
</robot>
