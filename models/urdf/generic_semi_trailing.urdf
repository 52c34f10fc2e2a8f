<?xml version="1.0"?>
<!-- kcsusp generic model 'semi_trailing_example' (left), generated from generic_semi_trailing.toml; SI units -->
<robot name="semi_trailing_example" xmlns:kcsusp="urn:kcsusp:urdf:1">
  <link name="chassis"/>
  <link name="knuckle"/>
  <link name="arm_inner@chassis"/>
  <link name="arm_inner"/>
  <link name="arm_outer@chassis"/>
  <link name="arm_outer"/>
  <link name="wheel_centre"/>
  <link name="spring_upper"/>
  <link name="spring_lower"/>
  <joint name="arm_inner_bushing" type="floating">
    <parent link="chassis"/>
    <child link="knuckle"/>
    <origin xyz="0.35000000000000003 0.18 0.04" rpy="0 0 -0.3490658503988659"/>
  </joint>
  <joint name="arm_inner@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="arm_inner@chassis"/>
    <origin xyz="0.35000000000000003 0.18 0.04" rpy="0 0 -0.3490658503988659"/>
  </joint>
  <joint name="arm_inner_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="arm_inner"/>
    <origin xyz="0 0 0" rpy="0 0 2.2221803318675302e-17"/>
  </joint>
  <joint name="arm_outer@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="arm_outer@chassis"/>
    <origin xyz="0.49560000000000004 0.58 0.03" rpy="0 0 -0.3490658503988659"/>
  </joint>
  <joint name="arm_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="arm_outer"/>
    <origin xyz="1.1188256160799282e-05 0.4256751811825807 -0.010000000000000002" rpy="0 0 2.2221803318675302e-17"/>
  </joint>
  <joint name="wheel_centre_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="wheel_centre"/>
    <origin xyz="-0.5204236975374424 0.40652081747612473 -0.04" rpy="0 0 0.3490658503988659"/>
  </joint>
  <joint name="spring_upper_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="spring_upper"/>
    <origin xyz="0.08 0.545 0.38" rpy="0 0 0"/>
  </joint>
  <joint name="spring_lower_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="spring_lower"/>
    <origin xyz="-0.3785543599260644 0.2506423678889261 -0.1" rpy="0 0 0.3490658503988659"/>
  </joint>
  <kcsusp:model name="semi_trailing_example" template="generic" side="left"/>
  <kcsusp:bushing name="arm_inner" frame_i="arm_inner@chassis" frame_j="arm_inner" tree_joint="arm_inner_bushing" kinematic="revolute" axis1="2.6276303272077783e-05 0.9997241746513501 -0.023485611067903638" k_trans="6000000.0 3000000.0 6000000.0" k_rot="2000.0 300.0 2000.0"/>
  <kcsusp:bushing name="arm_outer" frame_i="arm_outer@chassis" frame_j="arm_outer" kinematic="none" k_trans="6000000.0 3000000.0 6000000.0" k_rot="2000.0 300.0 2000.0"/>
  <kcsusp:mount name="arm_inner" body="knuckle" point="0.35000000000000003 0.18 0.04"/>
  <kcsusp:hardpoint name="arm_inner" frame="arm_inner"/>
  <kcsusp:hardpoint name="arm_outer" frame="arm_outer"/>
  <kcsusp:hardpoint name="wheel_centre" frame="wheel_centre"/>
  <kcsusp:wheel name="wheel" body="knuckle" centre_frame="wheel_centre" radius="0.32" spin_axis="-0.3420201433256687 0.9396926207859084 0" tyre_rate="250000.0"/>
  <kcsusp:spring name="spring" frame1="spring_upper" frame2="spring_lower" rate="45000.0" design_load="3800.0" seat_offset="0.081" mount="spring_upper"/>
  <kcsusp:hardpoint name="spring_upper" frame="spring_upper"/>
  <kcsusp:hardpoint name="spring_lower" frame="spring_lower"/>
</robot>
