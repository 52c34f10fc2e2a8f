<?xml version="1.0"?>
<!-- kcsusp integral_link model 'integral_link_example' (left), generated from integral_link.toml; SI units -->
<robot name="integral_link_example" xmlns:kcsusp="urn:kcsusp:urdf:1">
  <link name="chassis"/>
  <link name="knuckle"/>
  <link name="wheel_centre"/>
  <link name="rack"/>
  <link name="lower_arm"/>
  <link name="lower_arm_front@chassis"/>
  <link name="lower_arm_front"/>
  <link name="lower_arm_rear@chassis"/>
  <link name="lower_arm_rear"/>
  <link name="lower_arm_outer@lower_arm"/>
  <link name="lower_arm_outer"/>
  <link name="camber_link"/>
  <link name="camber_link_inner@chassis"/>
  <link name="camber_link_inner"/>
  <link name="camber_link_outer@camber_link"/>
  <link name="camber_link_outer"/>
  <link name="tierod"/>
  <link name="tierod_inner@rack"/>
  <link name="tierod_inner"/>
  <link name="tierod_outer@tierod"/>
  <link name="tierod_outer"/>
  <link name="integral_link_cross"/>
  <link name="integral_link"/>
  <link name="integral_link_lower@lower_arm"/>
  <link name="integral_link_lower"/>
  <link name="integral_link_upper@integral_link"/>
  <link name="integral_link_upper"/>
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
    <origin xyz="-0.25 0.38 -0.036000000000000004" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.04" upper="0.04" effort="0" velocity="0"/>
  </joint>
  <joint name="lower_arm_front_bushing" type="floating">
    <parent link="chassis"/>
    <child link="lower_arm"/>
    <origin xyz="0.2 0.38 -0.1" rpy="0 0 0"/>
  </joint>
  <joint name="lower_arm_front@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lower_arm_front@chassis"/>
    <origin xyz="0.2 0.38 -0.1" rpy="0 0 0"/>
  </joint>
  <joint name="lower_arm_front_fixed" type="fixed">
    <parent link="lower_arm"/>
    <child link="lower_arm_front"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="lower_arm_rear@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lower_arm_rear@chassis"/>
    <origin xyz="-0.15 0.4 -0.11" rpy="0 0 0"/>
  </joint>
  <joint name="lower_arm_rear_fixed" type="fixed">
    <parent link="lower_arm"/>
    <child link="lower_arm_rear"/>
    <origin xyz="-0.35 0.020000000000000018 -0.009999999999999995" rpy="0 0 0"/>
  </joint>
  <joint name="lower_arm_outer@lower_arm_fixed" type="fixed">
    <parent link="lower_arm"/>
    <child link="lower_arm_outer@lower_arm"/>
    <origin xyz="-0.14 0.35 -0.04000000000000001" rpy="0 0 0"/>
  </joint>
  <joint name="lower_arm_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="lower_arm_outer"/>
    <origin xyz="0.06 -0.030000000000000027 -0.14" rpy="0 0 0"/>
  </joint>
  <joint name="camber_link_inner_bushing" type="floating">
    <parent link="chassis"/>
    <child link="camber_link"/>
    <origin xyz="-0.02 0.42 0.2" rpy="0 0 0"/>
  </joint>
  <joint name="camber_link_inner@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="camber_link_inner@chassis"/>
    <origin xyz="-0.02 0.42 0.2" rpy="0 0 0"/>
  </joint>
  <joint name="camber_link_inner_fixed" type="fixed">
    <parent link="camber_link"/>
    <child link="camber_link_inner"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="camber_link_outer@camber_link_fixed" type="fixed">
    <parent link="camber_link"/>
    <child link="camber_link_outer@camber_link"/>
    <origin xyz="0.01 0.2700000000000001 0" rpy="0 0 0"/>
  </joint>
  <joint name="camber_link_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="camber_link_outer"/>
    <origin xyz="-0.01 -0.06999999999999995 0.2" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_inner_bushing" type="floating">
    <parent link="rack"/>
    <child link="tierod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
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
    <origin xyz="0.01999999999999999 0.32999999999999996 -0.044" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="tierod_outer"/>
    <origin xyz="-0.23 -0.050000000000000044 -0.08" rpy="0 0 0"/>
  </joint>
  <joint name="integral_link_lower_universal" type="revolute">
    <parent link="lower_arm"/>
    <child link="integral_link_cross"/>
    <origin xyz="-0.30000000000000004 0.31000000000000005 -0.06" rpy="0 0 0"/>
    <axis xyz="0.8944271909999164 0.447213595499957 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="integral_link_lower_universal_2" type="revolute">
    <parent link="integral_link_cross"/>
    <child link="integral_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-0.4452851104675857 0.8905702209351738 -0.09276773134741391"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="integral_link_lower@lower_arm_fixed" type="fixed">
    <parent link="lower_arm"/>
    <child link="integral_link_lower@lower_arm"/>
    <origin xyz="-0.30000000000000004 0.31000000000000005 -0.06" rpy="0 0 0"/>
  </joint>
  <joint name="integral_link_lower_fixed" type="fixed">
    <parent link="integral_link"/>
    <child link="integral_link_lower"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="integral_link_upper@integral_link_fixed" type="fixed">
    <parent link="integral_link"/>
    <child link="integral_link_upper@integral_link"/>
    <origin xyz="-0.0049999999999999906 0.010000000000000009 0.12" rpy="0 0 0"/>
  </joint>
  <joint name="integral_link_upper_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="integral_link_upper"/>
    <origin xyz="-0.105 -0.05999999999999994 -0.04" rpy="0 0 0"/>
  </joint>
  <joint name="spring_upper_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="spring_upper"/>
    <origin xyz="-0.02 0.545 0.115" rpy="0 0 0"/>
  </joint>
  <joint name="spring_lower_fixed" type="fixed">
    <parent link="lower_arm"/>
    <child link="spring_lower"/>
    <origin xyz="-0.22 0.19000000000000006 -0.009999999999999995" rpy="0 0 0"/>
  </joint>
  <kcsusp:model name="integral_link_example" template="integral_link" side="left"/>
  <kcsusp:hardpoint name="wheel_centre" frame="wheel_centre"/>
  <kcsusp:wheel name="wheel" body="knuckle" centre_frame="wheel_centre" radius="0.33" spin_axis="0 1.0 0" tyre_rate="250000.0"/>
  <kcsusp:rack name="rack" joint="rack_travel" body="rack" travel_limit="0.04"/>
  <kcsusp:mount name="rack" body="rack" point="-0.25 0.38 -0.036000000000000004"/>
  <kcsusp:bushing name="lower_arm_front" frame_i="lower_arm_front@chassis" frame_j="lower_arm_front" tree_joint="lower_arm_front_bushing" kinematic="revolute" axis1="-0.9979654098963519 0.05702659485122016 -0.02851329742561004" k_trans="2000000.0 9000000.0 4000000.0" k_rot="57.300000000000004 2000.0 2000.0"/>
  <kcsusp:bushing name="lower_arm_rear" frame_i="lower_arm_rear@chassis" frame_j="lower_arm_rear" kinematic="none" k_trans="1500000.0 6000000.0 3000000.0" k_rot="57.300000000000004 1500.0 1500.0"/>
  <kcsusp:mount name="lower_arm_front" body="lower_arm" point="0.2 0.38 -0.1"/>
  <kcsusp:hardpoint name="lower_arm_front" frame="lower_arm_front"/>
  <kcsusp:hardpoint name="lower_arm_rear" frame="lower_arm_rear"/>
  <kcsusp:ball name="lower_arm_outer" frame1="lower_arm_outer@lower_arm" frame2="lower_arm_outer"/>
  <kcsusp:hardpoint name="lower_arm_outer" frame="lower_arm_outer"/>
  <kcsusp:bushing name="camber_link_inner" frame_i="camber_link_inner@chassis" frame_j="camber_link_inner" tree_joint="camber_link_inner_bushing" kinematic="universal" axis1="0.9993148337667671 -0.03701166050988025 0" axis2="0 0 -1.0" k_trans="3000000.0 6000000.0 3000000.0" k_rot="57.300000000000004 57.300000000000004 57.300000000000004"/>
  <kcsusp:mount name="camber_link_inner" body="camber_link" point="-0.02 0.42 0.2"/>
  <kcsusp:hardpoint name="camber_link_inner" frame="camber_link_inner"/>
  <kcsusp:ball name="camber_link_outer" frame1="camber_link_outer@camber_link" frame2="camber_link_outer"/>
  <kcsusp:hardpoint name="camber_link_outer" frame="camber_link_outer"/>
  <kcsusp:bushing name="tierod_inner" frame_i="tierod_inner@rack" frame_j="tierod_inner" tree_joint="tierod_inner_bushing" kinematic="universal" axis1="0.9981684966311908 -0.06049506040189033 0" axis2="-0.007980863987134936 -0.13168425578772647 -0.9912595838566464" k_trans="3000000.0 8000000.0 3000000.0" k_rot="57.300000000000004 57.300000000000004 57.300000000000004"/>
  <kcsusp:hardpoint name="tierod_inner" frame="tierod_inner"/>
  <kcsusp:ball name="tierod_outer" frame1="tierod_outer@tierod" frame2="tierod_outer"/>
  <kcsusp:hardpoint name="tierod_outer" frame="tierod_outer"/>
  <kcsusp:hardpoint name="integral_link_lower" frame="integral_link_lower"/>
  <kcsusp:ball name="integral_link_upper" frame1="integral_link_upper@integral_link" frame2="integral_link_upper"/>
  <kcsusp:hardpoint name="integral_link_upper" frame="integral_link_upper"/>
  <kcsusp:spring name="spring" frame1="spring_upper" frame2="spring_lower" rate="80000.0" design_load="4000.0" seat_offset="0.015" mount="spring_upper"/>
  <kcsusp:hardpoint name="spring_upper" frame="spring_upper"/>
  <kcsusp:hardpoint name="spring_lower" frame="spring_lower"/>
</robot>
