<?xml version="1.0"?>
<!-- Test fixture: a prismatic slide, a continuous joint, a fixed joint, a side
     branch (camera_mount, shorter) and a mesh collision. Longest chain:
     world -> carriage -> turret -> arm -> tip. -->
<robot name="slider_tree">
  <link name="world"/>
  <joint name="slide" type="prismatic">
    <parent link="world"/>
    <child link="carriage"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4" upper="0.6" effort="1" velocity="1"/>
  </joint>
  <link name="carriage">
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><mesh filename="block.stl" scale="2 1 1"/></geometry>
    </collision>
  </link>
  <joint name="mount" type="fixed">
    <parent link="carriage"/>
    <child link="camera_mount"/>
    <origin xyz="0 0.3 0" rpy="0 0 0"/>
  </joint>
  <link name="camera_mount"/>
  <joint name="spin" type="continuous">
    <parent link="carriage"/>
    <child link="turret"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="turret"/>
  <joint name="boom" type="fixed">
    <parent link="turret"/>
    <child link="arm"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
  <link name="arm">
    <collision>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <joint name="tilt" type="revolute">
    <parent link="arm"/>
    <child link="tip"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" effort="1" velocity="1"/>
  </joint>
  <link name="tip"/>
</robot>
