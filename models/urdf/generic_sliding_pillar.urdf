<?xml version="1.0"?>
<!-- kcsusp generic model 'sliding_pillar_example' (left), generated from generic_sliding_pillar.toml; SI units -->
<robot name="sliding_pillar_example" xmlns:kcsusp="urn:kcsusp:urdf:1">
  <link name="chassis"/>
  <link name="knuckle"/>
  <link name="wheel_centre"/>
  <link name="rack"/>
  <link name="pillar@chassis"/>
  <link name="pillar@knuckle"/>
  <link name="tierod@rack"/>
  <link name="tierod@knuckle"/>
  <link name="spring_upper"/>
  <link name="spring_lower"/>
  <joint name="knuckle_free" type="floating">
    <parent link="chassis"/>
    <child link="knuckle"/>
    <origin xyz="0 0.76 0" rpy="0 0 0"/>
  </joint>
  <joint name="wheel_centre_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="wheel_centre"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="rack_travel" type="prismatic">
    <parent link="chassis"/>
    <child link="rack"/>
    <origin xyz="-0.14 0.38 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.06" upper="0.06" effort="0" velocity="0"/>
  </joint>
  <joint name="pillar@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="pillar@chassis"/>
    <origin xyz="0 0.58 -0.12" rpy="0 0 0"/>
  </joint>
  <joint name="pillar@knuckle_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="pillar@knuckle"/>
    <origin xyz="0 -0.18000000000000005 -0.12" rpy="0 0 0"/>
  </joint>
  <joint name="tierod@rack_fixed" type="fixed">
    <parent link="rack"/>
    <child link="tierod@rack"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="tierod@knuckle_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="tierod@knuckle"/>
    <origin xyz="-0.13 -0.17000000000000004 -0.05" rpy="0 0 0"/>
  </joint>
  <joint name="spring_upper_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="spring_upper"/>
    <origin xyz="0 0.58 0.3" rpy="0 0 0"/>
  </joint>
  <joint name="spring_lower_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="spring_lower"/>
    <origin xyz="0 -0.18000000000000005 0.06" rpy="0 0 0"/>
  </joint>
  <kcsusp:model name="sliding_pillar_example" template="generic" side="left"/>
  <kcsusp:hardpoint name="wheel_centre" frame="wheel_centre"/>
  <kcsusp:wheel name="wheel" body="knuckle" centre_frame="wheel_centre" radius="0.3" spin_axis="0 1.0 0" tyre_rate="200000.0"/>
  <kcsusp:rack name="rack" joint="rack_travel" body="rack" travel_limit="0.06"/>
  <kcsusp:mount name="rack" body="rack" point="-0.14 0.38 -0.05"/>
  <kcsusp:point_on_line name="pillar" point_frame="pillar@knuckle" line_frame="pillar@chassis"/>
  <kcsusp:axis_alignment name="pillar.axis" frame1="pillar@chassis" frame2="pillar@knuckle"/>
  <kcsusp:hardpoint name="pillar_lower" frame="pillar@knuckle"/>
  <kcsusp:distance name="tierod" frame1="tierod@rack" frame2="tierod@knuckle" length="0.21023796041628634"/>
  <kcsusp:hardpoint name="tierod_outer" frame="tierod@knuckle"/>
  <kcsusp:spring name="spring" frame1="spring_upper" frame2="spring_lower" rate="22000.0" design_load="3000.0" mount="spring_upper"/>
  <kcsusp:hardpoint name="spring_upper" frame="spring_upper"/>
  <kcsusp:hardpoint name="spring_lower" frame="spring_lower"/>
</robot>
