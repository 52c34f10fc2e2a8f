<?xml version="1.0"?>
<!-- kcsusp double_wishbone model 'chrono_generic_double_wishbone' (left), generated from double_wishbone_chrono.toml; SI units -->
<robot name="chrono_generic_double_wishbone" xmlns:kcsusp="urn:kcsusp:urdf:1">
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
    <origin xyz="-0.04 1.1 -0.026000000000000002" rpy="0 0 0"/>
  </joint>
  <joint name="wheel_centre_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="wheel_centre"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="rack_travel" type="prismatic">
    <parent link="chassis"/>
    <child link="rack"/>
    <origin xyz="-0.279 0.47900000000000004 -0.026000000000000002" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.1" upper="0.1" effort="0" velocity="0"/>
  </joint>
  <joint name="uca_front_bushing" type="floating">
    <parent link="chassis"/>
    <child link="uca"/>
    <origin xyz="0.16 0.539 0.243" rpy="0 0.011967722680925118 -0.09589711575082845"/>
  </joint>
  <joint name="uca_front@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="uca_front@chassis"/>
    <origin xyz="0.16 0.539 0.243" rpy="0 0.011967722680925118 -0.09589711575082845"/>
  </joint>
  <joint name="uca_front_fixed" type="fixed">
    <parent link="uca"/>
    <child link="uca_front"/>
    <origin xyz="0 0 0" rpy="-4.2141066039540096e-20 1.961224678234731e-18 3.7863130151437314e-18"/>
  </joint>
  <joint name="uca_rear@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="uca_rear@chassis"/>
    <origin xyz="-0.339 0.587 0.249" rpy="0 0.011967722680925118 -0.09589711575082845"/>
  </joint>
  <joint name="uca_rear_fixed" type="fixed">
    <parent link="uca"/>
    <child link="uca_rear"/>
    <origin xyz="-0.5013392065258045 1.0867634286757857e-07 2.546481611741393e-07" rpy="-4.2141066039540096e-20 1.961224678234731e-18 3.7863130151437314e-18"/>
  </joint>
  <joint name="uca_outer@uca_fixed" type="fixed">
    <parent link="uca"/>
    <child link="uca_outer@uca"/>
    <origin xyz="-0.2725978190671972 0.24401800124616047 -0.003262530863676957" rpy="-0.0011459660608148898 -0.011912733106954641 0.09590394162621516"/>
  </joint>
  <joint name="uca_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="uca_outer"/>
    <origin xyz="-0.047999999999999994 -0.29200000000000004 0.269" rpy="0 0 0"/>
  </joint>
  <joint name="lca_front_bushing" type="floating">
    <parent link="chassis"/>
    <child link="lca"/>
    <origin xyz="0.199 0.47900000000000004 -0.20600000000000002" rpy="0 0.012454669542231536 -0.12486958133393429"/>
  </joint>
  <joint name="lca_front@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lca_front@chassis"/>
    <origin xyz="0.199 0.47900000000000004 -0.20600000000000002" rpy="0 0.012454669542231536 -0.12486958133393429"/>
  </joint>
  <joint name="lca_front_fixed" type="fixed">
    <parent link="lca"/>
    <child link="lca_front"/>
    <origin xyz="0 0 0" rpy="1.6148971868982088e-19 -1.9817409806210106e-18 5.12572119774326e-18"/>
  </joint>
  <joint name="lca_rear@chassis_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="lca_rear@chassis"/>
    <origin xyz="-0.279 0.539 -0.2" rpy="0 0.012454669542231536 -0.12486958133393429"/>
  </joint>
  <joint name="lca_rear_fixed" type="fixed">
    <parent link="lca"/>
    <child link="lca_rear"/>
    <origin xyz="-0.4817883352675146 1.6679472055360419e-07 -3.5940204160718513e-07" rpy="1.6148971868982088e-19 -1.9817409806210106e-18 5.12572119774326e-18"/>
  </joint>
  <joint name="lca_outer@lca_fixed" type="fixed">
    <parent link="lca"/>
    <child link="lca_outer@lca"/>
    <origin xyz="-0.2885663743741472 0.3859712977730389 -0.06259876097779948" rpy="-0.0015512499094194436 -0.01235769151664638 0.1248791663917594"/>
  </joint>
  <joint name="lca_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="lca_outer"/>
    <origin xyz="0 -0.20200000000000007 -0.23900000000000002" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_inner_universal" type="revolute">
    <parent link="rack"/>
    <child link="tierod_cross"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0.9902311015725113 -0.13943588303765678 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="tierod_inner_universal_2" type="revolute">
    <parent link="tierod_cross"/>
    <child link="tierod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1.0"/>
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
    <origin xyz="0.059000000000000025 0.419 0" rpy="0 0 0"/>
  </joint>
  <joint name="tierod_outer_fixed" type="fixed">
    <parent link="knuckle"/>
    <child link="tierod_outer"/>
    <origin xyz="-0.18 -0.20200000000000007 0" rpy="0 0 0"/>
  </joint>
  <joint name="damper_upper_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="damper_upper"/>
    <origin xyz="-0.088 0.599 0.393" rpy="0 0 0"/>
  </joint>
  <joint name="damper_lower_fixed" type="fixed">
    <parent link="lca"/>
    <child link="damper_lower"/>
    <origin xyz="-0.2668847599749736 0.2073727924064009 -0.003324133371642787" rpy="-0.0015512499094194436 -0.01235769151664638 0.1248791663917594"/>
  </joint>
  <joint name="spring_upper_fixed" type="fixed">
    <parent link="chassis"/>
    <child link="spring_upper"/>
    <origin xyz="-0.064 0.659 0.094" rpy="0 0 0"/>
  </joint>
  <joint name="spring_lower_fixed" type="fixed">
    <parent link="lca"/>
    <child link="spring_lower"/>
    <origin xyz="-0.2668847599749736 0.2073727924064009 -0.003324133371642787" rpy="-0.0015512499094194436 -0.01235769151664638 0.1248791663917594"/>
  </joint>
  <kcsusp:model name="chrono_generic_double_wishbone" template="double_wishbone" side="left"/>
  <kcsusp:hardpoint name="wheel_centre" frame="wheel_centre"/>
  <kcsusp:wheel name="wheel" body="knuckle" centre_frame="wheel_centre" radius="0.467" spin_axis="0 1.0 0"/>
  <kcsusp:rack name="rack" joint="rack_travel" body="rack" travel_limit="0.1"/>
  <kcsusp:mount name="rack" body="rack" point="-0.279 0.47900000000000004 -0.026000000000000002"/>
  <kcsusp:bushing name="uca_front" frame_i="uca_front@chassis" frame_j="uca_front" tree_joint="uca_front_bushing" kinematic="revolute" axis1="-0.9999999999998473 2.1677208056805222e-07 5.079358603092617e-07" k_trans="800000.0 5000000.0 5000000.0" k_rot="400.0 1500.0 1500.0"/>
  <kcsusp:bushing name="uca_rear" frame_i="uca_rear@chassis" frame_j="uca_rear" kinematic="none" k_trans="800000.0 5000000.0 5000000.0" k_rot="400.0 1500.0 1500.0"/>
  <kcsusp:mount name="uca_front" body="uca" point="0.16 0.539 0.243"/>
  <kcsusp:hardpoint name="uca_front" frame="uca_front"/>
  <kcsusp:hardpoint name="uca_rear" frame="uca_rear"/>
  <kcsusp:ball name="uca_outer" frame1="uca_outer@uca" frame2="uca_outer"/>
  <kcsusp:hardpoint name="uca_outer" frame="uca_outer"/>
  <kcsusp:bushing name="lca_front" frame_i="lca_front@chassis" frame_j="lca_front" tree_joint="lca_front_bushing" kinematic="revolute" axis1="-0.9999999999996618 3.4619916744329275e-07 -7.459749755191993e-07" k_trans="1000000.0 8000000.0 8000000.0" k_rot="600.0 2000.0 2000.0"/>
  <kcsusp:bushing name="lca_rear" frame_i="lca_rear@chassis" frame_j="lca_rear" kinematic="none" k_trans="800000.0 3000000.0 3000000.0" k_rot="500.0 1500.0 1500.0"/>
  <kcsusp:mount name="lca_front" body="lca" point="0.199 0.47900000000000004 -0.20600000000000002"/>
  <kcsusp:hardpoint name="lca_front" frame="lca_front"/>
  <kcsusp:hardpoint name="lca_rear" frame="lca_rear"/>
  <kcsusp:ball name="lca_outer" frame1="lca_outer@lca" frame2="lca_outer"/>
  <kcsusp:hardpoint name="lca_outer" frame="lca_outer"/>
  <kcsusp:hardpoint name="tierod_inner" frame="tierod_inner"/>
  <kcsusp:ball name="tierod_outer" frame1="tierod_outer@tierod" frame2="tierod_outer"/>
  <kcsusp:hardpoint name="tierod_outer" frame="tierod_outer"/>
  <kcsusp:hardpoint name="damper_upper" frame="damper_upper"/>
  <kcsusp:hardpoint name="damper_lower" frame="damper_lower"/>
  <kcsusp:spring name="spring" frame1="spring_upper" frame2="spring_lower" rate="369149.0" free_length="0.339" mount="spring_upper"/>
  <kcsusp:hardpoint name="spring_upper" frame="spring_upper"/>
  <kcsusp:hardpoint name="spring_lower" frame="spring_lower"/>
</robot>
