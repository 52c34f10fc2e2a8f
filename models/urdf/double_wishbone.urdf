<?xml version="1.0"?>
<!-- kcsusp double_wishbone model 'double_wishbone_example' (left), generated from double_wishbone.toml; SI units -->
<robot name="double_wishbone_example" xmlns:kcsusp="urn:kcsusp:urdf:1">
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
  <link name="lca"/>
  <link name="lca_front@chassis"/>
  <link name="lca_front"/>
  <link name="lca_rear@chassis"/>
  <link name="lca_rear"/>
  <link name="lca_outer@lca"/>
  <link name="lca_outer"/>
  <link name="tierod_cross"/>
  <link name="tierod"/>
  <link name="tierod_inner@rack"/>
  <link name="tierod_inner"/>
  <link name="tierod_outer@tierod"/>
  <link name="tierod_outer"/>
  <link name="damper_upper"/>
  <link name="damper_lower"/>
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
    <origin xyz="-0.15 0.38 -0.02" rpy="0 0 0"/>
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
  <joint name="lca_front_bushing" type="floating">
    <parent link="chassis"/>
    <child link="lca"/>
    <origin xyz="0.2 0.35000000000000003 -0.15" rpy="0 0 0"/>
  </joint>
  <joint name="lca_front@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lca_front@chassis"/>
    <origin xyz="0.2 0.35000000000000003 -0.15" rpy="0 0 0"/>
  </joint>
  <joint name="lca_front_fixed" type="fixed">
    <parent link="lca"/>
    <child link="lca_front"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="lca_rear@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lca_rear@chassis"/>
    <origin xyz="-0.2 0.37 -0.14" rpy="0 0 0"/>
  </joint>
  <joint name="lca_rear_fixed" type="fixed">
    <parent link="lca"/>
    <child link="lca_rear"/>
    <origin xyz="-0.4 0.019999999999999962 0.009999999999999981" rpy="0 0 0"/>
  </joint>
  <joint name="lca_outer@lca_fixed" type="fixed">
    <parent link="lca"/>
    <child link="lca_outer@lca"/>
    <origin xyz="-0.2 0.37999999999999995 -0.020000000000000018" rpy="0 0 0"/>
  </joint>
  <joint name="lca_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="lca_outer"/>
    <origin xyz="0 -0.030000000000000027 -0.17" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_inner_universal" type="revolute">
    <parent link="rack"/>
    <child link="tierod_cross"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0.9995411791453814 -0.03028912664076908 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="tierod_inner_universal_2" type="revolute">
    <parent link="tierod_cross"/>
    <child link="tierod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-0.0009170106420115152 -0.03026135118638006 -0.9995415997925535"/>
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
    <origin xyz="0.009999999999999981 0.32999999999999996 -0.009999999999999998" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="tierod_outer"/>
    <origin xyz="-0.14 -0.050000000000000044 -0.03" rpy="0 0 0"/>
  </joint>
  <joint name="damper_upper_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="damper_upper"/>
    <origin xyz="-0.02 0.47000000000000003 0.42" rpy="0 0 0"/>
  </joint>
  <joint name="damper_lower_fixed" type="fixed">
    <parent link="lca"/>
    <child link="damper_lower"/>
    <origin xyz="-0.22 0.20500000000000002 0.03199999999999999" rpy="0 0 0"/>
  </joint>
  <joint name="spring_upper_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="spring_upper"/>
    <origin xyz="-0.02 0.465 0.43" rpy="0 0 0"/>
  </joint>
  <joint name="spring_lower_fixed" type="fixed">
    <parent link="lca"/>
    <child link="spring_lower"/>
    <origin xyz="-0.22 0.21000000000000002 0.03" rpy="0 0 0"/>
  </joint>
  <kcsusp:model name="double_wishbone_example" template="double_wishbone" side="left"/>
  <kcsusp:hardpoint name="wheel_centre" frame="wheel_centre"/>
  <kcsusp:wheel name="wheel" body="knuckle" centre_frame="wheel_centre" radius="0.32" spin_axis="0 1.0 0" tyre_rate="250000.0"/>
  <kcsusp:rack name="rack" joint="rack_travel" body="rack" travel_limit="0.075"/>
  <kcsusp:mount name="rack" body="rack" point="-0.15 0.38 -0.02"/>
  <kcsusp:bushing name="uca_front" frame_i="uca_front@chassis" frame_j="uca_front" tree_joint="uca_front_bushing" kinematic="revolute" axis1="-0.9991360689531966 0.029386354969211693 0.029386354969211693" k_trans="800000.0 5000000.0 5000000.0" k_rot="57.300000000000004 1500.0 1500.0"/>
  <kcsusp:bushing name="uca_rear" frame_i="uca_rear@chassis" frame_j="uca_rear" kinematic="none" k_trans="800000.0 5000000.0 5000000.0" k_rot="57.300000000000004 1500.0 1500.0"/>
  <kcsusp:mount name="uca_front" body="uca" point="0.16 0.45 0.18"/>
  <kcsusp:hardpoint name="uca_front" frame="uca_front"/>
  <kcsusp:hardpoint name="uca_rear" frame="uca_rear"/>
  <kcsusp:ball name="uca_outer" frame1="uca_outer@uca" frame2="uca_outer"/>
  <kcsusp:hardpoint name="uca_outer" frame="uca_outer"/>
  <kcsusp:bushing name="lca_front" frame_i="lca_front@chassis" frame_j="lca_front" tree_joint="lca_front_bushing" kinematic="revolute" axis1="-0.9984411525986356 0.04992205762993169 0.024961028814965844" k_trans="1000000.0 8000000.0 8000000.0" k_rot="57.300000000000004 2000.0 2000.0"/>
  <kcsusp:bushing name="lca_rear" frame_i="lca_rear@chassis" frame_j="lca_rear" kinematic="none" k_trans="800000.0 3000000.0 3000000.0" k_rot="57.300000000000004 1500.0 1500.0"/>
  <kcsusp:mount name="lca_front" body="lca" point="0.2 0.35000000000000003 -0.15"/>
  <kcsusp:hardpoint name="lca_front" frame="lca_front"/>
  <kcsusp:hardpoint name="lca_rear" frame="lca_rear"/>
  <kcsusp:ball name="lca_outer" frame1="lca_outer@lca" frame2="lca_outer"/>
  <kcsusp:hardpoint name="lca_outer" frame="lca_outer"/>
  <kcsusp:hardpoint name="tierod_inner" frame="tierod_inner"/>
  <kcsusp:ball name="tierod_outer" frame1="tierod_outer@tierod" frame2="tierod_outer"/>
  <kcsusp:hardpoint name="tierod_outer" frame="tierod_outer"/>
  <kcsusp:hardpoint name="damper_upper" frame="damper_upper"/>
  <kcsusp:hardpoint name="damper_lower" frame="damper_lower"/>
  <kcsusp:spring name="spring" frame1="spring_upper" frame2="spring_lower" rate="80000.0" design_load="4000.0" mount="spring_upper"/>
  <kcsusp:hardpoint name="spring_upper" frame="spring_upper"/>
  <kcsusp:hardpoint name="spring_lower" frame="spring_lower"/>
</robot>
