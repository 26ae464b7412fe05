<?xml version="1.0"?>
<!--
  ARA hybrid robot, worm (arm) chain. Kinematics from the lab's worm_robot_detail.xacro
  (aralab-unr/HybridRobot): joint names, origins (including the fixed pitch offsets in rpy),
  axes, limits and velocities are the lab's. Collision geometry is ours: the lab's model has
  visuals only. Every link gets shapes at least as large as the real envelope: the servo
  bodies as boxes (0.1175-0.1375 m wide, from the xacro), the links as cylinders ("tubes") of
  radius 0.025-0.03 m between the joints, the feet as boxes 0.19 x 0.21 x 0.112 m.
  Frames: base_link is the standing foot's sole (z up into the robot); end_effector is the
  moving foot's sole (z out of the sole), so a foot lying flat on the floor has
  orientation (x, y, z, w) = (0, 1, 0, 0) or, equivalently for the symmetric footprint, (1, 0, 0, 0).
-->
<robot name="ara">
  <link name="base_link">
    <visual><origin xyz="0 0 0.056" rpy="0 0 0"/><geometry><box size="0.19 0.21 0.112"/></geometry></visual>
    <collision><origin xyz="0 0 0.056" rpy="0 0 0"/><geometry><box size="0.19 0.21 0.112"/></geometry></collision>
  </link>

  <joint name="base_link__link_01" type="revolute">
    <parent link="base_link"/><child link="link_01"/>
    <origin xyz="0 0 0.163" rpy="0 0.4084 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.4584" upper="0.6416" velocity="0.5" effort="1000"/>
  </joint>
  <link name="link_01">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.054 0.1375 0.054"/></geometry></visual>
    <!-- servo body around the J1 axis -->
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.06 0.1375 0.06"/></geometry></collision>
    <!-- tube J1 -> J2 -->
    <collision><origin xyz="0 0 0.0445" rpy="0 0 0"/><geometry><cylinder radius="0.028" length="0.089"/></geometry></collision>
  </link>

  <joint name="link_01__link_02" type="revolute">
    <parent link="link_01"/><child link="link_02"/>
    <origin xyz="0 0 0.089" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" velocity="0.5" effort="1000"/>
  </joint>
  <link name="link_02">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.099"/></geometry></visual>
    <!-- rotating servo J2 (0.05 x 0.05 x 0.099) and the tube up to J3 -->
    <collision><origin xyz="0 0 0.0425" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.085"/></geometry></collision>
  </link>

  <joint name="link_02__link_03" type="revolute">
    <parent link="link_02"/><child link="link_03"/>
    <origin xyz="0 0 0.085" rpy="0 -0.314593 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.1858407346" upper="0.2641592654" velocity="0.5" effort="1000"/>
  </joint>
  <link name="link_03">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.1175 0.045"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.1175 0.05"/></geometry></collision>
    <!-- long tube J3 -> J4 -->
    <collision><origin xyz="0 0 0.07606" rpy="0 0 0"/><geometry><cylinder radius="0.025" length="0.15212"/></geometry></collision>
  </link>

  <joint name="link_03__link_04" type="revolute">
    <parent link="link_03"/><child link="link_04"/>
    <origin xyz="0 0 0.15212" rpy="0 -0.879646 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.620354" upper="0.849646" velocity="0.5" effort="1000"/>
  </joint>
  <link name="link_04">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.1175 0.045"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.1175 0.05"/></geometry></collision>
    <collision><origin xyz="0 0 0.0425" rpy="0 0 0"/><geometry><cylinder radius="0.025" length="0.085"/></geometry></collision>
  </link>

  <joint name="link_04__link_05" type="revolute">
    <parent link="link_04"/><child link="link_05"/>
    <origin xyz="0 0 0.085" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" velocity="0.5" effort="1000"/>
  </joint>
  <link name="link_05">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.099"/></geometry></visual>
    <collision><origin xyz="0 0 0.0445" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.089"/></geometry></collision>
  </link>

  <joint name="link_05__link_06" type="revolute">
    <parent link="link_05"/><child link="link_06"/>
    <origin xyz="0 0 0.089" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.05" upper="1.05" velocity="0.5" effort="1000"/>
  </joint>
  <link name="link_06">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.054 0.1375 0.054"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.06 0.1375 0.06"/></geometry></collision>
    <!-- tube J6 -> top of the moving foot (0.163 - 0.112 m) -->
    <collision><origin xyz="0 0 0.0255" rpy="0 0 0"/><geometry><cylinder radius="0.028" length="0.051"/></geometry></collision>
  </link>

  <joint name="link_06__end_effector" type="fixed">
    <parent link="link_06"/><child link="end_effector"/>
    <origin xyz="0 0 0.163" rpy="0 0 0"/>
  </joint>
  <link name="end_effector">
    <visual><origin xyz="0 0 -0.056" rpy="0 0 0"/><geometry><box size="0.19 0.21 0.112"/></geometry></visual>
    <collision><origin xyz="0 0 -0.056" rpy="0 0 0"/><geometry><box size="0.19 0.21 0.112"/></geometry></collision>
  </link>
</robot>
