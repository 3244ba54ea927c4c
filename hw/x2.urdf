<?xml version="1.0"?>
<!--
  Fourier ExoMotus X2 as a planar (sagittal) mechanism for exodyad's model layer (src/model).

  Frames: x forward (walking direction), z up, y to the left; every motion is a rotation about y.
  A positive rotation about +y moves +x toward -z, hence the axis signs below: with them the joint
  angles are the generalized coordinates q = [pitch, hip_L, knee_L, hip_R, knee_R] directly
  (pitch positive = trunk leaning forward, hip and knee flexion positive).
  At q = 0 every link frame is parallel to the world frame (gravity along -z).

  Link frames: backpack and thighs at the hip axis, shanks at the knee axis, feet at the ankle.
  The segment lengths here are defaults (CORC's x2 configuration: thigh 0.39 m, shank 0.40 m); each
  device's hardware description overrides lengths and inertias (model::ModelParameters) and adds the
  user's body segments as payloads. Rotor inertia and friction are drive-side, not in this file.

  Only the inertial y moment (iyy) and the x/z position of the COM matter for the planar model;
  ixx and izz are set equal to iyy so the inertia stays physical. Masses, COMs and inertias:
  CORC's X2 configuration (config/x2_params.yaml), lumped as docs/hardware.md shows.

  The names of links and joints are part of the model's interface (src/model/model.hpp):
  the loader requires exactly these elements and names them in its error messages.
-->
<robot name="x2">
  <!-- Massless root at the hip axis, gravity-aligned: KDL drops the root segment's inertia, and
       the hanging model pivots the backpack about this point. -->
  <link name="hip_frame"/>

  <joint name="backpack_pitch" type="continuous">
    <parent link="hip_frame"/>
    <child link="backpack"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <!-- Backpack (trunk) link: 10.3 kg. COM 0.25 m up the trunk and 0.10 m behind it, and the
       inertia of 0.2 kg m^2, are UNCERTAIN (CORC: "todo"): per-device values override them. -->
  <link name="backpack">
    <inertial>
      <origin xyz="-0.10 0 0.25" rpy="0 0 0"/>
      <mass value="10.3"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
  </link>

  <!-- Top of the backpack, for plots only (massless marker; height UNCERTAIN, not from a
       datasheet). -->
  <joint name="backpack_top_mount" type="fixed">
    <parent link="backpack"/>
    <child link="backpack_top"/>
    <origin xyz="0 0 0.55" rpy="0 0 0"/>
  </joint>
  <link name="backpack_top"/>

  <!-- Left leg. Limits from CORC (hip -40..120 deg, knee 0..120 deg, 100 Nm torque trip,
       4.5 rad/s velocity trip); the model does not use them. -->
  <joint name="left_hip" type="revolute">
    <parent link="backpack"/>
    <child link="left_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.6981" upper="2.0944" effort="100" velocity="4.5"/>
  </joint>
  <!-- Lumped thigh (upper 0.70 kg + lower 2.14 kg), COM 0.272 m below the hip. -->
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.272" rpy="0 0 0"/>
      <mass value="2.84"/>
      <inertia ixx="0.0419" ixy="0" ixz="0" iyy="0.0419" iyz="0" izz="0.0419"/>
    </inertial>
  </link>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shank"/>
    <origin xyz="0 0 -0.39" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.0944" effort="100" velocity="4.5"/>
  </joint>
  <!-- Lumped shank and foot (0.64 + 0.47 + 1.25 kg), COM 0.352 m below the knee. -->
  <link name="left_shank">
    <inertial>
      <origin xyz="0 0 -0.352" rpy="0 0 0"/>
      <mass value="2.36"/>
      <inertia ixx="0.0745" ixy="0" ixz="0" iyy="0.0745" iyz="0" izz="0.0745"/>
    </inertial>
  </link>
  <!-- The ankle point (passive ankle; the foot's mass is lumped into the shank). -->
  <joint name="left_ankle" type="fixed">
    <parent link="left_shank"/>
    <child link="left_foot"/>
    <origin xyz="0 0 -0.40" rpy="0 0 0"/>
  </joint>
  <link name="left_foot"/>

  <!-- Right leg: the mirror image (same sagittal projection). -->
  <joint name="right_hip" type="revolute">
    <parent link="backpack"/>
    <child link="right_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.6981" upper="2.0944" effort="100" velocity="4.5"/>
  </joint>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.272" rpy="0 0 0"/>
      <mass value="2.84"/>
      <inertia ixx="0.0419" ixy="0" ixz="0" iyy="0.0419" iyz="0" izz="0.0419"/>
    </inertial>
  </link>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shank"/>
    <origin xyz="0 0 -0.39" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.0944" effort="100" velocity="4.5"/>
  </joint>
  <link name="right_shank">
    <inertial>
      <origin xyz="0 0 -0.352" rpy="0 0 0"/>
      <mass value="2.36"/>
      <inertia ixx="0.0745" ixy="0" ixz="0" iyy="0.0745" iyz="0" izz="0.0745"/>
    </inertial>
  </link>
  <joint name="right_ankle" type="fixed">
    <parent link="right_shank"/>
    <child link="right_foot"/>
    <origin xyz="0 0 -0.40" rpy="0 0 0"/>
  </joint>
  <link name="right_foot"/>
</robot>
