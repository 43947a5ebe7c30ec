<?xml version="1.0"?>
<!-- Double turret after thesis §2.2/§3.2 as a URDF; written by examples/gen_meshes.rs, edit that file. -->
<robot name="double_turret">
  <link name="ground"/>
  <link name="H1">
    <collision><geometry><mesh filename="package://confmap_parts/hull.stl" scale="0.001 0.001 0.001"/></geometry></collision>
  </link>
  <link name="G1">
    <collision><origin xyz="0 -0.27 0"/><geometry><mesh filename="package://confmap_parts/gun.stl" scale="0.001 0.001 0.001"/></geometry></collision>
  </link>
  <link name="H2">
    <collision><geometry><mesh filename="package://confmap_parts/hull.stl" scale="0.001 0.001 0.001"/></geometry></collision>
  </link>
  <link name="G2">
    <collision><origin xyz="0 -0.27 0"/><geometry><mesh filename="package://confmap_parts/gun.stl" scale="0.001 0.001 0.001"/></geometry></collision>
  </link>
  <link name="O1">
    <collision><geometry><mesh filename="package://confmap_parts/pole350.obj" scale="0.001 0.001 0.001"/></geometry></collision>
  </link>
  <link name="O2">
    <collision><geometry><mesh filename="package://confmap_parts/pole350.obj" scale="0.001 0.001 0.001"/></geometry></collision>
  </link>
  <link name="O3">
    <collision><geometry><mesh filename="package://confmap_parts/pole350.obj" scale="0.001 0.001 0.001"/></geometry></collision>
  </link>
  <link name="O4">
    <collision><geometry><mesh filename="../../parts/wall485.ply" scale="0.001 0.001 0.001"/></geometry></collision>
  </link>
  <link name="O5">
    <collision><geometry><mesh filename="package://confmap_parts/pole350.obj" scale="0.001 0.001 0.001"/></geometry></collision>
  </link>
  <joint name="t1" type="continuous">
    <parent link="ground"/><child link="H1"/>
    <origin xyz="-0.3 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="e1" type="revolute">
    <parent link="H1"/><child link="G1"/>
    <origin xyz="0 0.27 0"/><axis xyz="-1 0 0"/>
    <limit lower="-0.2" upper="1.1" effort="0" velocity="1"/>
  </joint>
  <joint name="t2" type="continuous">
    <parent link="ground"/><child link="H2"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="e2" type="revolute">
    <parent link="H2"/><child link="G2"/>
    <origin xyz="0 0.27 0"/><axis xyz="-1 0 0"/>
    <limit lower="-0.2" upper="1.1" effort="0" velocity="1"/>
  </joint>
  <joint name="fix_O1" type="fixed">
    <parent link="ground"/><child link="O1"/><origin xyz="-0.3 0 0.3"/>
  </joint>
  <joint name="fix_O2" type="fixed">
    <parent link="ground"/><child link="O2"/><origin xyz="0.3 0 0.3"/>
  </joint>
  <joint name="fix_O3" type="fixed">
    <parent link="ground"/><child link="O3"/><origin xyz="-0.3 0 -0.3"/>
  </joint>
  <joint name="fix_O4" type="fixed">
    <parent link="ground"/><child link="O4"/><origin xyz="0 0 -0.36"/>
  </joint>
  <joint name="fix_O5" type="fixed">
    <parent link="ground"/><child link="O5"/><origin xyz="0.3 0 -0.3"/>
  </joint>
</robot>
