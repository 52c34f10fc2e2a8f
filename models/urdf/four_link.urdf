<?xml version="1.0"?>
<!-- kcsusp four_link model 'four_link_example' (left), generated from four_link.toml; SI units -->
<robot name="four_link_example" xmlns:kcsusp="urn:kcsusp:urdf:1">
  <link name="chassis"/>
  <link name="knuckle"/>
  <link name="wheel_centre"/>
  <link name="rack"/>
  <link name="upper_arm"/>
  <link name="upper_arm_front@chassis"/>
  <link name="upper_arm_front"/>
  <link name="upper_arm_rear@chassis"/>
  <link name="upper_arm_rear"/>
  <link name="upper_arm_outer@upper_arm"/>
  <link name="upper_arm_outer"/>
  <link name="lower_front"/>
  <link name="lower_front_inner@chassis"/>
  <link name="lower_front_inner"/>
  <link name="lower_front_outer@lower_front"/>
  <link name="lower_front_outer"/>
  <link name="lower_rear"/>
  <link name="lower_rear_inner@chassis"/>
  <link name="lower_rear_inner"/>
  <link name="lower_rear_outer@lower_rear"/>
  <link name="lower_rear_outer"/>
  <link name="tierod_cross"/>
  <link name="tierod"/>
  <link name="tierod_inner@rack"/>
  <link name="tierod_inner"/>
  <link name="tierod_outer@tierod"/>
  <link name="tierod_outer"/>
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
    <origin xyz="-0.275 0.34 0.032" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.06" upper="0.06" effort="0" velocity="0"/>
  </joint>
  <joint name="upper_arm_front_bushing" type="floating">
    <parent link="chassis"/>
    <child link="upper_arm"/>
    <origin xyz="0.12 0.45 0.212" rpy="0 0 0"/>
  </joint>
  <joint name="upper_arm_front@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="upper_arm_front@chassis"/>
    <origin xyz="0.12 0.45 0.212" rpy="0 0 0"/>
  </joint>
  <joint name="upper_arm_front_fixed" type="fixed">
    <parent link="upper_arm"/>
    <child link="upper_arm_front"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="upper_arm_rear@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="upper_arm_rear@chassis"/>
    <origin xyz="-0.16 0.46 0.202" rpy="0 0 0"/>
  </joint>
  <joint name="upper_arm_rear_fixed" type="fixed">
    <parent link="upper_arm"/>
    <child link="upper_arm_rear"/>
    <origin xyz="-0.28 0.010000000000000009 -0.009999999999999981" rpy="0 0 0"/>
  </joint>
  <joint name="upper_arm_outer@upper_arm_fixed" type="fixed">
    <parent link="upper_arm"/>
    <child link="upper_arm_outer@upper_arm"/>
    <origin xyz="-0.13999999999999999 0.23000000000000004 -0.0020000000000000018" rpy="0 0 0"/>
  </joint>
  <joint name="upper_arm_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="upper_arm_outer"/>
    <origin xyz="-0.02 -0.07999999999999996 0.21" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_inner_bushing" type="floating">
    <parent link="chassis"/>
    <child link="lower_front"/>
    <origin xyz="0.15 0.35000000000000003 -0.09" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_inner@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lower_front_inner@chassis"/>
    <origin xyz="0.15 0.35000000000000003 -0.09" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_inner_fixed" type="fixed">
    <parent link="lower_front"/>
    <child link="lower_front_inner"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_outer@lower_front_fixed" type="fixed">
    <parent link="lower_front"/>
    <child link="lower_front_outer@lower_front"/>
    <origin xyz="-0.12 0.36999999999999994 -0.03" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="lower_front_outer"/>
    <origin xyz="0.03 -0.040000000000000036 -0.12" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_inner_bushing" type="floating">
    <parent link="chassis"/>
    <child link="lower_rear"/>
    <origin xyz="-0.25 0.36 -0.08" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_inner@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lower_rear_inner@chassis"/>
    <origin xyz="-0.25 0.36 -0.08" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_inner_fixed" type="fixed">
    <parent link="lower_rear"/>
    <child link="lower_rear_inner"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_outer@lower_rear_fixed" type="fixed">
    <parent link="lower_rear"/>
    <child link="lower_rear_outer@lower_rear"/>
    <origin xyz="0.21 0.37 -0.05" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="lower_rear_outer"/>
    <origin xyz="-0.04 -0.030000000000000027 -0.13" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_inner_universal" type="revolute">
    <parent link="rack"/>
    <child link="tierod_cross"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0.9985021523140876 -0.054712446702141836 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="tierod_inner_universal_2" type="revolute">
    <parent link="tierod_cross"/>
    <child link="tierod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-0.0047712761003340385 -0.08707578883109612 -0.9961902639173988"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="tierod_inner@rack_fixed" type="fixed">
    <parent link="rack"/>
    <child link="tierod_inner@rack"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_inner_fixed" type="fixed">
    <parent link="tierod"/>
    <child link="tierod_inner"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_outer@tierod_fixed" type="fixed">
    <parent link="tierod"/>
    <child link="tierod_outer@tierod"/>
    <origin xyz="0.020000000000000018 0.36499999999999994 -0.032" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="tierod_outer"/>
    <origin xyz="-0.255 -0.05500000000000005 0" rpy="0 0 0"/>
  </joint>
  <joint name="spring_upper_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="spring_upper"/>
    <origin xyz="-0.145 0.53 0.115" rpy="0 0 0"/>
  </joint>
  <joint name="spring_lower_fixed" type="fixed">
    <parent link="lower_rear"/>
    <child link="spring_lower"/>
    <origin xyz="0.10500000000000001 0.18500000000000005 -0.039999999999999994" rpy="0 0 0"/>
  </joint>
  <kcsusp:model name="four_link_example" template="four_link" side="left"/>
  <kcsusp:hardpoint name="wheel_centre" frame="wheel_centre"/>
  <kcsusp:wheel name="wheel" body="knuckle" centre_frame="wheel_centre" radius="0.33" spin_axis="0 1.0 0" tyre_rate="250000.0"/>
  <kcsusp:rack name="rack" joint="rack_travel" body="rack" travel_limit="0.06"/>
  <kcsusp:mount name="rack" body="rack" point="-0.275 0.34 0.032"/>
  <kcsusp:bushing name="upper_arm_front" frame_i="upper_arm_front@chassis" frame_j="upper_arm_front" tree_joint="upper_arm_front_bushing" kinematic="revolute" axis1="-0.9987269250089903 0.03566881875032111 -0.03566881875032101" k_trans="2200000.0 2200000.0 250000.0" k_rot="57.300000000000004 500.0 500.0"/>
  <kcsusp:bushing name="upper_arm_rear" frame_i="upper_arm_rear@chassis" frame_j="upper_arm_rear" kinematic="none" k_trans="2200000.0 2200000.0 250000.0" k_rot="57.300000000000004 500.0 500.0"/>
  <kcsusp:mount name="upper_arm_front" body="upper_arm" point="0.12 0.45 0.212"/>
  <kcsusp:hardpoint name="upper_arm_front" frame="upper_arm_front"/>
  <kcsusp:hardpoint name="upper_arm_rear" frame="upper_arm_rear"/>
  <kcsusp:ball name="upper_arm_outer" frame1="upper_arm_outer@upper_arm" frame2="upper_arm_outer"/>
  <kcsusp:hardpoint name="upper_arm_outer" frame="upper_arm_outer"/>
  <kcsusp:bushing name="lower_front_inner" frame_i="lower_front_inner@chassis" frame_j="lower_front_inner" tree_joint="lower_front_inner_bushing" kinematic="universal" axis1="0.9512228189487625 0.3085046980374365 0" axis2="0.02372333330226013 -0.07314694434863539 -0.9970389801755434" k_trans="30000000.0 35000000.0 2500000.0" k_rot="16.0 3.0 3.0"/>
  <kcsusp:mount name="lower_front_inner" body="lower_front" point="0.15 0.35000000000000003 -0.09"/>
  <kcsusp:hardpoint name="lower_front_inner" frame="lower_front_inner"/>
  <kcsusp:ball name="lower_front_outer" frame1="lower_front_outer@lower_front" frame2="lower_front_outer"/>
  <kcsusp:hardpoint name="lower_front_outer" frame="lower_front_outer"/>
  <kcsusp:bushing name="lower_rear_inner" frame_i="lower_rear_inner@chassis" frame_j="lower_rear_inner" tree_joint="lower_rear_inner_bushing" kinematic="universal" axis1="0.8696859152361966 -0.4936055194583818 0" axis2="-0.05761452388885782 -0.10151130399465427 -0.9931646498936444" k_trans="3200000.0 420000.0 250000.0" k_rot="16.0 3.0 3.0"/>
  <kcsusp:mount name="lower_rear_inner" body="lower_rear" point="-0.25 0.36 -0.08"/>
  <kcsusp:hardpoint name="lower_rear_inner" frame="lower_rear_inner"/>
  <kcsusp:ball name="lower_rear_outer" frame1="lower_rear_outer@lower_rear" frame2="lower_rear_outer"/>
  <kcsusp:hardpoint name="lower_rear_outer" frame="lower_rear_outer"/>
  <kcsusp:hardpoint name="tierod_inner" frame="tierod_inner"/>
  <kcsusp:ball name="tierod_outer" frame1="tierod_outer@tierod" frame2="tierod_outer"/>
  <kcsusp:hardpoint name="tierod_outer" frame="tierod_outer"/>
  <kcsusp:spring name="spring" frame1="spring_upper" frame2="spring_lower" rate="90000.0" design_load="4000.0" seat_offset="0.015" mount="spring_upper"/>
  <kcsusp:hardpoint name="spring_upper" frame="spring_upper"/>
  <kcsusp:hardpoint name="spring_lower" frame="spring_lower"/>
</robot>
