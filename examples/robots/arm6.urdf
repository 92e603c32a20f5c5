<?xml version="1.0"?>
<!--
  arm6: a generic 6-revolute-joint industrial arm with an offset (non-spherical)
  wrist, laid out like a UR-style cobot but with its own dimensions (metres).
  Collision geometry is primitives only (cylinders, boxes, a sphere), centred on
  each <origin>; cylinders lie along their local z axis. tool0 is the flange: its
  z axis points out of the last wrist, where a camera is bolted on.
  Zero configuration: upper arm and forearm straight up, tool0 at (0, 0.20, 1.10)
  in base_link with its z axis along base_link +y.
-->
<robot name="arm6">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.24 0.24 0.04"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.10"/></geometry>
    </collision>
  </link>

  <joint name="shoulder_pan" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.16" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.15"/>
  </joint>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0 0.06 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.07" length="0.18"/></geometry>
    </collision>
  </link>

  <joint name="shoulder_lift" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.14 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.15"/>
  </joint>
  <link name="upper_arm_link">
    <collision>
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.45"/></geometry>
    </collision>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.12 0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9671" upper="2.9671" effort="150" velocity="3.15"/>
  </joint>
  <link name="forearm_link">
    <collision>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.40"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>

  <joint name="wrist_1" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.40" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="0 0.05 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.11"/></geometry>
    </collision>
  </link>

  <joint name="wrist_2" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.10 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.10"/></geometry>
    </collision>
  </link>

  <joint name="wrist_3" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0 0.04 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.06"/></geometry>
    </collision>
  </link>

  <joint name="flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0.08 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
