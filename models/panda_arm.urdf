<?xml version="1.0"?>
<!--
  Franka Emika Panda arm (7 dof, no hand) written for impact_drake.

  Kinematics: the standard Panda kinematics (Franka Emika, "Robot and interface
  specifications", Denavit-Hartenberg table), flange 0.107 m past joint 7.
  Inertial parameters: the identified, physically feasible link parameters of
    C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca,
    "Dynamic Identification of the Franka Emika Panda Robot With Retrieval of
    Feasible Parameters Using Penalty-Based Optimization", IEEE RA-L 4(4), 2019,
  as published in Franka's franka_description (inertial.yaml); mass, COM and
  inertia about the COM in the link frame.
  Limits: positions from the Panda datasheet; velocity 2.175 rad/s (joints 1-4),
  2.61 rad/s (5-7); effort 87 N m (1-4), 12 N m (5-7), the QP paper eq. 37.
  Actuators carry drake:controller_gains: a stiff joint PD ("kinematic control")
  that needs a discrete plant with a SAP-based approximation.
  Drive (reflected) inertia: every joint sits behind a motor and a harmonic
  drive, whose reflected inertia gear_ratio^2 * rotor_inertia Drake adds to the
  diagonal of M(q). No Panda-specific figure is published; these are Franka's
  figures for the FR3, the Panda's successor (Franka's FR3 dynamics.yaml, also
  listed in RobotLocomotion/models franka_description/README.md): rotor inertia
  4.206399e-5 kg m^2 x gear ratio 120 (joints 1-2, 0.605721456 kg m^2 reflected),
  3.211626e-5 x 120 (joints 3-4, 0.462474144), 3.211626e-5 x 80 (joints 5-7,
  0.205544064). The scenario's `plant_drive_model: rigid` removes them from the
  simulated plant; the controller's nominal model never has them (scene.py).
  Visual meshes: Franka's panda_description (Apache-2.0), converted to OBJ at
  set-up by `python -m impact_drake.meshes` (not committed).
-->
<robot name="panda" xmlns:drake="http://drake.mit.edu">
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.041018 -0.00014 0.049974" rpy="0 0 0"/>
      <mass value="0.629769"/>
      <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://impact_drake_models/meshes/link0.obj"/></geometry>
      <material name="panda_link0_color"><color rgba="0.9 0.9 0.9 1"/></material>
    </visual>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://impact_drake_models/meshes/link1.obj"/></geometry>
      <material name="panda_link1_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://impact_drake_models/meshes/link2.obj"/></geometry>
      <material name="panda_link2_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://impact_drake_models/meshes/link3.obj"/></geometry>
      <material name="panda_link3_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://impact_drake_models/meshes/link4.obj"/></geometry>
      <material name="panda_link4_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://impact_drake_models/meshes/link5.obj"/></geometry>
      <material name="panda_link5_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://impact_drake_models/meshes/link6.obj"/></geometry>
      <material name="panda_link6_color"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://impact_drake_models/meshes/link7.obj"/></geometry>
      <material name="panda_link7_color"><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <link name="panda_link8"/>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <transmission name="panda_transmission1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint1"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor1">
      <drake:rotor_inertia value="4.206399e-5"/>
      <drake:gear_ratio value="120"/>
      <drake:controller_gains p="4000" d="120"/>
    </actuator>
  </transmission>
  <transmission name="panda_transmission2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint2"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor2">
      <drake:rotor_inertia value="4.206399e-5"/>
      <drake:gear_ratio value="120"/>
      <drake:controller_gains p="4000" d="120"/>
    </actuator>
  </transmission>
  <transmission name="panda_transmission3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint3"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor3">
      <drake:rotor_inertia value="3.211626e-5"/>
      <drake:gear_ratio value="120"/>
      <drake:controller_gains p="4000" d="120"/>
    </actuator>
  </transmission>
  <transmission name="panda_transmission4">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint4"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor4">
      <drake:rotor_inertia value="3.211626e-5"/>
      <drake:gear_ratio value="120"/>
      <drake:controller_gains p="4000" d="120"/>
    </actuator>
  </transmission>
  <transmission name="panda_transmission5">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint5"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor5">
      <drake:rotor_inertia value="3.211626e-5"/>
      <drake:gear_ratio value="80"/>
      <drake:controller_gains p="1200" d="12"/>
    </actuator>
  </transmission>
  <transmission name="panda_transmission6">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint6"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor6">
      <drake:rotor_inertia value="3.211626e-5"/>
      <drake:gear_ratio value="80"/>
      <drake:controller_gains p="1200" d="12"/>
    </actuator>
  </transmission>
  <transmission name="panda_transmission7">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint7"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor7">
      <drake:rotor_inertia value="3.211626e-5"/>
      <drake:gear_ratio value="80"/>
      <drake:controller_gains p="1200" d="12"/>
    </actuator>
  </transmission>
</robot>
