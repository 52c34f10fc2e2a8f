<?xml version="1.0"?>
<!-- kcsusp generic model 'double_pivot_example' (left), generated from generic_double_pivot.toml; SI units -->
<robot name="double_pivot_example" xmlns:kcsusp="urn:kcsusp:urdf:1">
  <link name="chassis"/>
  <link name="knuckle"/>
  <link name="wheel_centre"/>
  <link name="rack"/>
  <link name="uca"/>
  <link name="uca_front@chassis"/>
  <link name="uca_front"/>
  <link name="uca_rear@chassis"/>
  <link name="uca_rear"/>
  <link name="uca_outer@uca"/>
  <link name="uca_outer"/>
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
    <origin xyz="0.15 0.38 -0.02" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.075" upper="0.075" effort="0" velocity="0"/>
  </joint>
  <joint name="uca_front_bushing" type="floating">
    <parent link="chassis"/>
    <child link="uca"/>
    <origin xyz="0.16 0.45 0.18" rpy="0 0 0"/>
  </joint>
  <joint name="uca_front@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="uca_front@chassis"/>
    <origin xyz="0.16 0.45 0.18" rpy="0 0 0"/>
  </joint>
  <joint name="uca_front_fixed" type="fixed">
    <parent link="uca"/>
    <child link="uca_front"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="uca_rear@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="uca_rear@chassis"/>
    <origin xyz="-0.18 0.46 0.19" rpy="0 0 0"/>
  </joint>
  <joint name="uca_rear_fixed" type="fixed">
    <parent link="uca"/>
    <child link="uca_rear"/>
    <origin xyz="-0.33999999999999997 0.010000000000000009 0.010000000000000009" rpy="0 0 0"/>
  </joint>
  <joint name="uca_outer@uca_fixed" type="fixed">
    <parent link="uca"/>
    <child link="uca_outer@uca"/>
    <origin xyz="-0.18 0.23000000000000004 0.020000000000000018" rpy="0 0 0"/>
  </joint>
  <joint name="uca_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="uca_outer"/>
    <origin xyz="-0.02 -0.07999999999999996 0.2" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_inner_bushing" type="floating">
    <parent link="chassis"/>
    <child link="lower_front"/>
    <origin xyz="0.18 0.38 -0.14" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_inner@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lower_front_inner@chassis"/>
    <origin xyz="0.18 0.38 -0.14" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_inner_fixed" type="fixed">
    <parent link="lower_front"/>
    <child link="lower_front_inner"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_outer@lower_front_fixed" type="fixed">
    <parent link="lower_front"/>
    <child link="lower_front_outer@lower_front"/>
    <origin xyz="-0.155 0.345 -0.024999999999999994" rpy="0 0 0"/>
  </joint>
  <joint name="lower_front_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="lower_front_outer"/>
    <origin xyz="0.025 -0.03500000000000003 -0.165" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_inner_bushing" type="floating">
    <parent link="chassis"/>
    <child link="lower_rear"/>
    <origin xyz="-0.22 0.39 -0.135" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_inner@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lower_rear_inner@chassis"/>
    <origin xyz="-0.22 0.39 -0.135" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_inner_fixed" type="fixed">
    <parent link="lower_rear"/>
    <child link="lower_rear_inner"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_outer@lower_rear_fixed" type="fixed">
    <parent link="lower_rear"/>
    <child link="lower_rear_outer@lower_rear"/>
    <origin xyz="0.20500000000000002 0.345 -0.035" rpy="0 0 0"/>
  </joint>
  <joint name="lower_rear_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="lower_rear_outer"/>
    <origin xyz="-0.015 -0.025000000000000022 -0.17" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_inner_universal" type="revolute">
    <parent link="rack"/>
    <child link="tierod_cross"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0.9995411791453814 0.03028912664076908 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="tierod_inner_universal_2" type="revolute">
    <parent link="tierod_cross"/>
    <child link="tierod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0.0009170106420115152 -0.03026135118638006 -0.9995415997925535"/>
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
    <origin xyz="-0.009999999999999981 0.32999999999999996 -0.009999999999999998" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="tierod_outer"/>
    <origin xyz="0.14 -0.050000000000000044 -0.03" rpy="0 0 0"/>
  </joint>
  <joint name="spring_upper_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="spring_upper"/>
    <origin xyz="0.02 0.46 0.43" rpy="0 0 0"/>
  </joint>
  <joint name="spring_lower_fixed" type="fixed">
    <parent link="lower_rear"/>
    <child link="spring_lower"/>
    <origin xyz="0.092 0.15500000000000003 -0.030699999999999977" rpy="0 0 0"/>
  </joint>
  <kcsusp:model name="double_pivot_example" template="generic" side="left"/>
  <kcsusp:hardpoint name="wheel_centre" frame="wheel_centre"/>
  <kcsusp:wheel name="wheel" body="knuckle" centre_frame="wheel_centre" radius="0.32" spin_axis="0 1.0 0" tyre_rate="250000.0"/>
  <kcsusp:rack name="rack" joint="rack_travel" body="rack" travel_limit="0.075"/>
  <kcsusp:mount name="rack" body="rack" point="0.15 0.38 -0.02"/>
  <kcsusp:bushing name="uca_front" frame_i="uca_front@chassis" frame_j="uca_front" tree_joint="uca_front_bushing" kinematic="revolute" axis1="-0.9991360689531966 0.029386354969211693 0.029386354969211693" k_trans="800000.0 5000000.0 5000000.0" k_rot="57.300000000000004 1500.0 1500.0"/>
  <kcsusp:bushing name="uca_rear" frame_i="uca_rear@chassis" frame_j="uca_rear" kinematic="none" k_trans="800000.0 5000000.0 5000000.0" k_rot="57.300000000000004 1500.0 1500.0"/>
  <kcsusp:mount name="uca_front" body="uca" point="0.16 0.45 0.18"/>
  <kcsusp:hardpoint name="uca_front" frame="uca_front"/>
  <kcsusp:hardpoint name="uca_rear" frame="uca_rear"/>
  <kcsusp:ball name="uca_outer" frame1="uca_outer@uca" frame2="uca_outer"/>
  <kcsusp:hardpoint name="uca_outer" frame="uca_outer"/>
  <kcsusp:bushing name="lower_front_inner" frame_i="lower_front_inner@chassis" frame_j="lower_front_inner" tree_joint="lower_front_inner_bushing" kinematic="universal" axis1="0.9121686961106911 0.40981492144103515 0" axis2="0.02702944777068927 -0.06016231923153417 -0.9978225815734452" k_trans="6000000.0 8000000.0 6000000.0" k_rot="57.300000000000004 57.300000000000004 57.300000000000004"/>
  <kcsusp:mount name="lower_front_inner" body="lower_front" point="0.18 0.38 -0.14"/>
  <kcsusp:hardpoint name="lower_front_inner" frame="lower_front_inner"/>
  <kcsusp:ball name="lower_front_outer" frame1="lower_front_outer@lower_front" frame2="lower_front_outer"/>
  <kcsusp:hardpoint name="lower_front_outer" frame="lower_front_outer"/>
  <kcsusp:bushing name="lower_rear_inner" frame_i="lower_rear_inner@chassis" frame_j="lower_rear_inner" tree_joint="lower_rear_inner_bushing" kinematic="universal" axis1="0.8596837754248103 -0.5108265911944525 0" axis2="-0.04438290573249538 -0.07469318281810197 -0.9962183927830495" k_trans="2000000.0 4000000.0 2000000.0" k_rot="57.300000000000004 57.300000000000004 57.300000000000004"/>
  <kcsusp:mount name="lower_rear_inner" body="lower_rear" point="-0.22 0.39 -0.135"/>
  <kcsusp:hardpoint name="lower_rear_inner" frame="lower_rear_inner"/>
  <kcsusp:ball name="lower_rear_outer" frame1="lower_rear_outer@lower_rear" frame2="lower_rear_outer"/>
  <kcsusp:hardpoint name="lower_rear_outer" frame="lower_rear_outer"/>
  <kcsusp:hardpoint name="tierod_inner" frame="tierod_inner"/>
  <kcsusp:ball name="tierod_outer" frame1="tierod_outer@tierod" frame2="tierod_outer"/>
  <kcsusp:hardpoint name="tierod_outer" frame="tierod_outer"/>
  <kcsusp:spring name="spring" frame1="spring_upper" frame2="spring_lower" rate="110000.0" design_load="4000.0" seat_offset="0.015" mount="spring_upper"/>
  <kcsusp:hardpoint name="spring_upper" frame="spring_upper"/>
  <kcsusp:hardpoint name="spring_lower" frame="spring_lower"/>
</robot>
