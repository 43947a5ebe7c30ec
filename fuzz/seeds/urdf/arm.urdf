<?xml version="1.0"?>
<!-- A 6-axis arm for the dual-arm cell; written by examples/gen_meshes.rs, edit that file. -->
<robot name="cell_arm">
  <link name="base_link">
    <collision><origin xyz="0 0 0.06"/><geometry><cylinder radius="0.09" length="0.12"/></geometry></collision>
  </link>
  <link name="link_1">
    <collision><origin xyz="0 0 0"/><geometry><mesh filename="package://cell_arm/meshes/shoulder.stl"/></geometry></collision>
  </link>
  <link name="link_2">
    <collision><origin xyz="0 0 0"/><geometry><mesh filename="package://cell_arm/meshes/upper_arm.stl"/></geometry></collision>
  </link>
  <link name="link_3">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.035" length="0.32"/></geometry></collision>
  </link>
  <link name="link_4">
    <collision><origin xyz="0.05 0 0"/><geometry><box size="0.1 0.07 0.07"/></geometry></collision>
  </link>
  <link name="link_5">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <link name="link_6">
    <collision><origin xyz="0 0 0"/><geometry><mesh filename="meshes/tool.stl"/></geometry></collision>
  </link>
  <link name="tool0"/>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/><child link="link_1"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/><child link="link_2"/>
    <origin xyz="0 0 0.18" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="100" velocity="2"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/><child link="link_3"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="2"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/><child link="link_4"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/><child link="link_5"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="100" velocity="2"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/><child link="link_6"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="link_6"/><child link="tool0"/><origin xyz="0.12 0 0"/>
  </joint>
</robot>
