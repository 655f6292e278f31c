<?xml version="1.0"?>
<!--
  Tandem cell robot: a UR5 on a linear track with a simple parallel gripper.

  Frames. The root link track_base is the track origin; the scene places it at the cell's robotBase pose
  (0, 0, 0.75), so nothing here is offset from it. track_joint slides the carriage along x; at track 0 the
  UR5 base frame (base_link) coincides with the track origin.

  The UR5 links use the frames of the published Denavit-Hartenberg model (standard DH,
  T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)):
      d1 0.089159, a2 -0.425, a3 -0.39225, d4 0.10915, d5 0.09465, d6 0.0823 m,
      alpha (pi/2, 0, 0, pi/2, -pi/2, 0).
  Every arm joint turns about the z axis of its own frame, and the origin of joint i+1 is
  Tz(d_i) Tx(a_i) Rx(alpha_i), so this file's forward kinematics is the DH model term by term and the joint
  angles are the UR controller's. base_link is the DH base frame (the ROS-Industrial ur_description
  base_link is this frame turned by pi about z). Rotations are written with full-precision pi/2: "1.5708"
  would tilt the axes by 4e-6 rad, enough for the analytic IK to stop recognising the UR geometry.

  tool0 is the flange (DH frame 6, z out of the flange, as in ur_description); tcp is the tool centre point
  between the fingertips, 0.15 m beyond the flange along its z.

  Collision geometry: primitives only (the collision module consumes boxes, cylinders and spheres), sized
  to cover the real UR5 links with a margin of about 5 mm. The upper arm sits 0.13585 m and the forearm
  0.01615 m from the base axis along the shoulder axis (the lateral offsets the DH model lumps into d4).
  No inertials: nothing in Tandem simulates dynamics.
-->
<robot name="ur5_track">

  <!-- Track. The rail itself is the scene obstacle "track"; the carriage rides inside its top. -->
  <link name="track_base"/>

  <joint name="track_joint" type="prismatic">
    <parent link="track_base"/>
    <child link="carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.75" upper="0.75" effort="1000" velocity="0.5"/>
  </joint>

  <link name="carriage">
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.3 0.24 0.03"/></geometry>
    </collision>
  </link>

  <joint name="base_mount_joint" type="fixed">
    <parent link="carriage"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- UR5. Limits: +-2 pi, the elbow +-pi; 180 deg/s on every joint. -->
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.0425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.085"/></geometry>
    </collision>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>

  <!-- Frame on the base axis at floor level; the shoulder axis runs along -y at height d1. -->
  <link name="shoulder_link">
    <collision>
      <!-- Joint 1 housing, vertical. -->
      <origin xyz="0 0 0.0875" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.135"/></geometry>
    </collision>
    <collision>
      <!-- Joint 2 housing around the shoulder axis, out to beyond the upper arm. -->
      <origin xyz="0 -0.115 0.089159" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.065" length="0.17"/></geometry>
    </collision>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>

  <!-- Frame on the shoulder axis (z); the elbow is at x = a2. -->
  <link name="upper_arm_link">
    <collision>
      <!-- Upper arm tube, 0.13585 m out along the shoulder axis. -->
      <origin xyz="-0.2125 0 0.13585" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.425"/></geometry>
    </collision>
    <collision>
      <!-- Elbow housing around the elbow axis, from the forearm side to beyond the upper arm. -->
      <origin xyz="-0.425 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.22"/></geometry>
    </collision>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>

  <!-- Frame on the elbow axis (z); wrist 1 is at x = a3. -->
  <link name="forearm_link">
    <collision>
      <!-- Forearm tube, 0.01615 m out along the elbow axis. -->
      <origin xyz="-0.196125 0 0.01615" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.39225"/></geometry>
    </collision>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>

  <!-- Frame on the wrist 1 axis (z); wrist 2 crosses it at z = d4. -->
  <link name="wrist_1_link">
    <collision>
      <!-- Wrist 1 housing, from the forearm to beyond the wrist 2 axis. -->
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.19"/></geometry>
    </collision>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.10915" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>

  <!-- Frame on the wrist 2 axis (z); wrist 3 crosses it at z = d5. -->
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.14"/></geometry>
    </collision>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>

  <!-- Frame on the wrist 3 axis (z); the flange is at z = d6. -->
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0 0 0.01865" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1273"/></geometry>
    </collision>
  </link>

  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>

  <link name="tool0"/>

  <!-- Gripper: a palm 0.10 m long and two thin fingers (5 mm) held open 0.055 m apart (y), ending 0.165 m
       beyond the flange, so that with the tcp at a 0.05 m cube's centre the fingertips stay 10 mm above the
       table. Open, the fingers clear a 0.05 m cube by 2.5 mm on each side and reach 0.0325 m from its centre:
       they fit into the 1 cm gaps between cubes in the supply and in a filled mosaic (0.06 m pitch), with
       2.5 mm to spare, so any cube can be taken and any slot filled whatever its neighbours hold. -->
  <joint name="gripper_joint" type="fixed">
    <parent link="tool0"/>
    <child link="gripper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="gripper">
    <collision>
      <!-- Palm. -->
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.075 0.11 0.1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.03 0.1325" rpy="0 0 0"/>
      <geometry><box size="0.02 0.005 0.065"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.03 0.1325" rpy="0 0 0"/>
      <geometry><box size="0.02 0.005 0.065"/></geometry>
    </collision>
  </link>

  <joint name="tcp_joint" type="fixed">
    <parent link="gripper"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
  </joint>

  <link name="tcp"/>

</robot>
