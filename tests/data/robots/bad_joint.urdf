<?xml version="1.0"?>
<robot name="bad_joint">
  <link name="a"/>
  <joint name="float" type="floating">
    <parent link="a"/>
    <child link="b"/>
  </joint>
  <link name="b"/>
</robot>
