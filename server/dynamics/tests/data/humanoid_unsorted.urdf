<?xml version="1.0"?>
<!-- A humanoid-like test tree (written for torqued's tests): sibling joints are declared out of
     name order, so Pinocchio's dof order (depth-first, siblings sorted by name) differs from file
     order. Reference data: humanoid_unsorted.json, from generators/humanoid_pinocchio.py. -->
<robot name="humanoid_unsorted">
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.06"/>
    </inertial>
  </link>
  <link name="torso">
    <inertial>
      <origin xyz="0.01 0 0.2" rpy="0 0 0"/>
      <mass value="12.0"/>
      <inertia ixx="0.3" ixy="0.001" ixz="-0.002" iyy="0.25" iyz="0.003" izz="0.12"/>
    </inertial>
  </link>
  <link name="head_mount">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0012"/>
    </inertial>
  </link>
  <link name="head">
    <inertial>
      <origin xyz="0.02 0 0.08" rpy="0.1 0.2 -0.3"/>
      <mass value="2.5"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.013" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="chest_slider">
    <inertial>
      <origin xyz="0 0.01 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="right_shin">
    <inertial>
      <origin xyz="0.01 0 -0.18" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.04" ixy="0.0005" ixz="0" iyy="0.042" iyz="0.0002" izz="0.006"/>
    </inertial>
  </link>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.05 0 -0.03" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0045"/>
    </inertial>
  </link>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="left_shin">
    <inertial>
      <origin xyz="0.01 0 -0.18" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.04" ixy="0.0005" ixz="0" iyy="0.042" iyz="0.0002" izz="0.006"/>
    </inertial>
  </link>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.05 0 -0.03" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0045"/>
    </inertial>
  </link>
  <link name="arm10_upper">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.015" ixy="0" ixz="0" iyy="0.016" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <link name="arm10_fore">
    <inertial>
      <origin xyz="0 0.01 -0.1" rpy="0.0 0.3 0.0"/>
      <mass value="1.2"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.0085" iyz="0" izz="0.0015"/>
    </inertial>
  </link>
  <link name="arm2_upper">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.015" ixy="0" ixz="0" iyy="0.016" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <link name="arm2_fore">
    <inertial>
      <origin xyz="0 0.01 -0.1" rpy="0.0 0.3 0.0"/>
      <mass value="1.2"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.0085" iyz="0" izz="0.0015"/>
    </inertial>
  </link>
  <link name="Wrist_plate">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0006"/>
    </inertial>
  </link>
  <joint name="torso_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="torso"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="10"/>
  </joint>
  <joint name="right_hip_pitch" type="revolute">
    <parent link="pelvis"/>
    <child link="right_thigh"/>
    <origin xyz="0 -0.1 -0.05" rpy="0.1 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="10"/>
  </joint>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shin"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.5" effort="100" velocity="10"/>
  </joint>
  <joint name="right_ankle" type="continuous">
    <parent link="right_shin"/>
    <child link="right_foot"/>
    <origin xyz="0 0 -0.38" rpy="0 0 0.2"/>
    <axis xyz="1 0 0"/>
  </joint>
  <joint name="left_hip_pitch" type="revolute">
    <parent link="pelvis"/>
    <child link="left_thigh"/>
    <origin xyz="0 0.1 -0.05" rpy="-0.1 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="10"/>
  </joint>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shin"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.5" effort="100" velocity="10"/>
  </joint>
  <joint name="left_ankle" type="continuous">
    <parent link="left_shin"/>
    <child link="left_foot"/>
    <origin xyz="0 0 -0.38" rpy="0 0 -0.2"/>
    <axis xyz="1 0 0"/>
  </joint>
  <joint name="neck_mount" type="fixed">
    <parent link="torso"/>
    <child link="head_mount"/>
    <origin xyz="0.02 0 0.45" rpy="0 0.1 0"/>
  </joint>
  <joint name="neck_yaw" type="revolute">
    <parent link="head_mount"/>
    <child link="head"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="10"/>
  </joint>
  <joint name="Chest_slide" type="prismatic">
    <parent link="torso"/>
    <child link="chest_slider"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.05" upper="0.05" effort="100" velocity="10"/>
  </joint>
  <joint name="arm2_shoulder" type="revolute">
    <parent link="torso"/>
    <child link="arm2_upper"/>
    <origin xyz="0 -0.2 0.4" rpy="0.3 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="10"/>
  </joint>
  <joint name="arm2_elbow" type="revolute">
    <parent link="arm2_upper"/>
    <child link="arm2_fore"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0.6 0.8 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="10"/>
  </joint>
  <joint name="arm10_shoulder" type="revolute">
    <parent link="torso"/>
    <child link="arm10_upper"/>
    <origin xyz="0 0.2 0.4" rpy="-0.3 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="10"/>
  </joint>
  <joint name="arm10_elbow" type="revolute">
    <parent link="arm10_upper"/>
    <child link="arm10_fore"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 0.6 -0.8"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="10"/>
  </joint>
  <joint name="Wrist" type="revolute">
    <parent link="arm10_fore"/>
    <child link="Wrist_plate"/>
    <origin xyz="0 0 -0.22" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="10"/>
  </joint>
</robot>
