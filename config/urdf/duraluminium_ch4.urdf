<?xml version="1.0"?>
<!-- generated: flexarm urdf --platform duraluminium_ch4 -->
<robot name="flexarm_duraluminium_ch4">
  <link name="flexarm_base"/>
  <link name="hub">
    <visual><geometry><cylinder radius="0.03" length="0.04"/></geometry></visual>
  </link>
  <joint name="motor" type="continuous"><parent link="flexarm_base"/><child link="hub"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="beam_link_1">
    <visual><origin xyz="0.0435 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.087"/></geometry></visual>
  </link>
  <joint name="beam_1" type="revolute"><parent link="hub"/><child link="beam_link_1"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" velocity="100"/></joint>
  <link name="beam_link_2">
    <visual><origin xyz="0.0435 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.087"/></geometry></visual>
  </link>
  <joint name="beam_2" type="revolute"><parent link="beam_link_1"/><child link="beam_link_2"/><origin xyz="0.087 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" velocity="100"/></joint>
  <link name="beam_link_3">
    <visual><origin xyz="0.0435 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.087"/></geometry></visual>
  </link>
  <joint name="beam_3" type="revolute"><parent link="beam_link_2"/><child link="beam_link_3"/><origin xyz="0.087 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" velocity="100"/></joint>
  <link name="beam_link_4">
    <visual><origin xyz="0.0435 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.087"/></geometry></visual>
  </link>
  <joint name="beam_4" type="revolute"><parent link="beam_link_3"/><child link="beam_link_4"/><origin xyz="0.087 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" velocity="100"/></joint>
  <link name="beam_link_5">
    <visual><origin xyz="0.0435 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.087"/></geometry></visual>
  </link>
  <joint name="beam_5" type="revolute"><parent link="beam_link_4"/><child link="beam_link_5"/><origin xyz="0.087 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" velocity="100"/></joint>
  <link name="beam_link_6">
    <visual><origin xyz="0.0435 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.087"/></geometry></visual>
  </link>
  <joint name="beam_6" type="revolute"><parent link="beam_link_5"/><child link="beam_link_6"/><origin xyz="0.087 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" velocity="100"/></joint>
  <link name="beam_link_7">
    <visual><origin xyz="0.0435 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.087"/></geometry></visual>
  </link>
  <joint name="beam_7" type="revolute"><parent link="beam_link_6"/><child link="beam_link_7"/><origin xyz="0.087 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" velocity="100"/></joint>
  <link name="beam_link_8">
    <visual><origin xyz="0.0435 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.087"/></geometry></visual>
  </link>
  <joint name="beam_8" type="revolute"><parent link="beam_link_7"/><child link="beam_link_8"/><origin xyz="0.087 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" velocity="100"/></joint>
  <link name="beam_link_9">
    <visual><origin xyz="0.0435 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.087"/></geometry></visual>
  </link>
  <joint name="beam_9" type="revolute"><parent link="beam_link_8"/><child link="beam_link_9"/><origin xyz="0.087 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" velocity="100"/></joint>
  <link name="beam_link_10">
    <visual><origin xyz="0.0435 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.087"/></geometry></visual>
  </link>
  <joint name="beam_10" type="revolute"><parent link="beam_link_9"/><child link="beam_link_10"/><origin xyz="0.087 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" velocity="100"/></joint>
  <link name="tip">
    <visual><geometry><sphere radius="0.02"/></geometry></visual>
  </link>
  <joint name="tip_fixed" type="fixed"><parent link="beam_link_10"/><child link="tip"/><origin xyz="0.087 0 0" rpy="0 0 0"/></joint>
</robot>
