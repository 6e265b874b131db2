<robot xmlns:ns0="http://drake.mit.edu" name="quadruped">
  <material name="body_gray"><color rgba="0.35 0.37 0.40 1" /></material>
  <material name="hip_black"><color rgba="0.10 0.10 0.12 1" /></material>
  <material name="thigh_orange"><color rgba="0.90 0.45 0.10 1" /></material>
  <material name="calf_gray"><color rgba="0.65 0.65 0.68 1" /></material>
  <material name="foot_black"><color rgba="0.05 0.05 0.05 1" /></material>
  <material name="front_marker"><color rgba="0.85 0.10 0.10 1" /></material>

  
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="12.4" />
      <inertia ixx="0.067" ixy="0" ixz="0" iyy="0.272" iyz="0" izz="0.324" />
    </inertial>
    <visual name="base_box">
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry><box size="0.42 0.22 0.10" /></geometry>
      <material name="body_gray" />
    </visual>
    <visual name="base_front_marker">
      
      <origin xyz="0.205 0 0.02" rpy="0 0 0" />
      <geometry><box size="0.02 0.12 0.03" /></geometry>
      <material name="front_marker" />
    </visual>
    <collision name="base_collision">
      
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry><box size="0.42 0.22 0.10" /></geometry>
      <ns0:proximity_properties>
        <ns0:mu_dynamic value="0.5" />
        <ns0:mu_static value="0.5" />
        <ns0:point_contact_stiffness value="1e6" />
        <ns0:hunt_crossley_dissipation value="5.0" />
        <ns0:relaxation_time value="0.01" />
      </ns0:proximity_properties>
    </collision>
  </link>

  
  <link name="FL_hip">
    <inertial>
      <origin xyz="0 0.04 0" rpy="0 0 0" />
      <mass value="0.06" />
      
      <inertia ixx="4.55e-05" ixy="0" ixz="0" iyy="2.7e-05" iyz="0" izz="4.55e-05" />
    </inertial>
    <visual name="FL_hip_abad_motor">
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0" />
      <geometry><cylinder radius="0.035" length="0.05" /></geometry>
      <material name="hip_black" />
    </visual>
    <visual name="FL_hip_link">
      <origin xyz="0 0.04 0" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.03" length="0.08" /></geometry>
      <material name="hip_black" />
    </visual>
  </link>
  <link name="FL_thigh">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <mass value="0.08" />
      
      <inertia ixx="0.000327167" ixy="0" ixz="0" iyy="0.000327167" iyz="0" izz="9e-06" />
    </inertial>
    <visual name="FL_thigh_rod">
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <geometry><cylinder radius="0.015" length="0.22" /></geometry>
      <material name="thigh_orange" />
    </visual>
    <visual name="FL_hip_pitch_motor">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.035" length="0.04" /></geometry>
      <material name="hip_black" />
    </visual>
    <visual name="FL_knee_cap">
      <origin xyz="0 0 -0.22" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.018" length="0.03" /></geometry>
      <material name="hip_black" />
    </visual>
  </link>
  <link name="FL_calf">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <mass value="0.05" />
      
      <inertia ixx="0.000202917" ixy="0" ixz="0" iyy="0.000202917" iyz="0" izz="2.5e-06" />
    </inertial>
    <visual name="FL_calf_rod">
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <geometry><cylinder radius="0.01" length="0.22" /></geometry>
      <material name="calf_gray" />
    </visual>
    <visual name="FL_foot_visual">
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry><sphere radius="0.02" /></geometry>
      <material name="foot_black" />
    </visual>
    <collision name="FL_foot_collision">
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry><sphere radius="0.02" /></geometry>
      <ns0:proximity_properties>
        <ns0:mu_dynamic value="0.5" />
        <ns0:mu_static value="0.5" />
        <ns0:point_contact_stiffness value="1e6" />
        <ns0:hunt_crossley_dissipation value="5.0" />
        <ns0:relaxation_time value="0.01" />
      </ns0:proximity_properties>
    </collision>
  </link>
  <joint name="FL_hip_abad" type="revolute">
    <parent link="base" />
    <child link="FL_hip" />
    <origin xyz="0.19 0.07 0" rpy="0 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="-0.8" upper="0.8" effort="33.5" velocity="30" />
  </joint>
  <joint name="FL_hip_pitch" type="revolute">
    <parent link="FL_hip" />
    <child link="FL_thigh" />
    <origin xyz="0 0.08 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-1.5" upper="3.0" effort="33.5" velocity="30" />
  </joint>
  <joint name="FL_knee" type="revolute">
    <parent link="FL_thigh" />
    <child link="FL_calf" />
    <origin xyz="0 0 -0.22" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-2.7" upper="-0.5" effort="33.5" velocity="30" />
  </joint>

  
  <link name="FR_hip">
    <inertial>
      <origin xyz="0 -0.04 0" rpy="0 0 0" />
      <mass value="0.06" />
      
      <inertia ixx="4.55e-05" ixy="0" ixz="0" iyy="2.7e-05" iyz="0" izz="4.55e-05" />
    </inertial>
    <visual name="FR_hip_abad_motor">
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0" />
      <geometry><cylinder radius="0.035" length="0.05" /></geometry>
      <material name="hip_black" />
    </visual>
    <visual name="FR_hip_link">
      <origin xyz="0 -0.04 0" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.03" length="0.08" /></geometry>
      <material name="hip_black" />
    </visual>
  </link>
  <link name="FR_thigh">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <mass value="0.08" />
      
      <inertia ixx="0.000327167" ixy="0" ixz="0" iyy="0.000327167" iyz="0" izz="9e-06" />
    </inertial>
    <visual name="FR_thigh_rod">
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <geometry><cylinder radius="0.015" length="0.22" /></geometry>
      <material name="thigh_orange" />
    </visual>
    <visual name="FR_hip_pitch_motor">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.035" length="0.04" /></geometry>
      <material name="hip_black" />
    </visual>
    <visual name="FR_knee_cap">
      <origin xyz="0 0 -0.22" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.018" length="0.03" /></geometry>
      <material name="hip_black" />
    </visual>
  </link>
  <link name="FR_calf">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <mass value="0.05" />
      
      <inertia ixx="0.000202917" ixy="0" ixz="0" iyy="0.000202917" iyz="0" izz="2.5e-06" />
    </inertial>
    <visual name="FR_calf_rod">
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <geometry><cylinder radius="0.01" length="0.22" /></geometry>
      <material name="calf_gray" />
    </visual>
    <visual name="FR_foot_visual">
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry><sphere radius="0.02" /></geometry>
      <material name="foot_black" />
    </visual>
    <collision name="FR_foot_collision">
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry><sphere radius="0.02" /></geometry>
      <ns0:proximity_properties>
        <ns0:mu_dynamic value="0.5" />
        <ns0:mu_static value="0.5" />
        <ns0:point_contact_stiffness value="1e6" />
        <ns0:hunt_crossley_dissipation value="5.0" />
        <ns0:relaxation_time value="0.01" />
      </ns0:proximity_properties>
    </collision>
  </link>
  <joint name="FR_hip_abad" type="revolute">
    <parent link="base" />
    <child link="FR_hip" />
    <origin xyz="0.19 -0.07 0" rpy="0 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="-0.8" upper="0.8" effort="33.5" velocity="30" />
  </joint>
  <joint name="FR_hip_pitch" type="revolute">
    <parent link="FR_hip" />
    <child link="FR_thigh" />
    <origin xyz="0 -0.08 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-1.5" upper="3.0" effort="33.5" velocity="30" />
  </joint>
  <joint name="FR_knee" type="revolute">
    <parent link="FR_thigh" />
    <child link="FR_calf" />
    <origin xyz="0 0 -0.22" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-2.7" upper="-0.5" effort="33.5" velocity="30" />
  </joint>

  
  <link name="RL_hip">
    <inertial>
      <origin xyz="0 0.04 0" rpy="0 0 0" />
      <mass value="0.06" />
      
      <inertia ixx="4.55e-05" ixy="0" ixz="0" iyy="2.7e-05" iyz="0" izz="4.55e-05" />
    </inertial>
    <visual name="RL_hip_abad_motor">
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0" />
      <geometry><cylinder radius="0.035" length="0.05" /></geometry>
      <material name="hip_black" />
    </visual>
    <visual name="RL_hip_link">
      <origin xyz="0 0.04 0" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.03" length="0.08" /></geometry>
      <material name="hip_black" />
    </visual>
  </link>
  <link name="RL_thigh">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <mass value="0.08" />
      
      <inertia ixx="0.000327167" ixy="0" ixz="0" iyy="0.000327167" iyz="0" izz="9e-06" />
    </inertial>
    <visual name="RL_thigh_rod">
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <geometry><cylinder radius="0.015" length="0.22" /></geometry>
      <material name="thigh_orange" />
    </visual>
    <visual name="RL_hip_pitch_motor">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.035" length="0.04" /></geometry>
      <material name="hip_black" />
    </visual>
    <visual name="RL_knee_cap">
      <origin xyz="0 0 -0.22" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.018" length="0.03" /></geometry>
      <material name="hip_black" />
    </visual>
  </link>
  <link name="RL_calf">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <mass value="0.05" />
      
      <inertia ixx="0.000202917" ixy="0" ixz="0" iyy="0.000202917" iyz="0" izz="2.5e-06" />
    </inertial>
    <visual name="RL_calf_rod">
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <geometry><cylinder radius="0.01" length="0.22" /></geometry>
      <material name="calf_gray" />
    </visual>
    <visual name="RL_foot_visual">
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry><sphere radius="0.02" /></geometry>
      <material name="foot_black" />
    </visual>
    <collision name="RL_foot_collision">
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry><sphere radius="0.02" /></geometry>
      <ns0:proximity_properties>
        <ns0:mu_dynamic value="0.5" />
        <ns0:mu_static value="0.5" />
        <ns0:point_contact_stiffness value="1e6" />
        <ns0:hunt_crossley_dissipation value="5.0" />
        <ns0:relaxation_time value="0.01" />
      </ns0:proximity_properties>
    </collision>
  </link>
  <joint name="RL_hip_abad" type="revolute">
    <parent link="base" />
    <child link="RL_hip" />
    <origin xyz="-0.19 0.07 0" rpy="0 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="-0.8" upper="0.8" effort="33.5" velocity="30" />
  </joint>
  <joint name="RL_hip_pitch" type="revolute">
    <parent link="RL_hip" />
    <child link="RL_thigh" />
    <origin xyz="0 0.08 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-1.5" upper="3.0" effort="33.5" velocity="30" />
  </joint>
  <joint name="RL_knee" type="revolute">
    <parent link="RL_thigh" />
    <child link="RL_calf" />
    <origin xyz="0 0 -0.22" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-2.7" upper="-0.5" effort="33.5" velocity="30" />
  </joint>

  
  <link name="RR_hip">
    <inertial>
      <origin xyz="0 -0.04 0" rpy="0 0 0" />
      <mass value="0.06" />
      
      <inertia ixx="4.55e-05" ixy="0" ixz="0" iyy="2.7e-05" iyz="0" izz="4.55e-05" />
    </inertial>
    <visual name="RR_hip_abad_motor">
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0" />
      <geometry><cylinder radius="0.035" length="0.05" /></geometry>
      <material name="hip_black" />
    </visual>
    <visual name="RR_hip_link">
      <origin xyz="0 -0.04 0" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.03" length="0.08" /></geometry>
      <material name="hip_black" />
    </visual>
  </link>
  <link name="RR_thigh">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <mass value="0.08" />
      
      <inertia ixx="0.000327167" ixy="0" ixz="0" iyy="0.000327167" iyz="0" izz="9e-06" />
    </inertial>
    <visual name="RR_thigh_rod">
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <geometry><cylinder radius="0.015" length="0.22" /></geometry>
      <material name="thigh_orange" />
    </visual>
    <visual name="RR_hip_pitch_motor">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.035" length="0.04" /></geometry>
      <material name="hip_black" />
    </visual>
    <visual name="RR_knee_cap">
      <origin xyz="0 0 -0.22" rpy="1.5707963267948966 0 0" />
      <geometry><cylinder radius="0.018" length="0.03" /></geometry>
      <material name="hip_black" />
    </visual>
  </link>
  <link name="RR_calf">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <mass value="0.05" />
      
      <inertia ixx="0.000202917" ixy="0" ixz="0" iyy="0.000202917" iyz="0" izz="2.5e-06" />
    </inertial>
    <visual name="RR_calf_rod">
      <origin xyz="0 0 -0.11" rpy="0 0 0" />
      <geometry><cylinder radius="0.01" length="0.22" /></geometry>
      <material name="calf_gray" />
    </visual>
    <visual name="RR_foot_visual">
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry><sphere radius="0.02" /></geometry>
      <material name="foot_black" />
    </visual>
    <collision name="RR_foot_collision">
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry><sphere radius="0.02" /></geometry>
      <ns0:proximity_properties>
        <ns0:mu_dynamic value="0.5" />
        <ns0:mu_static value="0.5" />
        <ns0:point_contact_stiffness value="1e6" />
        <ns0:hunt_crossley_dissipation value="5.0" />
        <ns0:relaxation_time value="0.01" />
      </ns0:proximity_properties>
    </collision>
  </link>
  <joint name="RR_hip_abad" type="revolute">
    <parent link="base" />
    <child link="RR_hip" />
    <origin xyz="-0.19 -0.07 0" rpy="0 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="-0.8" upper="0.8" effort="33.5" velocity="30" />
  </joint>
  <joint name="RR_hip_pitch" type="revolute">
    <parent link="RR_hip" />
    <child link="RR_thigh" />
    <origin xyz="0 -0.08 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-1.5" upper="3.0" effort="33.5" velocity="30" />
  </joint>
  <joint name="RR_knee" type="revolute">
    <parent link="RR_thigh" />
    <child link="RR_calf" />
    <origin xyz="0 0 -0.22" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-2.7" upper="-0.5" effort="33.5" velocity="30" />
  </joint>

  
  <transmission name="FL_hip_abad_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="FL_hip_abad"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="FL_hip_abad_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="FL_hip_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="FL_hip_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="FL_hip_pitch_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="FL_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="FL_knee"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="FL_knee_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="FR_hip_abad_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="FR_hip_abad"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="FR_hip_abad_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="FR_hip_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="FR_hip_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="FR_hip_pitch_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="FR_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="FR_knee"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="FR_knee_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="RL_hip_abad_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="RL_hip_abad"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="RL_hip_abad_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="RL_hip_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="RL_hip_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="RL_hip_pitch_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="RL_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="RL_knee"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="RL_knee_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="RR_hip_abad_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="RR_hip_abad"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="RR_hip_abad_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="RR_hip_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="RR_hip_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="RR_hip_pitch_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>
  <transmission name="RR_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="RR_knee"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="RR_knee_motor">
      <ns0:rotor_inertia value="6e-5" />
      <ns0:gear_ratio value="9.0" />
    </actuator>
  </transmission>

  
  <ns0:collision_filter_group name="robot_links">
    <ns0:member link="base" />
    <ns0:member link="FL_hip" />
    <ns0:member link="FL_thigh" />
    <ns0:member link="FL_calf" />
    <ns0:member link="FR_hip" />
    <ns0:member link="FR_thigh" />
    <ns0:member link="FR_calf" />
    <ns0:member link="RL_hip" />
    <ns0:member link="RL_thigh" />
    <ns0:member link="RL_calf" />
    <ns0:member link="RR_hip" />
    <ns0:member link="RR_thigh" />
    <ns0:member link="RR_calf" />
    <ns0:ignored_collision_filter_group name="robot_links" />
  </ns0:collision_filter_group>
</robot>