<?xml version="1.0" ?>
<!-- Written by the export_urdf tool (tools/src/bin/export_urdf.rs) from quad_model's built-in records of aliengo (firmware/model/src/builtin/aliengo.rs, whose header names the source); regenerate rather than edit. -->
<robot name="aliengo">
  <link name="base"/>
  <joint name="floating_base" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
    <parent link="base"/>
    <child link="trunk"/>
  </joint>
  <link name="trunk">
    <collision>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <box size="0.647 0.15 0.112"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.008811 0.003839 0.000273"/>
      <mass value="11.644"/>
      <inertia ixx="0.051944892" ixy="0.001703617" ixz="0.000235941" iyy="0.24693924" iyz="0.000119783" izz="0.270948307"/>
    </inertial>
  </link>
  <joint name="imu_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
    <parent link="trunk"/>
    <child link="imu_link"/>
  </joint>
  <link name="imu_link">
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.001"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="1e-6" iyz="0.0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="FR_hip_joint" type="revolute">
    <origin rpy="0.0 0.0 0.0" xyz="0.2407 -0.051 0.0"/>
    <parent link="trunk"/>
    <child link="FR_hip"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="35.278" lower="-1.2217304763960306" upper="1.2217304763960306" velocity="20.0"/>
  </joint>
  <link name="FR_hip">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 -0.083 0.0"/>
      <geometry>
        <cylinder length="0.0418" radius="0.046"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="-0.022191 -0.015144 -1.5e-5"/>
      <mass value="1.993"/>
      <inertia ixx="0.002446735" ixy="0.00059805" ixz="1.945e-6" iyy="0.003925876" iyz="-1.284e-6" izz="0.004148145"/>
    </inertial>
  </link>
  <joint name="FR_hip_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.139985 -0.051 0.0"/>
    <parent link="trunk"/>
    <child link="FR_hip_rotor"/>
  </joint>
  <link name="FR_hip_rotor">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.146"/>
      <inertia ixx="0.000138702" ixy="0.0" ixz="0.0" iyy="8.3352e-5" iyz="0.0" izz="8.3352e-5"/>
    </inertial>
  </link>
  <joint name="FR_thigh_joint" type="continuous">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 -0.0868 0.0"/>
    <parent link="FR_hip"/>
    <child link="FR_thigh"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="35.278" velocity="20.0"/>
  </joint>
  <link name="FR_thigh">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 -0.125"/>
      <geometry>
        <box size="0.25 0.0374 0.043"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="-0.005607 0.003877 -0.048199"/>
      <mass value="0.639"/>
      <inertia ixx="0.004173855" ixy="-1.0284e-5" ixz="-0.000318874" iyy="0.004343802" iyz="-0.000109233" izz="0.000340136"/>
    </inertial>
  </link>
  <joint name="FR_thigh_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 -0.0298 0.0"/>
    <parent link="FR_hip"/>
    <child link="FR_thigh_rotor"/>
  </joint>
  <link name="FR_thigh_rotor">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.146"/>
      <inertia ixx="8.3352e-5" ixy="0.0" ixz="0.0" iyy="0.000138702" iyz="0.0" izz="8.3352e-5"/>
    </inertial>
  </link>
  <joint name="FR_calf_joint" type="revolute">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 -0.25"/>
    <parent link="FR_thigh"/>
    <child link="FR_calf"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="44.4" lower="-2.775073510670984" upper="-0.6457718232379019" velocity="15.89"/>
  </joint>
  <link name="FR_calf">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 -0.125"/>
      <geometry>
        <box size="0.25 0.0208 0.016"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.002781 6.3e-5 -0.142518"/>
      <mass value="0.207"/>
      <inertia ixx="0.002129279" ixy="3.9e-8" ixz="5.757e-6" iyy="0.002141463" iyz="-5.16e-7" izz="3.7583e-5"/>
    </inertial>
  </link>
  <joint name="FR_calf_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0997 0.0"/>
    <parent link="FR_thigh"/>
    <child link="FR_calf_rotor"/>
  </joint>
  <link name="FR_calf_rotor">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.132"/>
      <inertia ixx="0.000145463" ixy="0.0" ixz="0.0" iyy="0.000133031" iyz="0.0" izz="0.000145463"/>
    </inertial>
  </link>
  <joint name="FR_foot_fixed" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 -0.25"/>
    <parent link="FR_calf"/>
    <child link="FR_foot"/>
  </joint>
  <link name="FR_foot">
    <collision>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <sphere radius="0.0265"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.06"/>
      <inertia ixx="1.6853999999999998e-5" ixy="0.0" ixz="0.0" iyy="1.6853999999999998e-5" iyz="0.0" izz="1.6853999999999998e-5"/>
    </inertial>
  </link>
  <joint name="FL_hip_joint" type="revolute">
    <origin rpy="0.0 0.0 0.0" xyz="0.2407 0.051 0.0"/>
    <parent link="trunk"/>
    <child link="FL_hip"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="35.278" lower="-1.2217304763960306" upper="1.2217304763960306" velocity="20.0"/>
  </joint>
  <link name="FL_hip">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 0.083 0.0"/>
      <geometry>
        <cylinder length="0.0418" radius="0.046"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="-0.022191 0.015144 -1.5e-5"/>
      <mass value="1.993"/>
      <inertia ixx="0.002446735" ixy="-0.00059805" ixz="1.945e-6" iyy="0.003925876" iyz="1.284e-6" izz="0.004148145"/>
    </inertial>
  </link>
  <joint name="FL_hip_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.139985 0.051 0.0"/>
    <parent link="trunk"/>
    <child link="FL_hip_rotor"/>
  </joint>
  <link name="FL_hip_rotor">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.146"/>
      <inertia ixx="0.000138702" ixy="0.0" ixz="0.0" iyy="8.3352e-5" iyz="0.0" izz="8.3352e-5"/>
    </inertial>
  </link>
  <joint name="FL_thigh_joint" type="continuous">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0868 0.0"/>
    <parent link="FL_hip"/>
    <child link="FL_thigh"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="35.278" velocity="20.0"/>
  </joint>
  <link name="FL_thigh">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 -0.125"/>
      <geometry>
        <box size="0.25 0.0374 0.043"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="-0.005607 -0.003877 -0.048199"/>
      <mass value="0.639"/>
      <inertia ixx="0.004173855" ixy="1.0284e-5" ixz="-0.000318874" iyy="0.004343802" iyz="0.000109233" izz="0.000340136"/>
    </inertial>
  </link>
  <joint name="FL_thigh_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0298 0.0"/>
    <parent link="FL_hip"/>
    <child link="FL_thigh_rotor"/>
  </joint>
  <link name="FL_thigh_rotor">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.146"/>
      <inertia ixx="8.3352e-5" ixy="0.0" ixz="0.0" iyy="0.000138702" iyz="0.0" izz="8.3352e-5"/>
    </inertial>
  </link>
  <joint name="FL_calf_joint" type="revolute">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 -0.25"/>
    <parent link="FL_thigh"/>
    <child link="FL_calf"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="44.4" lower="-2.775073510670984" upper="-0.6457718232379019" velocity="15.89"/>
  </joint>
  <link name="FL_calf">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 -0.125"/>
      <geometry>
        <box size="0.25 0.0208 0.016"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.002781 6.3e-5 -0.142518"/>
      <mass value="0.207"/>
      <inertia ixx="0.002129279" ixy="3.9e-8" ixz="5.757e-6" iyy="0.002141463" iyz="-5.16e-7" izz="3.7583e-5"/>
    </inertial>
  </link>
  <joint name="FL_calf_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 -0.0997 0.0"/>
    <parent link="FL_thigh"/>
    <child link="FL_calf_rotor"/>
  </joint>
  <link name="FL_calf_rotor">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.132"/>
      <inertia ixx="0.000145463" ixy="0.0" ixz="0.0" iyy="0.000133031" iyz="0.0" izz="0.000145463"/>
    </inertial>
  </link>
  <joint name="FL_foot_fixed" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 -0.25"/>
    <parent link="FL_calf"/>
    <child link="FL_foot"/>
  </joint>
  <link name="FL_foot">
    <collision>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <sphere radius="0.0265"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.06"/>
      <inertia ixx="1.6853999999999998e-5" ixy="0.0" ixz="0.0" iyy="1.6853999999999998e-5" iyz="0.0" izz="1.6853999999999998e-5"/>
    </inertial>
  </link>
  <joint name="RR_hip_joint" type="revolute">
    <origin rpy="0.0 0.0 0.0" xyz="-0.2407 -0.051 0.0"/>
    <parent link="trunk"/>
    <child link="RR_hip"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="35.278" lower="-1.2217304763960306" upper="1.2217304763960306" velocity="20.0"/>
  </joint>
  <link name="RR_hip">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 -0.083 0.0"/>
      <geometry>
        <cylinder length="0.0418" radius="0.046"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.022191 -0.015144 -1.5e-5"/>
      <mass value="1.993"/>
      <inertia ixx="0.002446735" ixy="-0.00059805" ixz="-1.945e-6" iyy="0.003925876" iyz="-1.284e-6" izz="0.004148145"/>
    </inertial>
  </link>
  <joint name="RR_hip_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="-0.139985 -0.051 0.0"/>
    <parent link="trunk"/>
    <child link="RR_hip_rotor"/>
  </joint>
  <link name="RR_hip_rotor">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.146"/>
      <inertia ixx="0.000138702" ixy="0.0" ixz="0.0" iyy="8.3352e-5" iyz="0.0" izz="8.3352e-5"/>
    </inertial>
  </link>
  <joint name="RR_thigh_joint" type="continuous">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 -0.0868 0.0"/>
    <parent link="RR_hip"/>
    <child link="RR_thigh"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="35.278" velocity="20.0"/>
  </joint>
  <link name="RR_thigh">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 -0.125"/>
      <geometry>
        <box size="0.25 0.0374 0.043"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="-0.005607 0.003877 -0.048199"/>
      <mass value="0.639"/>
      <inertia ixx="0.004173855" ixy="-1.0284e-5" ixz="-0.000318874" iyy="0.004343802" iyz="-0.000109233" izz="0.000340136"/>
    </inertial>
  </link>
  <joint name="RR_thigh_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 -0.0298 0.0"/>
    <parent link="RR_hip"/>
    <child link="RR_thigh_rotor"/>
  </joint>
  <link name="RR_thigh_rotor">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.146"/>
      <inertia ixx="8.3352e-5" ixy="0.0" ixz="0.0" iyy="0.000138702" iyz="0.0" izz="8.3352e-5"/>
    </inertial>
  </link>
  <joint name="RR_calf_joint" type="revolute">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 -0.25"/>
    <parent link="RR_thigh"/>
    <child link="RR_calf"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="44.4" lower="-2.775073510670984" upper="-0.6457718232379019" velocity="15.89"/>
  </joint>
  <link name="RR_calf">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 -0.125"/>
      <geometry>
        <box size="0.25 0.0208 0.016"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.002781 6.3e-5 -0.142518"/>
      <mass value="0.207"/>
      <inertia ixx="0.002129279" ixy="3.9e-8" ixz="5.757e-6" iyy="0.002141463" iyz="-5.16e-7" izz="3.7583e-5"/>
    </inertial>
  </link>
  <joint name="RR_calf_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0997 0.0"/>
    <parent link="RR_thigh"/>
    <child link="RR_calf_rotor"/>
  </joint>
  <link name="RR_calf_rotor">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.132"/>
      <inertia ixx="0.000145463" ixy="0.0" ixz="0.0" iyy="0.000133031" iyz="0.0" izz="0.000145463"/>
    </inertial>
  </link>
  <joint name="RR_foot_fixed" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 -0.25"/>
    <parent link="RR_calf"/>
    <child link="RR_foot"/>
  </joint>
  <link name="RR_foot">
    <collision>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <sphere radius="0.0265"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.06"/>
      <inertia ixx="1.6853999999999998e-5" ixy="0.0" ixz="0.0" iyy="1.6853999999999998e-5" iyz="0.0" izz="1.6853999999999998e-5"/>
    </inertial>
  </link>
  <joint name="RL_hip_joint" type="revolute">
    <origin rpy="0.0 0.0 0.0" xyz="-0.2407 0.051 0.0"/>
    <parent link="trunk"/>
    <child link="RL_hip"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="35.278" lower="-1.2217304763960306" upper="1.2217304763960306" velocity="20.0"/>
  </joint>
  <link name="RL_hip">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 0.083 0.0"/>
      <geometry>
        <cylinder length="0.0418" radius="0.046"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.022191 0.015144 -1.5e-5"/>
      <mass value="1.993"/>
      <inertia ixx="0.002446735" ixy="0.00059805" ixz="-1.945e-6" iyy="0.003925876" iyz="1.284e-6" izz="0.004148145"/>
    </inertial>
  </link>
  <joint name="RL_hip_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="-0.139985 0.051 0.0"/>
    <parent link="trunk"/>
    <child link="RL_hip_rotor"/>
  </joint>
  <link name="RL_hip_rotor">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.146"/>
      <inertia ixx="0.000138702" ixy="0.0" ixz="0.0" iyy="8.3352e-5" iyz="0.0" izz="8.3352e-5"/>
    </inertial>
  </link>
  <joint name="RL_thigh_joint" type="continuous">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0868 0.0"/>
    <parent link="RL_hip"/>
    <child link="RL_thigh"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="35.278" velocity="20.0"/>
  </joint>
  <link name="RL_thigh">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 -0.125"/>
      <geometry>
        <box size="0.25 0.0374 0.043"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="-0.005607 -0.003877 -0.048199"/>
      <mass value="0.639"/>
      <inertia ixx="0.004173855" ixy="1.0284e-5" ixz="-0.000318874" iyy="0.004343802" iyz="0.000109233" izz="0.000340136"/>
    </inertial>
  </link>
  <joint name="RL_thigh_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0298 0.0"/>
    <parent link="RL_hip"/>
    <child link="RL_thigh_rotor"/>
  </joint>
  <link name="RL_thigh_rotor">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.146"/>
      <inertia ixx="8.3352e-5" ixy="0.0" ixz="0.0" iyy="0.000138702" iyz="0.0" izz="8.3352e-5"/>
    </inertial>
  </link>
  <joint name="RL_calf_joint" type="revolute">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 -0.25"/>
    <parent link="RL_thigh"/>
    <child link="RL_calf"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="44.4" lower="-2.775073510670984" upper="-0.6457718232379019" velocity="15.89"/>
  </joint>
  <link name="RL_calf">
    <collision>
      <origin rpy="0.0 1.5707963267948966 0.0" xyz="0.0 0.0 -0.125"/>
      <geometry>
        <box size="0.25 0.0208 0.016"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.002781 6.3e-5 -0.142518"/>
      <mass value="0.207"/>
      <inertia ixx="0.002129279" ixy="3.9e-8" ixz="5.757e-6" iyy="0.002141463" iyz="-5.16e-7" izz="3.7583e-5"/>
    </inertial>
  </link>
  <joint name="RL_calf_rotor_joint" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 -0.0997 0.0"/>
    <parent link="RL_thigh"/>
    <child link="RL_calf_rotor"/>
  </joint>
  <link name="RL_calf_rotor">
    <collision>
      <origin rpy="1.5707963267948966 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <cylinder length="0.02" radius="0.035"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.132"/>
      <inertia ixx="0.000145463" ixy="0.0" ixz="0.0" iyy="0.000133031" iyz="0.0" izz="0.000145463"/>
    </inertial>
  </link>
  <joint name="RL_foot_fixed" type="fixed">
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 -0.25"/>
    <parent link="RL_calf"/>
    <child link="RL_foot"/>
  </joint>
  <link name="RL_foot">
    <collision>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <geometry>
        <sphere radius="0.0265"/>
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>
      <mass value="0.06"/>
      <inertia ixx="1.6853999999999998e-5" ixy="0.0" ixz="0.0" iyy="1.6853999999999998e-5" iyz="0.0" izz="1.6853999999999998e-5"/>
    </inertial>
  </link>
</robot>
