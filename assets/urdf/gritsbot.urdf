<?xml version="1.0"?>
<!--
  Robotarium-class (GRITSbot / GTernal) two-wheel differential-drive robot, sized by the
  constants of the Robotarium's Python simulator (rps.robotarium_abc.ARobotarium, 2.x):
  ROBOT_DIAMETER 0.11 m, WHEEL_RADIUS 0.016 m, BASE_LENGTH (wheel separation) 0.11 m.

  Mass: 0.30 kg in all. The Robotarium publishes no mass; 0.3 kg is an estimate for a robot of
  this size with its battery, board and two micro gear motors: chassis 0.22 kg, battery
  0.04 kg, wheels 0.01 kg each, caster balls 0.005 kg each, fiducial plate 0.01 kg. Every
  inertia is the solid body's of its shape and mass (cylinder, box, disc, sphere, thin plate).

  Drive train: one motor per wheel, no chain. The simulator applies each motor's whole torque to
  its wheel and reads the wheel's own angle and speed as the encoder's.

  Wheels: sphere collision shapes, as robot.urdf's (a cylinder's edge contact makes the robot hop
  in Bullet); the visual is a 12.8 mm wide tyre (0.8 of the radius, the width rule footprint
  and read_geometry apply to every robot). The spheres reach 16 mm beyond the chassis sideways,
  as robot.urdf's reach beyond its stated width: the footprint is the tyres' extent.

  Casters: two balls, front and rear on the centre line, fixed to the chassis. The battery
  sits behind the axle, which puts the centre of mass 4 mm behind it, and only the rear ball
  touches the ground at rest, so the robot stands on three points and the wheels carry a known
  90 % of its weight (four rigid contacts on a plane leave the split to the solver: it gave the
  balls half). The front ball is 1 mm clear of the ground: the robot rocks onto it when it
  brakes hard. The simulator gives the balls no friction: a ball caster rolls freely in any
  direction, so it carries load without steering or braking the robot.

  The fiducial plate on top is what the overhead camera tracks: a 0.08 m square whose top is at
  z = 0.060 m above the ground in the base frame.
-->
<robot name="gritsbot">
  <material name="chassis"><color rgba="0.15 0.15 0.18 1"/></material>
  <material name="tyre"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="caster"><color rgba="0.7 0.7 0.7 1"/></material>
  <material name="plate"><color rgba="0.95 0.95 0.95 1"/></material>
  <material name="nose"><color rgba="0.95 0.55 0.10 1"/></material>

  <!-- Chassis: a cylinder of 0.11 m diameter from z = 0.008 to 0.058 m. -->
  <link name="base_link">
    <!-- The chassis's centre of mass is its centre, on the axle: the simulator reports the
         base's inertial frame as the robot's pose, and a robot turning in place turns about
         its axle. -->
    <inertial>
      <origin xyz="0 0 0.033"/>
      <mass value="0.22"/>
      <!-- m (3 r^2 + h^2) / 12 about x and y, m r^2 / 2 about z; r = 0.055, h = 0.05 -->
      <inertia ixx="0.000212208" iyy="0.000212208" izz="0.000332750" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.033"/>
      <geometry><cylinder radius="0.055" length="0.05"/></geometry>
      <material name="chassis"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.033"/>
      <geometry><cylinder radius="0.055" length="0.05"/></geometry>
    </collision>
  </link>

  <!-- Battery: a 0.03 x 0.05 x 0.01 m pack inside the chassis, 0.03 m behind the axle. -->
  <link name="battery">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="0.00000867" iyy="0.00000333" izz="0.00001133" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="battery_joint" type="fixed">
    <parent link="base_link"/>
    <child link="battery"/>
    <origin xyz="-0.03 0 0.016"/>
  </joint>

  <!-- Fiducial plate: the tracked rigid body. Its top surface is at z = 0.060 m. -->
  <link name="fiducial_plate">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.00000534" iyy="0.00000534" izz="0.00001067" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0"/>
      <geometry><box size="0.08 0.08 0.002"/></geometry>
      <material name="plate"/>
    </visual>
    <!-- Heading marker: shows the robot's +x on the plate. -->
    <visual>
      <origin xyz="0.028 0 0.0015"/>
      <geometry><box size="0.02 0.012 0.001"/></geometry>
      <material name="nose"/>
    </visual>
  </link>
  <joint name="fiducial_joint" type="fixed">
    <parent link="base_link"/>
    <child link="fiducial_plate"/>
    <origin xyz="0 0 0.059"/>
  </joint>

  <!-- Wheels: radius 0.016 m, centres 0.11 m apart on the y axis; the axle passes under the
       chassis centre, so the robot turns in place about its own centre. -->
  <link name="wheel_left">
    <!-- a 0.01 kg disc: m r^2 / 2 about the axle (y), m (3 r^2 + w^2) / 12 about x and z -->
    <inertial><mass value="0.01"/><inertia ixx="0.000000776" iyy="0.00000128" izz="0.000000776" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.016" length="0.0128"/></geometry><material name="tyre"/></visual>
    <collision><geometry><sphere radius="0.016"/></geometry></collision>
  </link>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_left"/>
    <origin xyz="0 0.055 0.016"/><axis xyz="0 1 0"/>
  </joint>

  <link name="wheel_right">
    <inertial><mass value="0.01"/><inertia ixx="0.000000776" iyy="0.00000128" izz="0.000000776" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="0.016" length="0.0128"/></geometry><material name="tyre"/></visual>
    <collision><geometry><sphere radius="0.016"/></geometry></collision>
  </link>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_right"/>
    <origin xyz="0 -0.055 0.016"/><axis xyz="0 1 0"/>
  </joint>

  <!-- Caster balls: radius 0.006 m, 0.04 m ahead of and behind the axle (the front one 1 mm
       clear of the ground); 2/5 m r^2. -->
  <link name="caster_front">
    <inertial><mass value="0.005"/><inertia ixx="0.000000072" iyy="0.000000072" izz="0.000000072" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><sphere radius="0.006"/></geometry><material name="caster"/></visual>
    <collision><geometry><sphere radius="0.006"/></geometry></collision>
  </link>
  <joint name="caster_front_joint" type="fixed">
    <parent link="base_link"/><child link="caster_front"/>
    <origin xyz="0.04 0 0.007"/>
  </joint>

  <link name="caster_rear">
    <inertial><mass value="0.005"/><inertia ixx="0.000000072" iyy="0.000000072" izz="0.000000072" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><sphere radius="0.006"/></geometry><material name="caster"/></visual>
    <collision><geometry><sphere radius="0.006"/></geometry></collision>
  </link>
  <joint name="caster_rear_joint" type="fixed">
    <parent link="base_link"/><child link="caster_rear"/>
    <origin xyz="-0.04 0 0.006"/>
  </joint>
</robot>
