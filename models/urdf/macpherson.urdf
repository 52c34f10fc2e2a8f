<?xml version="1.0"?>
<!-- kcsusp macpherson model 'macpherson_example' (left), generated from macpherson.toml; SI units -->
<robot name="macpherson_example" xmlns:kcsusp="urn:kcsusp:urdf:1">
  <link name="chassis"/>
  <link name="knuckle"/>
  <link name="wheel_centre"/>
  <link name="rack"/>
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
  <link name="strut_lower"/>
  <link name="top_mount"/>
  <link name="strut_top@chassis"/>
  <link name="strut_top"/>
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
    <origin xyz="-0.14 0.37 0.056" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.075" upper="0.075" effort="0" velocity="0"/>
  </joint>
  <joint name="lca_front_bushing" type="floating">
    <parent link="chassis"/>
    <child link="lca"/>
    <origin xyz="0.15 0.36 -0.14" rpy="0 0 0"/>
  </joint>
  <joint name="lca_front@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lca_front@chassis"/>
    <origin xyz="0.15 0.36 -0.14" rpy="0 0 0"/>
  </joint>
  <joint name="lca_front_fixed" type="fixed">
    <parent link="lca"/>
    <child link="lca_front"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="lca_rear@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lca_rear@chassis"/>
    <origin xyz="-0.25 0.38 -0.13" rpy="0 0 0"/>
  </joint>
  <joint name="lca_rear_fixed" type="fixed">
    <parent link="lca"/>
    <child link="lca_rear"/>
    <origin xyz="-0.4 0.020000000000000018 0.010000000000000009" rpy="0 0 0"/>
  </joint>
  <joint name="lca_outer@lca_fixed" type="fixed">
    <parent link="lca"/>
    <child link="lca_outer@lca"/>
    <origin xyz="-0.15 0.36 -0.01999999999999999" rpy="0 0 0"/>
  </joint>
  <joint name="lca_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="lca_outer"/>
    <origin xyz="0 -0.030000000000000027 -0.16" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_inner_universal" type="revolute">
    <parent link="rack"/>
    <child link="tierod_cross"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0.9995411791453814 -0.030289126640769156 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="tierod_inner_universal_2" type="revolute">
    <parent link="tierod_cross"/>
    <child link="tierod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-0.0005503678366677324 -0.018162138610035156 -0.9998349032797136"/>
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
    <origin xyz="0.010000000000000009 0.33000000000000007 -0.005999999999999998" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="tierod_outer"/>
    <origin xyz="-0.13 -0.04999999999999993 0.05" rpy="0 0 0"/>
  </joint>
  <joint name="strut_lower_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="strut_lower"/>
    <origin xyz="-0.01 -0.08999999999999997 0.12" rpy="0.13538962549141953 -0.045423279421577006 0"/>
  </joint>
  <joint name="strut_top_bushing" type="floating">
    <parent link="chassis"/>
    <child link="top_mount"/>
    <origin xyz="-0.03 0.6 0.56" rpy="0 0 0"/>
  </joint>
  <joint name="strut_top@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="strut_top@chassis"/>
    <origin xyz="-0.03 0.6 0.56" rpy="0 0 0"/>
  </joint>
  <joint name="strut_top_fixed" type="fixed">
    <parent link="top_mount"/>
    <child link="strut_top"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="spring_upper_fixed" type="fixed">
    <parent link="top_mount"/>
    <child link="spring_upper"/>
    <origin xyz="0.0009999999999999974 0.0030000000000000027 -0.02200000000000002" rpy="0 0 0"/>
  </joint>
  <joint name="spring_lower_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="spring_lower"/>
    <origin xyz="-0.020399999999999998 -0.12120000000000009 0.3488" rpy="0 0 0"/>
  </joint>
  <kcsusp:model name="macpherson_example" template="macpherson" side="left"/>
  <kcsusp:hardpoint name="wheel_centre" frame="wheel_centre"/>
  <kcsusp:wheel name="wheel" body="knuckle" centre_frame="wheel_centre" radius="0.315" spin_axis="0 1.0 0" tyre_rate="250000.0"/>
  <kcsusp:rack name="rack" joint="rack_travel" body="rack" travel_limit="0.075"/>
  <kcsusp:mount name="rack" body="rack" point="-0.14 0.37 0.056"/>
  <kcsusp:bushing name="lca_front" frame_i="lca_front@chassis" frame_j="lca_front" tree_joint="lca_front_bushing" kinematic="revolute" axis1="-0.9984411525986356 0.04992205762993183 0.024961028814965914" k_trans="1500000.0 9000000.0 9000000.0" k_rot="57.300000000000004 2000.0 2000.0"/>
  <kcsusp:bushing name="lca_rear" frame_i="lca_rear@chassis" frame_j="lca_rear" kinematic="none" k_trans="1000000.0 2500000.0 2500000.0" k_rot="57.300000000000004 1500.0 1500.0"/>
  <kcsusp:mount name="lca_front" body="lca" point="0.15 0.36 -0.14"/>
  <kcsusp:hardpoint name="lca_front" frame="lca_front"/>
  <kcsusp:hardpoint name="lca_rear" frame="lca_rear"/>
  <kcsusp:ball name="lca_outer" frame1="lca_outer@lca" frame2="lca_outer"/>
  <kcsusp:hardpoint name="lca_outer" frame="lca_outer"/>
  <kcsusp:hardpoint name="tierod_inner" frame="tierod_inner"/>
  <kcsusp:ball name="tierod_outer" frame1="tierod_outer@tierod" frame2="tierod_outer"/>
  <kcsusp:hardpoint name="tierod_outer" frame="tierod_outer"/>
  <kcsusp:bushing name="strut_top" frame_i="strut_top@chassis" frame_j="strut_top" tree_joint="strut_top_bushing" kinematic="fixed" k_trans="1200000.0 1200000.0 2500000.0" k_rot="1000.0 1000.0 100.0"/>
  <kcsusp:mount name="strut_top" body="top_mount" point="-0.03 0.6 0.56"/>
  <kcsusp:point_on_line name="strut_top" point_frame="strut_top" line_frame="strut_lower"/>
  <kcsusp:hardpoint name="strut_top" frame="strut_top"/>
  <kcsusp:hardpoint name="strut_lower" frame="strut_lower"/>
  <kcsusp:spring name="spring" frame1="spring_upper" frame2="spring_lower" rate="28000.0" design_load="4500.0" mount="spring_upper"/>
  <kcsusp:hardpoint name="spring_upper" frame="spring_upper"/>
  <kcsusp:hardpoint name="spring_lower" frame="spring_lower"/>
</robot>
