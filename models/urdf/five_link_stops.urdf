<?xml version="1.0"?>
<!-- kcsusp five_link model 'five_link_stops' (left), generated from five_link_stops.toml; SI units -->
<robot name="five_link_stops" xmlns:kcsusp="urn:kcsusp:urdf:1">
  <link name="chassis"/>
  <link name="knuckle"/>
  <link name="wheel_centre"/>
  <link name="rack"/>
  <link name="upper_front"/>
  <link name="upper_front_inner@chassis"/>
  <link name="upper_front_inner"/>
  <link name="upper_front_outer@upper_front"/>
  <link name="upper_front_outer"/>
  <link name="upper_rear"/>
  <link name="upper_rear_inner@chassis"/>
  <link name="upper_rear_inner"/>
  <link name="upper_rear_outer@upper_rear"/>
  <link name="upper_rear_outer"/>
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
    <origin xyz="0 0.75 0" rpy="0 0 0"/>
  </joint>
  <joint name="wheel_centre_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="wheel_centre"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="rack_travel" type="prismatic">
    <parent link="chassis"/>
    <child link="rack"/>
    <origin xyz="-0.27 0.33 0.05" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.08" upper="0.08" effort="0" velocity="0"/>
  </joint>
  <joint name="upper_front_inner_bushing" type="floating">
    <parent link="chassis"/>
    <child link="upper_front"/>
    <origin xyz="0.06 0.38 0.2" rpy="0 0 0"/>
  </joint>
  <joint name="upper_front_inner@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="upper_front_inner@chassis"/>
    <origin xyz="0.06 0.38 0.2" rpy="0 0 0"/>
  </joint>
  <joint name="upper_front_inner_fixed" type="fixed">
    <parent link="upper_front"/>
    <child link="upper_front_inner"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="upper_front_outer@upper_front_fixed" type="fixed">
    <parent link="upper_front"/>
    <child link="upper_front_outer@upper_front"/>
    <origin xyz="-0.039999999999999994 0.31000000000000005 0" rpy="0 0 0"/>
  </joint>
  <joint name="upper_front_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="upper_front_outer"/>
    <origin xyz="0.02 -0.05999999999999994 0.2" rpy="0 0 0"/>
  </joint>
  <joint name="upper_rear_inner_bushing" type="floating">
    <parent link="chassis"/>
    <child link="upper_rear"/>
    <origin xyz="-0.18 0.4 0.18" rpy="0 0 0"/>
  </joint>
  <joint name="upper_rear_inner@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="upper_rear_inner@chassis"/>
    <origin xyz="-0.18 0.4 0.18" rpy="0 0 0"/>
  </joint>
  <joint name="upper_rear_inner_fixed" type="fixed">
    <parent link="upper_rear"/>
    <child link="upper_rear_inner"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="upper_rear_outer@upper_rear_fixed" type="fixed">
    <parent link="upper_rear"/>
    <child link="upper_rear_outer@upper_rear"/>
    <origin xyz="0.15 0.28 0.010000000000000009" rpy="0 0 0"/>
  </joint>
  <joint name="upper_rear_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="upper_rear_outer"/>
    <origin xyz="-0.03 -0.06999999999999995 0.19" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_inner_bushing" type="floating">
    <parent link="chassis"/>
    <child link="lower_front"/>
    <origin xyz="0.12 0.33 -0.09" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_inner@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lower_front_inner@chassis"/>
    <origin xyz="0.12 0.33 -0.09" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_inner_fixed" type="fixed">
    <parent link="lower_front"/>
    <child link="lower_front_inner"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_outer@lower_front_fixed" type="fixed">
    <parent link="lower_front"/>
    <child link="lower_front_outer@lower_front"/>
    <origin xyz="-0.11 0.38999999999999996 -0.03" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="lower_front_outer"/>
    <origin xyz="0.01 -0.030000000000000027 -0.12" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_inner_bushing" type="floating">
    <parent link="chassis"/>
    <child link="lower_rear"/>
    <origin xyz="-0.3 0.36 -0.08" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_inner@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lower_rear_inner@chassis"/>
    <origin xyz="-0.3 0.36 -0.08" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_inner_fixed" type="fixed">
    <parent link="lower_rear"/>
    <child link="lower_rear_inner"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_outer@lower_rear_fixed" type="fixed">
    <parent link="lower_rear"/>
    <child link="lower_rear_outer@lower_rear"/>
    <origin xyz="0.27999999999999997 0.37 -0.05" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="lower_rear_outer"/>
    <origin xyz="-0.02 -0.020000000000000018 -0.13" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_inner_universal" type="revolute">
    <parent link="rack"/>
    <child link="tierod_cross"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0.9985422732775083 -0.053975258015000485 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="tierod_inner_universal_2" type="revolute">
    <parent link="tierod_cross"/>
    <child link="tierod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-0.004355740120479913 -0.08058119222887834 -0.9967385309031529"/>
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
    <origin xyz="0.020000000000000018 0.37000000000000005 -0.030000000000000002" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="tierod_outer"/>
    <origin xyz="-0.25 -0.04999999999999993 0.02" rpy="0 0 0"/>
  </joint>
  <joint name="spring_upper_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="spring_upper"/>
    <origin xyz="-0.16 0.53 0.115" rpy="0 0 0"/>
  </joint>
  <joint name="spring_lower_fixed" type="fixed">
    <parent link="lower_rear"/>
    <child link="spring_lower"/>
    <origin xyz="0.13999999999999999 0.18500000000000005 -0.039999999999999994" rpy="0 0 0"/>
  </joint>
  <kcsusp:model name="five_link_stops" template="five_link" side="left"/>
  <kcsusp:hardpoint name="wheel_centre" frame="wheel_centre"/>
  <kcsusp:wheel name="wheel" body="knuckle" centre_frame="wheel_centre" radius="0.33" spin_axis="0 1.0 0" tyre_rate="250000.0"/>
  <kcsusp:rack name="rack" joint="rack_travel" body="rack" travel_limit="0.08"/>
  <kcsusp:mount name="rack" body="rack" point="-0.27 0.33 0.05"/>
  <kcsusp:bushing name="upper_front_inner" frame_i="upper_front_inner@chassis" frame_j="upper_front_inner" tree_joint="upper_front_inner_bushing" kinematic="universal" axis1="0.9917778666340252 0.12797133763019677 0" axis2="0 0 -1.0" k_trans="2200000.0 2200000.0 250000.0" k_rot="5.5 5.5 5.5"/>
  <kcsusp:mount name="upper_front_inner" body="upper_front" point="0.06 0.38 0.2"/>
  <kcsusp:hardpoint name="upper_front_inner" frame="upper_front_inner"/>
  <kcsusp:ball name="upper_front_outer" frame1="upper_front_outer@upper_front" frame2="upper_front_outer"/>
  <kcsusp:hardpoint name="upper_front_outer" frame="upper_front_outer"/>
  <kcsusp:bushing name="upper_rear_inner" frame_i="upper_rear_inner@chassis" frame_j="upper_rear_inner" tree_joint="upper_rear_inner_bushing" kinematic="universal" axis1="0.8814799700287821 -0.4722214125154189 0" axis2="0.014858842832963499 0.027736506621531872 -0.999504827897344" k_trans="2200000.0 2200000.0 250000.0" k_rot="5.5 5.5 5.5"/>
  <kcsusp:mount name="upper_rear_inner" body="upper_rear" point="-0.18 0.4 0.18"/>
  <kcsusp:hardpoint name="upper_rear_inner" frame="upper_rear_inner"/>
  <kcsusp:ball name="upper_rear_outer" frame1="upper_rear_outer@upper_rear" frame2="upper_rear_outer"/>
  <kcsusp:hardpoint name="upper_rear_outer" frame="upper_rear_outer"/>
  <kcsusp:bushing name="lower_front_inner" frame_i="lower_front_inner@chassis" frame_j="lower_front_inner" tree_joint="lower_front_inner_bushing" kinematic="universal" axis1="0.9624496759864039 0.2714601650218062 0" axis2="0.020042589280465054 -0.07106008926710337 -0.9972706545007157" k_trans="30000000.0 35000000.0 2500000.0" k_rot="16.0 3.0 3.0"/>
  <kcsusp:mount name="lower_front_inner" body="lower_front" point="0.12 0.33 -0.09"/>
  <kcsusp:hardpoint name="lower_front_inner" frame="lower_front_inner"/>
  <kcsusp:ball name="lower_front_outer" frame1="lower_front_outer@lower_front" frame2="lower_front_outer"/>
  <kcsusp:hardpoint name="lower_front_outer" frame="lower_front_outer"/>
  <kcsusp:bushing name="lower_rear_inner" frame_i="lower_rear_inner@chassis" frame_j="lower_rear_inner" tree_joint="lower_rear_inner_bushing" kinematic="universal" axis1="0.7974063856023162 -0.6034426701855364 0" axis2="-0.06465127335538033 -0.08543203979103832 -0.9942442252438132" k_trans="3200000.0 420000.0 250000.0" k_rot="16.0 3.0 3.0" table_y="-0.005 -6000.0 -0.003 -1800.0 -0.001 -450.0 0 0 0.001 420.0 0.003 1500.0 0.005 4000.0"/>
  <kcsusp:mount name="lower_rear_inner" body="lower_rear" point="-0.3 0.36 -0.08"/>
  <kcsusp:hardpoint name="lower_rear_inner" frame="lower_rear_inner"/>
  <kcsusp:ball name="lower_rear_outer" frame1="lower_rear_outer@lower_rear" frame2="lower_rear_outer"/>
  <kcsusp:hardpoint name="lower_rear_outer" frame="lower_rear_outer"/>
  <kcsusp:hardpoint name="tierod_inner" frame="tierod_inner"/>
  <kcsusp:ball name="tierod_outer" frame1="tierod_outer@tierod" frame2="tierod_outer"/>
  <kcsusp:hardpoint name="tierod_outer" frame="tierod_outer"/>
  <kcsusp:spring name="spring" frame1="spring_upper" frame2="spring_lower" rate="90000.0" design_load="4000.0" seat_offset="0.015" mount="spring_upper"/>
  <kcsusp:hardpoint name="spring_upper" frame="spring_upper"/>
  <kcsusp:hardpoint name="spring_lower" frame="spring_lower"/>
  <kcsusp:stop name="bump_stop" kind="bump" between="spring" frame1="spring_upper" frame2="spring_lower" gap="0.03" blend="0.001" table="0 0 0.005 300.0 0.01 900.0 0.015 2200.0 0.02 4800.0 0.025 9500.0 0.03 17000.0"/>
  <kcsusp:stop name="rebound_stop" kind="rebound" between="spring" frame1="spring_upper" frame2="spring_lower" gap="0.04" blend="0.001" table="0 0 0.003 500.0 0.006 1500.0 0.01 4000.0 0.015 9000.0"/>
</robot>
